// lcdr-run's logic: launch a deployment (lcdr-launch MANIFEST), wait for the chain to
// run, send the scenario's mission, apply its disturbance, wait for the mission to end,
// stop everything, compute the metrics and write DIR/metrics.json. Progress on stderr.
#pragma once

#include <string>

#include "lcdr/scenario/metrics.h"
#include "lcdr/scenario/scenario.h"

namespace lcdr::scenario {

struct RunOptions {
  std::string scenario_path;
  std::string out_dir;
  std::string manifest;       ///< deployment manifest (default deploy/sim.yaml)
  std::string lcm_url;        ///< empty: $LCM_DEFAULT_URL, else a private loopback port
  std::string bin_dir;        ///< where lcdr-launch is
  double timeout_s = 300.0;   ///< wall-clock limit for the whole run
};

struct RunResult {
  int exit_code = 0;          ///< 0 ok, 1 mission rejected or chain failure, 2 set-up error or timeout
  std::string message;
  Metrics metrics;
};

RunResult runScenario(const RunOptions& options);

}  // namespace lcdr::scenario
