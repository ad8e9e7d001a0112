// The figures of a run (lcdr-run's metrics.json; lcdr-report computes the same ones from
// a log): tracking error of the truth against the desired path, true tensions, the
// settling time after a disturbance, loop latency, missed deadlines, real-time factor.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace lcdr::scenario {

/// One control step as recorded: the truth (SIM_TRUTH) and the desired position
/// (CONTROLLER_STATUS) of the same sensor sample.
struct StepRecord {
  std::int64_t utime = 0;
  Eigen::Vector3d p_true = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_desired = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_estimated = Eigen::Vector3d::Zero();
  double min_tension_n = 0.0, max_tension_n = 0.0;   ///< true tensions of the step
  bool has_truth = false;    ///< SIM_TRUTH of the step was received
  bool has_status = false;   ///< CONTROLLER_STATUS of the step was received
};

struct Metrics {
  int steps = 0;                       ///< steps inside the mission window
  int incomplete_steps = 0;            ///< steps left out: SIM_TRUTH or CONTROLLER_STATUS not received
  double rms_error_m = 0.0;            ///< |p_desired - p_true| over the mission
  double max_error_m = 0.0;
  double rms_estimation_error_m = 0.0; ///< |p_estimated - p_true|
  double min_tension_n = 0.0, max_tension_n = 0.0;
  std::optional<double> settling_time_s;   ///< disturbance runs
  std::optional<double> disturbance_peak_error_m;
  double loop_latency_us_p50 = 0.0, loop_latency_us_p99 = 0.0;
  int latency_samples = 0;
  std::int64_t missed_deadlines = 0;
  double sim_realtime_factor = 0.0;
  std::int64_t lost_messages = 0;      ///< sent but not in the recording (seq gaps, every channel)
};

/// Computes the tracking, tension and settling figures over [from_utime, to_utime], from
/// the steps with both records (a datagram lost on the way to the recorder must not
/// read as a 0.4 m error; such steps are counted as incomplete). The
/// settling time is measured from `disturbance_utime` until |error| stays below 2% of
/// its peak (lcdr-model.md §6), with the error taken relative to the error just before
/// the step (so the tiny tracking error does not count).
Metrics computeMetrics(const std::vector<StepRecord>& steps, std::int64_t from_utime, std::int64_t to_utime,
                       std::optional<std::int64_t> disturbance_utime);

/// p-th percentile (0..100) by nearest rank; 0 for an empty set.
double percentile(std::vector<double> values, double p);

/// metrics.json, numbers at full precision.
std::string toJson(const Metrics& m, const std::string& scenario_name);
void writeJson(const Metrics& m, const std::string& scenario_name, const std::string& path);

/// The per-step record as CSV (time, true / desired / estimated position, tensions).
void writeStepsCsv(const std::vector<StepRecord>& steps, const std::string& path);

}  // namespace lcdr::scenario
