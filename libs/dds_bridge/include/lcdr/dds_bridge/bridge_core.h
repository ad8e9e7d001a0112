// The DDS bridge's LCM side and its command handling, without DDS: BridgeCore subscribes the
// LCM inputs (POSE_ESTIMATE, CONTROLLER_STATUS, PLANNER_STATUS, HEARTBEAT) on an lcmio::Node,
// turns them into the samples for external supervisors (to an OutputSink: the DDS endpoint in
// the process, a recorder in unit tests), checks every incoming command and forwards the good
// ones as MISSION_REQUEST / CONTROL_MODE, and answers every command on the sink's ack.
//
// It publishes on LCM only MISSION_REQUEST and CONTROL_MODE (and the node's HEARTBEAT): never
// CABLE_CMD or anything below the planner / controller mode interface (docs/architecture.md, safety
// chain).
//
// Acks: a mission is REJECTED at once if it fails validateMission(), the rate limit, or reuses a
// request id; otherwise it is forwarded and acked with the planner's PLANNER_STATUS for the same
// request id (ACCEPTED / REJECTED and its reason), or REJECTED after dds.ack_timeout_ms without
// an answer. A mode request is acked ACCEPTED when CONTROLLER_STATUS shows the requested mode,
// REJECTED with the controller's mode_reason if it still shows another mode 200 ms after the
// request (the controller refused, e.g. TRACK with a stale estimate), or after ack_timeout_ms
// without CONTROLLER_STATUS.
//
// Staleness: an input older than dds.stale_ms is reported as not fresh with NaN values (never
// its old values); rt/lcdr/position is then not published at all, so a ROS 2 reader's deadline
// fires. LCM publishers that restart are simply heard again (their seq restarts; the bridge
// keeps the latest message of each channel).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>

#include "lcdr/config/config.h"
#include "lcdr/contract/messages.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/dds_bridge/logic.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/pose_estimate_t.hpp"

namespace lcdr::dds_bridge {

/// Where the bridge's outgoing samples go.
class OutputSink {
 public:
  virtual ~OutputSink() = default;
  virtual void publishState(const StateSample& state) = 0;
  /// rt/lcdr/position: the estimated position, only while the estimate is fresh.
  virtual void publishPosition(const Eigen::Vector3d& position_O, std::int64_t utime) = 0;
  virtual void publishHealth(const HealthSample& health) = 0;
  virtual void publishAck(const AckSample& ack) = 0;
};

/// How long a controller that shows another mode may take before a mode request is REJECTED [us].
inline constexpr std::int64_t kModeConfirm_us = 200000;

class BridgeCore {
 public:
  using Clock = std::function<std::int64_t()>;   ///< monotonic [us]

  /// Subscribes on `node`. `clock` (monotonic us) defaults to lcmio::monotonicUtime; the wall
  /// clock in samples is lcmio::wallUtime.
  BridgeCore(const config::LcdrConfig& config, lcmio::Node& node, OutputSink& sink, Clock clock = {});

  /// A command from a supervisor: validated, rate-limited, forwarded or REJECTED on the ack.
  void onMission(const MissionCommand& command);
  void onMode(const ModeCommand& command);

  /// Publishes what is due (state, position, health), acks what timed out, sets the node's
  /// heartbeat state. Call often (the process: after every LCM wake-up, at least every 5 ms).
  void tick();

  /// The state sample as of now (also what tick() publishes).
  StateSample currentState();
  HealthSample currentHealth();

  /// Microseconds until the next publication is due (for the poll timeout).
  std::int64_t untilDue();

 private:
  struct PendingMission {
    std::int64_t forwarded_us = 0;
  };
  struct PendingMode {
    std::int64_t request_id = 0;
    int mode = 0;
    std::int64_t forwarded_us = 0;
  };
  struct Process {
    heartbeat_t last;
    std::int64_t rx_us = 0;
  };

  void onPose(const pose_estimate_t& msg);
  void onControllerStatus(const controller_status_t& msg);
  void onPlannerStatus(const planner_status_t& msg);
  void onHeartbeat(const heartbeat_t& msg);
  void reject(std::uint8_t command, std::int64_t request_id, const std::string& reason);
  void ack(std::uint8_t command, std::int64_t request_id, std::uint8_t result, const std::string& reason);
  bool fresh(const std::optional<std::int64_t>& rx_us, std::int64_t now) const;
  /// Rate limit and duplicate id checks shared by both commands; "" = go on.
  std::string admit(std::int64_t request_id);
  /// Marks a forwarded request id as used (the last 10000 are remembered).
  void remember(std::int64_t request_id);

  const config::LcdrConfig& config_;
  const contract::Bounds bounds_ = contract::boundsFor(config_);
  lcmio::Node& node_;
  OutputSink& sink_;
  Clock clock_;
  TokenBucket bucket_;
  Decimator state_decimator_;
  Decimator health_decimator_;
  std::int64_t stale_us_;
  std::int64_t ack_timeout_us_;
  std::int64_t heartbeat_timeout_us_;

  pose_estimate_t pose_{};
  std::optional<std::int64_t> pose_rx_us_;
  controller_status_t status_{};
  std::optional<std::int64_t> status_rx_us_;
  planner_status_t planner_{};
  bool planner_seen_ = false;
  std::map<std::string, Process> processes_;

  std::map<std::int64_t, PendingMission> pending_missions_;
  std::optional<PendingMode> pending_mode_;
  std::set<std::int64_t> used_ids_;
  std::deque<std::int64_t> used_order_;   ///< bounded memory of used ids (oldest first)

  std::uint64_t state_seq_ = 0;
  std::uint64_t health_seq_ = 0;

  // Counters in HEARTBEAT (references into node_.counters()).
  std::int64_t& rejected_msgs_;
  std::int64_t& rx_missions_;
  std::int64_t& rx_modes_;
  std::int64_t& rejected_commands_;
  std::int64_t& rate_limited_;
  std::int64_t& forwarded_missions_;
  std::int64_t& forwarded_modes_;
  std::int64_t& acks_;
  std::int64_t& state_samples_;
  std::int64_t& stale_samples_;
};

}  // namespace lcdr::dds_bridge
