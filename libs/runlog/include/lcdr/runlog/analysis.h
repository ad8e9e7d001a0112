// The analysis of a recorded run: one function that both lcdr-run (on the log it has
// just recorded) and lcdr-report (on any log, live or replayed) call, so their metrics
// are the same by construction.
//
// From the log it gathers, per control step (keyed by the sensor clock, CABLE_STATE.utime):
// the truth (SIM_TRUTH), the estimate (POSE_ESTIMATE), the controller's desired and
// estimated position and mode (CONTROLLER_STATUS), the commanded tensions (CABLE_CMD),
// and the recorder's time stamps of CABLE_STATE and CABLE_CMD (the loop latency, as one
// observer saw it). The metrics window and the disturbance come from the run's
// RUN_MARKER (lcdr-run); without one, from the first accepted mission (PLANNER_STATUS +
// its TRAJECTORY) and the last SIM_DISTURBANCE.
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

/// Everything recorded about one control step.
struct Step {
  std::int64_t utime = 0;                        ///< sensor clock [us]
  bool has_state = false, has_truth = false, has_estimate = false, has_status = false, has_cmd = false;
  Eigen::Vector3d p_true = Eigen::Vector3d::Zero();       ///< SIM_TRUTH
  Eigen::Vector3d p_estimate = Eigen::Vector3d::Zero();   ///< POSE_ESTIMATE
  Eigen::Vector3d p_desired = Eigen::Vector3d::Zero();    ///< CONTROLLER_STATUS
  Eigen::Vector3d p_controller = Eigen::Vector3d::Zero(); ///< CONTROLLER_STATUS.estimated_position_m
  std::array<double, 9> tension_true_n{};        ///< SIM_TRUTH, per cable
  std::array<double, 9> tension_cmd_n{};         ///< CABLE_CMD, per cable
  Eigen::Vector3d external_force_n = Eigen::Vector3d::Zero();
  int mode = -1;                                 ///< CONTROLLER_STATUS.mode
  int estimate_health = -1;                      ///< POSE_ESTIMATE.health
  std::int64_t state_log_us = 0, cmd_log_us = 0; ///< recorder time stamps
};

struct Analysis {
  std::string log_path;
  std::string scenario;                 ///< from RUN_MARKER, else the log's file name
  bool has_marker = false;              ///< the window came from a RUN_MARKER
  std::vector<ChannelStats> channels;
  std::int64_t events = 0;
  std::vector<Step> steps;              ///< sorted by utime
  std::optional<std::int64_t> window_start_utime, window_end_utime, disturbance_utime;
  std::vector<double> latencies_us;     ///< CABLE_STATE -> CABLE_CMD, recorder's clock
  scenario::Metrics metrics;
  std::vector<std::string> notes;       ///< how the window was found, what is missing, what is unreliable

  /// The steps' StepRecords for scenario::computeMetrics.
  std::vector<scenario::StepRecord> stepRecords() const;
};

/// Reads and analyses the log. Throws LogError if it cannot be read.
Analysis analyzeLog(const std::string& path);

}  // namespace lcdr::runlog
