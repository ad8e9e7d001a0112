// The figures of a run (lcdr-run's metrics.json; lcdr-report computes the same ones from
// a log): tracking error of the truth (SIM_TRUTH) against the mission's path (the
// TRAJECTORY the planner accepted, sampled at the truth's sim times, never the
// controller's setpoint, which freezes in HOLD), true tensions, the settling time after a
// disturbance (from its onset in SIM_TRUTH), the faults seen on the bus, the verdict
// (mission_completed and why not), loop latency (recorder-measured, and the actuator
// side's own figures from HEARTBEAT), missed deadlines, real-time factor.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace lcdr::scenario {

/// One control step as recorded: the truth (SIM_TRUTH) of a sensor sample and the
/// mission's path at the same sim time.
struct StepRecord {
  std::int64_t utime = 0;
  Eigen::Vector3d p_true = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_desired = Eigen::Vector3d::Zero();     ///< the mission's path at utime
  Eigen::Vector3d p_estimated = Eigen::Vector3d::Zero();   ///< CONTROLLER_STATUS.estimated_position_m
  double min_tension_n = 0.0, max_tension_n = 0.0;   ///< true tensions of the step
  bool has_truth = false;      ///< SIM_TRUTH of the step was received
  bool has_path = false;       ///< p_desired is known (a mission path covers the step)
  bool has_estimated = false;  ///< CONTROLLER_STATUS of the step was received
};

/// One fault event seen on the bus: a controller mode change to HOLD or DISABLED (or back to
/// TRACK after one), a POSE_ESTIMATE health change, a HEARTBEAT state change to DEGRADED or
/// FAULT, stale estimates counted by the controller. `process` and `reason` may come from
/// the bus: they are escaped wherever they are written (toJson, report.md).
struct FaultEvent {
  std::int64_t utime = 0;   ///< sim time [us]
  std::string process;
  std::string reason;
};

/// The actuator side's own timing of each sample -> command pair (the simulator or the drive
/// gateway, on its own clock), from the last HEARTBEAT that carried the counters.
struct ActuatorLatency {
  std::string process;                 ///< HEARTBEAT name it came from
  std::optional<double> p50_us, p99_us, max_us;
  std::optional<std::int64_t> late_commands;   ///< commands that missed their step
};

/// The bounds of the verdict (mission_completed). The path bound is the target "the circle
/// completes within 0.5 mm"; a cable below the slack threshold has lost its tension (t_min of
/// the config is 10-20 N, so 1 N is far below any commanded value but above the simulator's
/// rounding of a slack cable, 0).
/// The robot as the estimator identified it (docs/model.md §10), from the run's last
/// POSE_ESTIMATE that carried an identification.
struct IdentifiedModel {
  double compliance_scale = 1.0;                      ///< c = EA_model / EA_true
  double com_offset_x_m = 0.0, com_offset_y_m = 0.0;  ///< from the configured centre of mass, in {m}
};

constexpr double kDefaultPathBoundM = 0.5e-3;
constexpr double kSlackTensionN = 1.0;

struct Metrics {
  int steps = 0;                       ///< steps inside the mission window
  int incomplete_steps = 0;            ///< steps left out: no SIM_TRUTH, or no path at that time
  double rms_error_m = 0.0;            ///< |path - p_true| over the mission window
  double max_error_m = 0.0;
  double rms_estimation_error_m = 0.0; ///< |p_estimated - p_true| (steps with CONTROLLER_STATUS)
  double window_min_tension_n = 0.0, window_max_tension_n = 0.0;   ///< true tensions in the window
  double min_tension_n = 0.0, max_tension_n = 0.0;   ///< true tensions, all 9 cables, the whole run
  std::optional<double> settling_time_s;   ///< disturbance runs: from the onset seen in SIM_TRUTH
  std::optional<double> disturbance_peak_error_m;
  std::optional<std::int64_t> disturbance_onset_utime;    ///< first SIM_TRUTH step with a force
  std::optional<std::int64_t> disturbance_planned_utime;  ///< what the runner intended (RUN_MARKER)
  double loop_latency_us_p50 = 0.0, loop_latency_us_p99 = 0.0;   ///< recorder-measured
  int latency_samples = 0;
  std::optional<ActuatorLatency> actuator_latency;   ///< none: not measured
  std::optional<IdentifiedModel> identified;         ///< none: no estimate identified anything
  std::optional<double> latency_floor_us;            ///< one LCM round trip, given to the tool
  std::int64_t missed_deadlines = 0;
  double sim_realtime_factor = 0.0;
  std::int64_t lost_messages = 0;      ///< sent but not in the recording (seq gaps, every channel)
  // The verdict.
  bool mission_completed = false;
  std::vector<std::string> failures;   ///< why not (empty when completed)
  double path_bound_m = kDefaultPathBoundM;
  double slack_threshold_n = kSlackTensionN;
  std::int64_t mission_trajectory_id = 0;   ///< 0: none found
  std::vector<FaultEvent> faults;      ///< in time order, at most kMaxFaults
  std::int64_t faults_total = 0;       ///< including those left out of `faults`
};

/// At most this many fault events are kept (a flapping health would otherwise fill the file).
constexpr std::size_t kMaxFaults = 200;

/// Computes the tracking, window tension and settling figures over [from_utime, to_utime],
/// from the steps with both the truth and the path (a datagram lost on the way to the
/// recorder must not read as a 0.4 m error; such steps are counted as incomplete). The
/// settling time is measured from `disturbance_onset_utime` (when the force acted, from
/// SIM_TRUTH) until |error| stays below 2 % of its peak after the onset (docs/model.md §6).
Metrics computeMetrics(const std::vector<StepRecord>& steps, std::int64_t from_utime, std::int64_t to_utime,
                       std::optional<std::int64_t> disturbance_onset_utime);

/// p-th percentile (0..100) by nearest rank; 0 for an empty set.
double percentile(std::vector<double> values, double p);

/// `text` as the body of a JSON string (without the quotes): quote, backslash and control
/// characters escaped, bytes that are not valid UTF-8 replaced by U+FFFD, so any string from
/// the bus gives valid JSON.
std::string jsonEscape(const std::string& text);

/// The recorder latency's label (it is taken by a process that competes with the chain).
extern const char* const kRecorderLatencyLabel;

/// metrics.json, numbers at full precision; every string escaped (jsonEscape).
std::string toJson(const Metrics& m, const std::string& scenario_name);
void writeJson(const Metrics& m, const std::string& scenario_name, const std::string& path);

/// The per-step record as CSV (time, true / desired / estimated position, tensions).
void writeStepsCsv(const std::vector<StepRecord>& steps, const std::string& path);

}  // namespace lcdr::scenario
