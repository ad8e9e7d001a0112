// lcdr-run's logic: start the recorder (the real lcm-logger, every channel, into
// DIR/run.lcmlog), launch a deployment (lcdr-launch MANIFEST), wait for the chain to run,
// send the scenario's mission, apply its disturbance, wait for the mission to end, stop
// everything, then analyse the recording (runlog::analyzeLog, as lcdr-report does) and
// write the report (DIR/metrics.json, report.md, the PNGs). Progress on stderr.
//
// The runner tells the recording what it did on RUN_MARKER (the scenario, the mission's
// request id, the metrics window and the planned disturbance time), so that the log alone is
// enough to compute the same metrics and verdict again. Its own sim time comes from
// SIM_TRUTH only, through SimClock (sim_clock.h). The disturbance goes out as soon as the
// mission is accepted, with its start in the future (the simulator schedules it), and is
// repeated while its start is still ahead; the analysis takes the onset from SIM_TRUTH.
//
// Exit codes: 0 the mission was completed; 1 it was not (the verdict of runlog::analyzeLog,
// with the reasons on stderr and at the top of report.md), or it was rejected, or the chain
// failed; 2 a set-up error or a timeout.
#pragma once

#include <optional>
#include <string>
#include <vector>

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
  std::string sim_mode = "lockstep";   ///< SIM_MODE of the manifest: lockstep | realtime
  double path_bound_m = scenario::kDefaultPathBoundM;   ///< the verdict's bound (runlog/analysis.h)
  std::optional<double> latency_floor_us;   ///< one LCM round trip on this machine, for the report
};

struct RunResult {
  int exit_code = 0;          ///< 0 completed, 1 not completed, rejected or chain failure, 2 set-up error or timeout
  std::string message;
  bool mission_completed = false;
  std::vector<std::string> failures;   ///< why not
  scenario::Metrics metrics;
  std::string report_md;      ///< DIR/report.md, once written
};

/// Throws config::ConfigError for a bad scenario or sim_mode.
RunResult runScenario(const RunOptions& options);

/// manifest "inprocess": the scenario through libs/composition (no processes, no recorder:
/// the composition writes DIR/run.lcmlog), then the same analysis and report.
RunResult runInProcess(const RunOptions& options);

/// The DDS domain a run's bridge gets when none is given: 100 + (port - 7700) mod 60 for a
/// udpm URL (100..159, apart from the tests' own 170..179), so that runs on different LCM
/// ports do not share a DDS domain either; 0 for other URLs.
int ddsDomainFor(const std::string& lcm_url);

}  // namespace lcdr::experiment
