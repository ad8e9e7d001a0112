// lcdr-run's logic: start the recorder (the real lcm-logger, every channel, into
// DIR/run.lcmlog), launch a deployment (lcdr-launch MANIFEST), wait for the chain to run,
// send the scenario's mission, apply its disturbance, wait for the mission to end, stop
// everything, then analyse the recording (runlog::analyzeLog, as lcdr-report does) and
// write the report (DIR/metrics.json, report.md, the PNGs). Progress on stderr.
//
// The runner tells the recording what it did on RUN_MARKER (the scenario, the mission's
// request id, the metrics window and the disturbance time), so that the log alone is
// enough to compute the same metrics again.
#pragma once

#include <string>

#include "lcdr/scenario/metrics.h"
#include "lcdr/scenario/scenario.h"

namespace lcdr::experiment {

struct RunOptions {
  std::string scenario_path;
  std::string out_dir;
  std::string manifest;       ///< deployment manifest (default deploy/sim.yaml), or "inprocess"
  std::string sim_config_path;   ///< the simulated robot's own config (SIM_CONFIG); empty: the chain's
  std::string lcm_url;        ///< empty: $LCM_DEFAULT_URL, else a private loopback port
  std::string bin_dir;        ///< where lcdr-launch is
  int dds_domain = -1;        ///< DDS domain of the deployment's bridge (DDS_DOMAIN); -1: ddsDomainFor(URL)
  double timeout_s = 300.0;   ///< wall-clock limit for the whole run
};

struct RunResult {
  int exit_code = 0;          ///< 0 ok, 1 mission rejected or chain failure, 2 set-up error or timeout
  std::string message;
  scenario::Metrics metrics;
  std::string report_md;      ///< DIR/report.md, once written
};

RunResult runScenario(const RunOptions& options);

/// manifest "inprocess": the scenario through libs/composition (no processes, no recorder:
/// the composition writes DIR/run.lcmlog), then the same analysis and report.
RunResult runInProcess(const RunOptions& options);

/// The DDS domain a run's bridge gets when none is given: 100 + (port - 7700) mod 60 for a
/// udpm URL (100..159, apart from the tests' own 170..179), so that runs on different LCM
/// ports do not share a DDS domain either; 0 for other URLs.
int ddsDomainFor(const std::string& lcm_url);

}  // namespace lcdr::experiment
