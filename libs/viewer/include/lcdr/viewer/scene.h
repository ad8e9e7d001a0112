// lcdr-viewer's scene state: what the browser page shows, built from the LCM messages the viewer
// hears (live or from a log), without any network or browser, so that it is unit-tested alone.
//
// Inputs (every one validated by lcdr::contract, the rules every reader uses, plus what the view
// itself needs; a bad message is rejected with the reason, counted by the caller and reported
// in HEARTBEAT, and changes nothing):
//   geometry        from the config: anchors p_OA, attachments p_MB, t_min / t_max, workspace box;
//   SIM_TRUTH       true pose p_Om, R_Om (quaternion) and the 9 true tensions (0 = slack);
//   POSE_ESTIMATE   estimated p_Om; it drives the trail and the plot history;
//   TRAJECTORY      the planned path, sampled with contract::trajectoryFromMessage (the receivers' converter);
//   CONTROLLER_STATUS  mode, reason, desired position, tracking error;
//   CABLE_CMD       commanded tensions; with CABLE_STATE the loop latency CABLE_STATE -> CABLE_CMD
//                   on the viewer's receive clock (the recorder's clock for a log);
//   HEARTBEAT       every process's state.
//
// Time: the scene's time axis (trail, plots, events) is the sensor clock (CABLE_STATE.utime, the
// sim time when simulated), so a log plays back with the same axis at any speed. History samples
// are taken from POSE_ESTIMATE at history_rate_hz of sensor time, kept for history_window_s.
//
// Frames: frameJson() makes the JSON text sent to one client. Each client has a Cursor; a new
// cursor (or one from before reset()) gets the full scene (geometry, path, whole history, events:
// a late client sees everything), later frames only what that client has not had yet. A frame the
// server drops for a slow client is therefore no loss: the next one carries the newest state and
// every history sample since the client's last frame.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/config/config.h"
#include "lcdr/contract/messages.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/trajectory_t.hpp"

namespace lcdr::viewer {

struct SceneOptions {
  double history_rate_hz = 30.0;    ///< trail / plot samples per second of sensor time
  double history_window_s = 30.0;   ///< sensor time kept in the history
  std::size_t max_events = 200;     ///< newest events kept
  double path_sample_s = 0.02;      ///< path sampling step [s]
  std::size_t max_path_points = 2000;
  std::size_t latency_window = 1000;   ///< latencies behind p50 / p99 / max
  /// A true tension below slack_fraction * t_min is drawn as slack (ODE's cables read exactly 0
  /// when slack; the margin keeps a cable that is about to go slack visible as such).
  double slack_fraction = 0.05;
  /// A process whose HEARTBEAT is older than this (receive clock) is shown SILENT [s].
  double heartbeat_timeout_s = 1.0;
  /// SIM_TRUTH / POSE_ESTIMATE / CONTROLLER_STATUS older than this (receive clock) is shown
  /// stale (the page dims it) [s].
  double stale_s = 0.5;
};

/// What a client has already received.
struct Cursor {
  std::int64_t epoch = -1;          ///< SceneState::epoch() of its last frame; -1 = nothing yet
  std::int64_t path_version = -1;
  std::uint64_t next_history = 0;   ///< absolute index of the first history sample it lacks
  std::uint64_t next_event = 0;
};

/// One sample of the trail and the plots.
struct HistorySample {
  double t_s = 0.0;                  ///< sensor time [s]
  Eigen::Vector3d p_OM_est = Eigen::Vector3d::Zero();   ///< estimated position [m]
  double error_norm_m = NAN;         ///< |X_d - X| from CONTROLLER_STATUS [m]
  std::array<double, 9> tension_n{}; ///< true tensions (SIM_TRUTH) where heard, else commanded [N]
  double latency_us = NAN;           ///< last CABLE_STATE -> CABLE_CMD latency [us]
};

struct Event {
  double t_s = 0.0;       ///< sensor time [s]
  std::string kind;       ///< "HOLD", "TRACK", "DISABLED", "FAULT", "DEGRADED", "LOST", "INFEASIBLE", "OK"
  std::string text;
};

struct LatencyFigures {
  double last_us = NAN, p50_us = NAN, p99_us = NAN, max_us = NAN;
  std::size_t samples = 0;
};

class SceneState {
 public:
  /// Throws std::invalid_argument if the options are not usable (rates and windows > 0) or the
  /// config has no cables.
  explicit SceneState(const config::LcdrConfig& config, SceneOptions options = {});

