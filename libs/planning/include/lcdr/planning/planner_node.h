// The planner process's logic (services/planner/main.cpp only parses arguments): Planner
// (planner.h) behind LCM.
//
// Consumes MISSION_REQUEST and POSE_ESTIMATE; publishes TRAJECTORY, PLANNER_STATUS and HEARTBEAT.
//
//   MISSION_REQUEST  every decoded request is answered once on PLANNER_STATUS, ACCEPTED or
//                    REJECTED with a reason, echoing its request_id (also an invalid one, so the
//                    sender learns why). A request that fails validation (fromMessage: unknown
//                    kind, non-finite values, inconsistent num_waypoints ...) also counts in
//                    rejected_msgs; one that does not decode counts in decode_errors (lcmio::Node)
//                    and cannot be answered. Requests are queued by the handler and planned in the
//                    loop, one at a time, so a long path check never runs inside an LCM handler.
//                    On ACCEPTED with motion, TRAJECTORY is published first, then the status.
//   POSE_ESTIMATE    the planner's clock and, at rest with no trajectory, its position (see
//                    planner.h). Invalid ones (contract::validatePoseEstimate, or a sensor_utime
//                    out of line with the clock: contract::SampleClock) count in rejected_msgs and
//                    are ignored.
//   CONTROLLER_STATUS what the controller does with the plan. A mission is refused while the
//                    controller is DISABLED or in a latched fault stop (it would refuse the path),
//                    and a trajectory the controller stopped following (a fault stop, an operator
//                    HOLD, a refused path) ends with REJECTED "not completed: ..." and the
//                    controller's reason instead of COMPLETED. Without any CONTROLLER_STATUS (a
//                    planner on its own) every trajectory completes on time, as before.
//   TRAJECTORY       on acceptance, and again every kRepublishPeriod_us of sensor time (same id),
//                    so a controller that starts late still gets it. Until the controller has
//                    taken it up (CONTROLLER_STATUS tracking its id), and at most until kTakeOverUs
//                    after its start, every kTakeUpRepublishPeriod_us: a large TRAJECTORY is
//                    several UDP fragments, and one lost on a busy host would otherwise cost the
//                    mission (the next 1 Hz send comes after the take-over deadline). The latest
//                    trajectory is re-published also after it has ended: the point it ended at is
//                    the planner's reference, and a restarted controller should hold it too.
//   PLANNER_STATUS   the answers; ACTIVE with progress 0..1 every kActivePeriod_us of sensor time
//                    while a trajectory runs; COMPLETED (progress 1) once when it ends. A
//                    trajectory replaced before its end (by a STOP) gets no COMPLETED: the status
//                    of its replacement names the new trajectory id.
//   HEARTBEAT        at rates.heartbeat_rate_hz; counters requests, accepted, rejected (answers),
//                    rejected_msgs (invalid input messages), clock_resets, late_estimates, plus
//                    lcmio's rx_*/tx_* and decode_errors. State STARTING until the first POSE_ESTIMATE, then
//                    RUNNING, DEGRADED while estimates are stale.
//
// Planning with a stale clock would be unsafe (a trajectory planned while the sensor clock is
// frozen would be in the past, by the time estimates resume, for a controller on the same clock),
// so every request is refused while no POSE_ESTIMATE has arrived for estimate_stale_ms of wall
// time. After planning a motion from rest, the node handles what arrived meanwhile (POSE_ESTIMATEs
// advance the clock; requests are queued) before it commits, so the start lead is counted from the
// clock as it is when the trajectory is published, however long the check took.
//
// Time stamps (utime) of published messages are the planner's clock (the latest sensor_utime).
#pragma once

#include <cstdint>
#include <deque>
#include <string>

#include "lcdr/config/config.h"
#include "lcdr/contract/messages.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/planning/planner.h"
#include "lcdr/pose_estimate_t.hpp"

