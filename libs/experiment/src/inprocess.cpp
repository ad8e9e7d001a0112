#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "lcdr/composition/composition.h"
#include "lcdr/config/config.h"
#include "lcdr/experiment/runner.h"
#include "lcdr/report/report.h"
#include "lcdr/runlog/analysis.h"
#include "verdict.h"

namespace lcdr::experiment {

// lcdr-run --deploy inprocess: the scenario through libs/composition (the same node classes in
// one process, lockstep, bit-identical SIM_TRUTH), its log analysed like a recording and judged
// by the same verdict as a multi-process run.
RunResult runInProcess(const RunOptions& options) {
  RunResult result;
  // The composition has one clock, the simulator's steps, and no processes to signal.
  if (options.sim_mode != "lockstep")
    throw config::ConfigError("--mode with --deploy inprocess must be lockstep (one process has no wall-clock pacing), got '" +
                              options.sim_mode + "'");
  if (!(options.path_bound_m > 0.0) || !std::isfinite(options.path_bound_m))
    throw config::ConfigError("--path-bound-mm must be a finite number > 0, got " + std::to_string(options.path_bound_m * 1e3));
  composition::CompositionOptions o =
      composition::scenarioOptions(options.scenario_path, "", options.sim_config_path, LCDR_DEFAULT_CONFIG);
  std::filesystem::create_directories(options.out_dir);
  o.log_path = options.out_dir + "/run.lcmlog";
  const composition::CompositionResult r = composition::runComposition(o);
  std::fprintf(stderr, "lcdr-run: in process: %lld steps (%.3f s sim) in %.3f s wall, real-time factor %.1f\n",
               static_cast<long long>(r.steps), r.sim_s, r.wall_s, r.realtimeFactor());
  if (r.exit_code != 0) {
    result.exit_code = r.exit_code;
    result.message = r.message;
    return result;
  }
  runlog::AnalysisOptions analysis_options;
  analysis_options.path_bound_m = options.path_bound_m;
  analysis_options.latency_floor_us = options.latency_floor_us;
  const runlog::Analysis analysis = runlog::analyzeLog(o.log_path, analysis_options);
  return detail::reportAndJudge(analysis, o.config, options, result);
}

}  // namespace lcdr::experiment
