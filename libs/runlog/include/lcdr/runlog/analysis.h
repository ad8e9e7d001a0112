// The analysis of a recorded run: one function that both lcdr-run (on the log it has
// just recorded) and lcdr-report (on any log, live or replayed) call, so their metrics
// and their verdict are the same by construction.
//
// From the log it gathers, per control step (keyed by the sensor clock, CABLE_STATE.utime):
// the truth (SIM_TRUTH), the estimate (POSE_ESTIMATE), the controller's setpoint, estimated
// position and mode (CONTROLLER_STATUS), the commanded tensions (CABLE_CMD), and the
// recorder's time stamps of CABLE_STATE and CABLE_CMD (the loop latency, as one observer saw
// it). The metrics window and the disturbance intent come from the run's RUN_MARKER
// (lcdr-run); without one, from the first accepted mission (PLANNER_STATUS + its TRAJECTORY)
// and the last SIM_DISTURBANCE.
//
// The tracking error is the truth against the mission's path: the TRAJECTORY that
// PLANNER_STATUS names as accepted for the run's request id, converted with the planner's
// own contract::trajectoryFromMessage and sampled at each SIM_TRUTH utime (t - start_utime, as the
// controller samples it). Never against the controller's setpoint, which in HOLD is the hold
// point. The disturbance's onset is the first SIM_TRUTH step with a non-zero
// external_force_n, whatever the runner intended.
//
// The verdict (Metrics::mission_completed, Metrics::failures): the mission is completed when
//  - its trajectory is in the log and the truth covers it to its end (at most 1 % of the
//    window's steps without SIM_TRUTH);
//  - the controller took the mission's trajectory up (TRACK with its id) within
//    kTrackStartGraceS of its start and never left TRACK (no HOLD, no DISABLED) nor that
//    trajectory until the window's end;
//  - no cable of the truth went below kSlackTensionN between the first CABLE_CMD and the end
//    of the run (the END marker, else the last CABLE_CMD);
//  - the truth stayed within path_bound_m of the path; in a disturbance run the transient from
//    the onset until it settles (2 % of its peak) is exempt, but it must settle at least
//    kSettleMarginS before the window ends, and a planned disturbance must have acted.
//
// Everything from the bus is untrusted: RUN_MARKERs are checked (a scenario name of
// [A-Za-z0-9_.-]{1,64}, a sane window that starts where the trajectory the planner accepted
// for the marker's request id starts, the same scenario and cable model as the run's first
// such marker; the rest are rejected and counted), messages with an unknown enum are
// left out and counted, and strings (mode_reason, HEARTBEAT names and errors) are cut to
// kMaxBusString bytes here, with control characters replaced by '?', and escaped by whoever
// writes them to a file (scenario::jsonEscape, report::markdownText, report::gnuplotText).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lcdr/runlog/log_reader.h"
#include "lcdr/scenario/metrics.h"

namespace lcdr::runlog {

/// A disturbance transient must have settled this long before the window ends [s]: one that
/// is still moving at the end has not settled at all.
constexpr double kSettleMarginS = 0.1;
/// The controller must take the mission's trajectory up (TRACK with its id) within this long
/// of the trajectory's start [s]: the planner dates a trajectory "now", so the controller
/// receives it a few steps after its start; the path bound applies from the start anyway.
constexpr double kTrackStartGraceS = 0.05;
/// Strings from the bus are cut to this many bytes.
constexpr std::size_t kMaxBusString = 200;

/// Everything recorded about one control step.
struct Step {
  std::int64_t utime = 0;                        ///< sensor clock [us]
  bool has_state = false, has_truth = false, has_estimate = false, has_status = false, has_cmd = false;
  bool has_path = false;                         ///< the mission's path covers this step
  Eigen::Vector3d p_true = Eigen::Vector3d::Zero();       ///< SIM_TRUTH
  Eigen::Vector3d p_estimate = Eigen::Vector3d::Zero();   ///< POSE_ESTIMATE
  Eigen::Vector3d p_path = Eigen::Vector3d::Zero();       ///< the mission's path at utime
  Eigen::Vector3d p_desired = Eigen::Vector3d::Zero();    ///< CONTROLLER_STATUS setpoint (HOLD: the hold point)
  Eigen::Vector3d p_controller = Eigen::Vector3d::Zero(); ///< CONTROLLER_STATUS.estimated_position_m
  std::array<double, 9> tension_true_n{};        ///< SIM_TRUTH, per cable
  std::array<double, 9> tension_cmd_n{};         ///< CABLE_CMD, per cable
  Eigen::Vector3d external_force_n = Eigen::Vector3d::Zero();
  int mode = -1;                                 ///< CONTROLLER_STATUS.mode
  std::int64_t trajectory_id = 0;                ///< CONTROLLER_STATUS.trajectory_id
  int estimate_health = -1;                      ///< POSE_ESTIMATE.health
  std::int64_t state_log_us = 0, cmd_log_us = 0; ///< recorder time stamps
};

struct AnalysisOptions {
  double path_bound_m = scenario::kDefaultPathBoundM;   ///< the verdict's bound on |truth - path|
  std::optional<double> latency_floor_us;               ///< one LCM round trip, for the report's ratio
};

struct Analysis {
  std::string log_path;
  std::string scenario;                 ///< from RUN_MARKER (checked), else the log's file name
  bool has_marker = false;              ///< the window came from a RUN_MARKER
  std::vector<ChannelStats> channels;
  std::int64_t events = 0;
  std::vector<Step> steps;              ///< sorted by utime
  std::optional<std::int64_t> window_start_utime, window_end_utime;
  std::optional<std::int64_t> disturbance_utime;          ///< the onset (SIM_TRUTH), for the plots
  std::optional<std::int64_t> trajectory_end_utime;       ///< end of the mission's path
  std::vector<double> latencies_us;     ///< CABLE_STATE -> CABLE_CMD, recorder's clock
  std::int64_t rejected_messages = 0;   ///< bus messages the analysis refused (see notes)
  scenario::Metrics metrics;
  std::vector<std::string> notes;       ///< how the window was found, what is missing, what is unreliable

  /// The steps' StepRecords for scenario::computeMetrics.
  std::vector<scenario::StepRecord> stepRecords() const;
};

/// Reads and analyses the log. Throws LogError if it cannot be read.
Analysis analyzeLog(const std::string& path, const AnalysisOptions& options = {});

/// True for a name lcdr-run could have put on RUN_MARKER: [A-Za-z0-9_.-]{1,64}.
bool validScenarioName(const std::string& name);

}  // namespace lcdr::runlog