namespace lcdr::planning {

/// PLANNER_STATUS ACTIVE period while a trajectory runs [us of sensor time] (10 Hz).
inline constexpr std::int64_t kActivePeriod_us = 100000;
/// TRAJECTORY re-publication period [us of sensor time] (1 Hz).
inline constexpr std::int64_t kRepublishPeriod_us = 1000000;
/// A started trajectory the controller has not taken up after this [us of sensor time] was
/// refused by it (the controller takes a new trajectory at its next step).
inline constexpr std::int64_t kTakeOverUs = 200000;
/// TRAJECTORY re-publication period until the controller has taken it up [us of sensor time].
inline constexpr std::int64_t kTakeUpRepublishPeriod_us = 50000;
/// Requests waiting to be planned beyond this are refused at once ("queue full").
inline constexpr std::size_t kMaxQueuedRequests = 64;

struct PlannerNodeOptions {
  /// Id of the first trajectory (see Planner); main() passes the wall-clock time in us.
  std::int64_t first_trajectory_id = 1;
  /// Requests are refused when the latest POSE_ESTIMATE is older than this, in wall time [ms].
  double estimate_stale_ms = 500.0;
};

class PlannerNode {
 public:
  /// Subscribes on `node`. Throws config::ConfigError like Planner.
  PlannerNode(const config::LcdrConfig& config, lcmio::Node& node, const PlannerNodeOptions& options = {});

  /// Waits up to timeout_ms for LCM traffic, handles it, plans the queued requests and sends the
  /// heartbeat when due. Never throws for anything a message contains.
  void spinOnce(int timeout_ms);
  /// The same through lcmio::NodeLoop::spin (100 ms idle wait) until a stop is requested;
  /// then a STOPPING heartbeat.
  void run();

  const Planner& planner() const { return planner_; }
  lcmio::Node& node() { return node_; }

 private:
  void onRequest(const mission_request_t& msg);
  void onPose(const pose_estimate_t& msg);
  void onControllerStatus(const controller_status_t& msg);
  void processQueue();
  void answer(const mission_request_t& msg);
  void drain();
  void periodic();
  void afterWake();   // the queued requests planned, the estimate's staleness reported
  void publishStatus(std::int64_t request_id, std::int8_t status, const std::string& reason,
                     std::int64_t trajectory_id, double progress);
  void publishTrajectory();
  bool estimateStale(std::string* reason) const;

  config::LcdrConfig config_;
  contract::Bounds bounds_ = contract::boundsFor(config_);
  // Estimates may pause for seconds (an estimator restart): a wider jump than a sample stream's.
  contract::SampleClock clock_ = contract::SampleClock(10'000'000, 20);
  PlannerNodeOptions options_;
  lcmio::Node& node_;
  Planner planner_;
  std::deque<mission_request_t> queue_;
  std::int64_t last_pose_mono_us_ = 0;     // monotonic time of the latest valid POSE_ESTIMATE, 0 = none
  std::int64_t last_active_utime_ = 0;     // sensor time of the last ACTIVE status
  std::int64_t last_published_utime_ = 0;  // sensor time of the last TRAJECTORY
  std::int64_t completed_id_ = 0;          // trajectory whose COMPLETED has been sent
  bool draining_ = false;
  // The controller, as its CONTROLLER_STATUS says.
  bool have_controller_ = false;
  std::int8_t controller_mode_ = controller_status_t::MODE_DISABLED;
  bool controller_fault_ = false;
  std::string controller_reason_;
  std::int64_t followed_id_ = 0;    // the active trajectory the controller has been seen tracking
  std::int64_t abandoned_id_ = 0;   // ... and then stopped tracking
  std::string abandoned_reason_;
  std::int64_t& requests_;
  std::int64_t& accepted_;
  std::int64_t& rejected_;
  std::int64_t& rejected_msgs_;
  std::int64_t& clock_resets_;
  std::int64_t& late_estimates_;
};

}  // namespace lcdr::planning
