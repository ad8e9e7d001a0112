// The control chain and the simulated robot in one process: SimulatorNode (lockstep),
// EstimatorNode, ControllerNode and PlannerNode, the processes' own classes, each on an
// in-process memq:// bus of its own, and the runner's part of lcdr-run (the mission at the
// settle time, the disturbance, RUN_MARKER). Nothing waits and no thread runs: each control
// period the simulator publishes step k, the messages are routed to their consumers in the
// order of docs/architecture.md's lockstep chain, and the simulator advances once its
// CABLE_CMD arrived:
//
//   CABLE_STATE      -> controller (sensor clock), estimator
//   POSE_ESTIMATE    -> controller, planner
//   CABLE_CMD        -> simulator
//   CONTROLLER_STATUS-> planner
//   TRAJECTORY       -> controller
//   MISSION_REQUEST  -> planner;  SIM_DISTURBANCE -> simulator
//
// A message is routed when it is published (first in, first out), so each consumer sees the
// order a lockstep multi-process run gives when every process answers before the next step.
// Everything published is written to an LCM log (lcm::LogFile, time stamp = sim time), which
// runlog::analyzeLog reads like a recording of lcdr-run.
//
// The simulator may run another config than the chain (the robot differs from its model).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "lcdr/config/config.h"
#include "lcdr/scenario/scenario.h"

namespace lcdr::composition {

struct CompositionOptions {
  scenario::Scenario scenario;
  config::LcdrConfig config;       ///< the chain's (estimator, controller, planner)
  config::LcdrConfig sim_config;   ///< the simulated robot's (same schema)
  std::string log_path;            ///< the log of every message; empty: none
  /// The mission goes out when the planner's clock reaches this sensor time [us] instead of
  /// at the scenario's settle time (to repeat a recorded run whose mission went out then).
  std::optional<std::int64_t> mission_utime;
  /// TRAJECTORY reaches the controller only once the step of this sensor time [us] has been
  /// answered (a recorded run's controller got it when the planner's process was scheduled).
  std::optional<std::int64_t> trajectory_utime;
  double max_sim_s = 120.0;        ///< gives up (exit 2) after this much sim time
};

struct CompositionResult {
  int exit_code = 0;               ///< 0 ok, 1 mission rejected, 2 set-up error or no end
  std::string message;
  std::int64_t steps = 0;          ///< control periods simulated
  double sim_s = 0.0;
  double wall_s = 0.0;
  double cpu_s = 0.0;              ///< CPU time of this process during the run (on a shared machine < wall)
  double realtimeFactor() const { return wall_s > 0.0 ? sim_s / wall_s : 0.0; }
  double cpuRealtimeFactor() const { return cpu_s > 0.0 ? sim_s / cpu_s : 0.0; }
  std::int64_t trajectory_start_utime = 0, trajectory_end_utime = 0;
  std::optional<std::int64_t> disturbance_utime;
  std::int64_t missed_deadlines = 0;  ///< steps the chain did not answer
  std::int64_t estimates = 0;         ///< POSE_ESTIMATEs
  std::int64_t estimates_degraded = 0, estimates_lost = 0;   ///< by health, whole run
  std::int64_t messages_logged = 0;
};

/// The options of one in-process run of the scenario at `scenario_path`, the one rule for every
/// tool that runs one (lcdr-run --deploy inprocess, lcdr-sweep): the chain's config is
/// `chain_config_path`, else the scenario's `config`, else `default_config_path`; the simulated
/// robot's is `sim_config_path`, else the chain's, with the scenario's encoder fault (the
/// simulator's alone). Throws config::ConfigError for a scenario with process_faults (they need
/// processes) and for an unusable file.
CompositionOptions scenarioOptions(const std::string& scenario_path, const std::string& chain_config_path,
                                   const std::string& sim_config_path, const std::string& default_config_path);

/// Runs the scenario to its end (trajectory end + after_s). Throws config::ConfigError or
/// std::invalid_argument for an unusable config or scenario, runlog::LogError-like
/// std::runtime_error if the log cannot be written.
CompositionResult runComposition(const CompositionOptions& options);

}  // namespace lcdr::composition