  // Each returns "" when the message was taken, else why it was rejected. rx_us: the receive
  // clock (monotonic live; the log's time stamps in playback).
  std::string onSimTruth(const sim_truth_t& msg, std::int64_t rx_us);
  std::string onPoseEstimate(const pose_estimate_t& msg, std::int64_t rx_us);
  std::string onTrajectory(const trajectory_t& msg, std::int64_t rx_us);
  std::string onControllerStatus(const controller_status_t& msg, std::int64_t rx_us);
  std::string onCableState(const cable_state_t& msg, std::int64_t rx_us);
  std::string onCableCmd(const cable_cmd_t& msg, std::int64_t rx_us);
  std::string onHeartbeat(const heartbeat_t& msg, std::int64_t rx_us);

  /// Forgets every message (a log seek); every cursor then gets the full scene again.
  void reset();
  std::int64_t epoch() const { return epoch_; }

  /// The JSON text of the next frame for a client at `cursor`, as of receive-clock time now_us;
  /// advances the cursor. `extra` (a JSON object text, may be "") is merged in under "app"
  /// (playback position, whether control is enabled, ...).
  std::string frameJson(Cursor& cursor, std::int64_t now_us, const std::string& extra = "") const;

  // Queries (tests, the process's status line).
  const std::deque<HistorySample>& history() const { return history_; }
  std::uint64_t historyBase() const { return history_base_; }
  const std::deque<Event>& events() const { return events_; }
  std::uint64_t eventBase() const { return event_base_; }
  LatencyFigures latency() const;
  const std::vector<Eigen::Vector3d>& pathPoints() const { return path_points_; }
  std::int64_t pathVersion() const { return path_version_; }
  /// Where the cables end on the platform (truth pose where heard, else the estimate) [m], and
  /// the tension shown per cable and whether it is slack.
  std::vector<Eigen::Vector3d> cableEnds_O() const;
  std::array<double, 9> shownTensions() const;
  std::array<bool, 9> slack() const;
  double sceneTime_s() const { return static_cast<double>(scene_utime_) * 1e-6; }
  std::size_t numCables() const { return cables_.size(); }

 private:
  void advanceSceneTime(std::int64_t sensor_utime);
  void addEvent(const std::string& kind, const std::string& text);
  void maybeSample(std::int64_t sensor_utime);

  SceneOptions options_;
  std::vector<config::CableConfig> cables_;
  double t_min_n_, t_max_n_;
  Eigen::Vector3d box_min_, box_max_;
  std::size_t num_winches_;
  contract::Bounds bounds_;
  std::string geometry_json_;

  std::int64_t epoch_ = 0;
  std::int64_t scene_utime_ = 0;

  std::optional<sim_truth_t> truth_;
  std::int64_t truth_rx_us_ = 0;
  std::optional<pose_estimate_t> pose_;
  std::int64_t pose_rx_us_ = 0;
  std::optional<controller_status_t> status_;
  std::int64_t status_rx_us_ = 0;
  std::optional<cable_cmd_t> cmd_;
  std::int64_t cmd_rx_us_ = 0;
  std::optional<cable_state_t> cable_state_;

  struct Process {
    heartbeat_t last;
    std::int64_t rx_us = 0;
  };
  std::map<std::string, Process> processes_;

  std::int64_t path_version_ = 0;
  std::int64_t trajectory_id_ = 0;
  double path_start_s_ = 0.0, path_duration_s_ = 0.0;
  std::vector<Eigen::Vector3d> path_points_;

  std::deque<HistorySample> history_;
  std::uint64_t history_base_ = 0;
  std::int64_t last_sample_utime_ = -1;

  std::deque<Event> events_;
  std::uint64_t event_base_ = 0;

  std::deque<std::pair<std::int64_t, std::int64_t>> state_rx_;   ///< (CABLE_STATE.utime, rx_us), newest last
  std::deque<double> latencies_us_;
  double last_latency_us_ = NAN;
};

}  // namespace lcdr::viewer
