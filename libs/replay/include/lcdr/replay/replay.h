// lcdr-replay's logic: feed a recorded run's inputs through the *library* code of the
// estimator and/or the controller (EstimatorNode, ControllerNode on an in-process
// memq:// bus, exactly as the processes run them), as fast as the CPU allows, write a new
// log with their outputs in place of the recorded ones, and compare the two.
//
//   stage                 fed from the log                                  replaces
//   estimator             CABLE_STATE                                       POSE_ESTIMATE
//   controller            CABLE_STATE, POSE_ESTIMATE, TRAJECTORY,           CABLE_CMD, CONTROLLER_STATUS
//                         CONTROL_MODE
//   estimator+controller  CABLE_STATE, TRAJECTORY, CONTROL_MODE             all three
//
// Each stage joins the replay where the live process joined the run: at the CABLE_STATE
// behind its first recorded output (a process started after the simulator misses the
// first samples, which lockstep re-sends until they are answered).
//
// Outputs are matched to the recorded ones by sensor_utime. Two messages are identical
// when their encodings are byte for byte equal once the fields that cannot repeat are
// cleared: seq (the publisher's counter) and solve_time_us (wall-clock time of the
// computation). On a lockstep run replayed with the config it ran with, every output is
// identical; with another config (gains, estimator settings) the comparison shows how
// much the change moves the estimate and the tensions on the same data.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "lcdr/config/config.h"

namespace lcdr::replay {

enum class Stages { kEstimator, kController, kEstimatorController };

/// "estimator", "controller", "estimator+controller" (also "controller+estimator").
std::optional<Stages> parseStages(const std::string& text);
std::string toString(Stages stages);

/// The comparison of one output channel.
struct OutputComparison {
  std::string channel;
  std::string quantity;                   ///< what max_abs_diff measures, e.g. "position [m]"
  std::int64_t recorded = 0;              ///< recorded messages (first per sensor_utime)
  std::int64_t replayed = 0;              ///< replayed messages
  std::int64_t compared = 0;              ///< pairs with the same sensor_utime
  std::int64_t identical = 0;
  std::int64_t different = 0;
  std::int64_t missing_in_replay = 0;     ///< recorded, but the replay produced none
  std::int64_t not_in_recording = 0;      ///< replayed, but the recording has none (lost by the recorder?)
  std::int64_t after_recording = 0;       ///< replayed answers after the last recorded one (the run was stopped)
  double max_abs_diff = 0.0;              ///< largest |recorded - replayed| of `quantity`
  std::int64_t first_difference_utime = -1;
};

struct ReplayResult {
  std::vector<OutputComparison> outputs;
  std::int64_t events = 0;                ///< events read from the log
  std::int64_t inputs_fed = 0;            ///< messages fed to the stages
  std::int64_t inputs_lost = 0;           ///< seq gaps in the fed channels: the replay saw less than the live stage
  double log_span_s = 0.0;                ///< recorder time the log spans
  double sim_span_s = 0.0;                ///< sensor time (CABLE_STATE.utime) the log spans
  double wall_s = 0.0;                    ///< time the replay took
  std::string cable_model;                ///< what the estimator was set to, and from where
  /// Where each replayed stage joined (event index of the CABLE_STATE behind its first
  /// recorded output; -1 = not replayed): a live process misses what was sent before it
  /// subscribed, and so does its replay.
  std::int64_t estimator_join_index = -1, controller_join_index = -1;
  /// Every output compared identical, nothing missing on either side.
  bool identical() const;
};

struct ReplayOptions {
  std::string log_path;
  std::string out_log;                    ///< empty: no new log
  Stages stages = Stages::kEstimatorController;
  config::LcdrConfig config;
  /// What the encoders measured (config::applyCableModel). Unset: the run's, from its
  /// RUN_MARKER; the config as it is for a log without one.
  std::optional<config::CableModel> cable_model;
  /// Called now and then with the fraction of the log done (0..1).
  std::function<void(double)> progress;
};

/// Replays; throws runlog::LogError if the log cannot be read or the new one written,
/// std::invalid_argument for a config the stages refuse.
ReplayResult replayLog(const ReplayOptions& options);

/// The comparison as a table, one line per output channel, and a verdict line.
std::string describe(const ReplayResult& result);

}  // namespace lcdr::replay
