// The end of every run, written once for the deployed and the in-process runner: the report
// from the run's analysis, and the verdict (exit 1 when the mission was not completed).
#pragma once

#include "lcdr/config/config.h"
#include "lcdr/experiment/runner.h"
#include "lcdr/runlog/analysis.h"

namespace lcdr::experiment::detail {

/// Writes the report of `analysis` into options.out_dir and fills `result` (metrics, report,
/// mission_completed, failures, exit_code, message); returns it.
RunResult& reportAndJudge(const runlog::Analysis& analysis, const config::LcdrConfig& config, const RunOptions& options,
                          RunResult& result);

}  // namespace lcdr::experiment::detail
