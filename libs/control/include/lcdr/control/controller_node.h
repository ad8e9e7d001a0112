// lcdr-controller's LCM side: POSE_ESTIMATE, TRAJECTORY, CONTROL_MODE and CABLE_STATE in;
// CABLE_CMD, CONTROLLER_STATUS and HEARTBEAT out. Every sample (CABLE_STATE) is answered by
// exactly one CABLE_CMD, and never a sample the actuator layer did not produce.
//
// Feedback, per sample k (docs/architecture.md, "Safety chain"):
//   1. POSE_ESTIMATE of k arrives in time and is healthy: the control step uses it.
//   2. The estimate of k is late (CABLE_STATE k+1 arrived first, or control.estimate_wait_ms
//      of wall time passed), or LOST: the controller answers from its own estimate of sample
//      k. It runs the estimator's algorithm (lcdr::estimation: stretch and tilt corrections,
//      the fit over all winches, the Kalman velocity) on every sample it receives, so that
//      the feedback keeps its character when it takes over. Reported as degraded ("own
//      kinematics"); while it lasts, each sample is answered as it arrives. It ends once 20
//      healthy estimates in a row, each of the newest sample, agree with the controller's
//      own. Only the newest sample is answered: a backlog after a stall is skipped, never
//      replayed.
//   3. No usable own estimate either (LOST too): the last feedback is extrapolated by
//      its velocity for up to control.extrapolate_max_ms.
//   Longer than control.fallback_max_s on 2, or past 3: a fault stop (Controller::stop),
//   still closed on the best feedback there is.
// Lockstep: a repeated CABLE_STATE (the simulator re-sends an unanswered one) is answered
// again with the same command, so a lost CABLE_CMD costs one re-send period, not a timeout.
//
// Every input is checked by lcdr::contract (the same rules as every other reader); a bad
// message is rejected (counted, reported in HEARTBEAT and CONTROLLER_STATUS), and the
// previous state stays. Sample times go through a contract::SampleClock.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/config/config.h"
#include "lcdr/contract/messages.h"
#include "lcdr/control/controller.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/estimation/estimator.h"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/trajectory_t.hpp"

namespace lcdr::control {

class ControllerNode {
 public:
  ControllerNode(const config::LcdrConfig& config, lcmio::Node& node);

  /// Runs until a stop is requested.
  void run();

  const Controller& controller() const { return controller_; }

  // Message handlers (public for in-process tests and log replay).
  void onEstimate(const pose_estimate_t& msg);
  void onTrajectory(const trajectory_t& msg);
  void onMode(const control_mode_t& msg);
  void onCableState(const cable_state_t& msg);
  /// Answers a pending sample whose estimate has waited control.estimate_wait_ms of
  /// monotonic time `now_us` (run() calls it when it wakes).
  void onTimer(std::int64_t now_us);
  /// When onTimer next has something to do (monotonic us), or -1.
  std::int64_t nextTimerUs() const;

  /// Feeds the controller's own estimator the newest sample once it is answered (run() calls
  /// it after every message; replay and tests may, or let the next CABLE_STATE do it). Off
  /// the sample -> command path; it allocates (the estimator's Ceres solve).
  void catchUp();

  /// Samples answered without their estimate (own kinematics or extrapolation), each once.
  std::int64_t fallbackSteps() const { return fallback_steps_; }

 private:
  struct Kinematics {
    std::int64_t utime = -1;
    bool ok = false;
    Eigen::Vector3d p_OM = Eigen::Vector3d::Zero();
    Eigen::Vector3d v_OM = Eigen::Vector3d::Zero();
  };
  void publish(const Output& out);
  void republish();
  void reject(const std::string& why);
  void feedOwnEstimator();
  const Kinematics* findKinematics(std::int64_t utime) const;
  void answerWithoutEstimate(std::int64_t utime, const std::string& why);
  void checkFallbackLimit(std::int64_t utime);

  config::LcdrConfig config_;
  lcmio::Node& node_;
  Controller controller_;
  contract::Bounds bounds_;
  model::RobotModel model_;
  contract::SampleClock clock_;
  std::int64_t wait_us_ = 0;
  std::int64_t fallback_max_us_ = 0;
  std::int64_t extrapolate_max_us_ = 0;
  std::int64_t period_us_ = 1000;
  // The newest sample and whether it has been answered.
  std::int64_t newest_utime_ = -1;
  std::int64_t newest_rx_mono_us_ = 0;
  bool newest_answered_ = true;
  std::int64_t last_answered_utime_ = -1;
  bool have_estimate_ = false;
  // Fallback state.
  bool in_fallback_ = false;
  int agree_count_ = 0;   // estimates in a row that agree with the kinematics, to leave the fallback
  std::int64_t fallback_since_utime_ = 0;
  std::string fallback_reason_;
  Eigen::Vector3d last_p_ = Eigen::Vector3d::Zero(), last_v_ = Eigen::Vector3d::Zero();
  std::int64_t last_feedback_utime_ = -1;
  std::array<Kinematics, 64> kinematics_{};   // the last samples' own kinematics, by utime
  std::int64_t last_trajectory_id_ = 0;        // the trajectory already handed to the controller
  std::int64_t fallback_steps_ = 0;
  // Workspace.
  estimation::Estimator own_estimator_;   // every sample, for the fallback (kinematicsOf)
  Eigen::VectorXd lengths_;     // the newest sample, for the own estimator
  Eigen::VectorXd tensions_;
  Eigen::VectorXd setpoints_;   // its setpoint_tension_n, usable when raw_setpoints_
  bool raw_setpoints_ = false;
  std::int64_t raw_utime_ = -1;
  std::uint32_t raw_bad_ = 0;
  bool raw_fed_ = true;
  std::int64_t& rejected_;
  std::int64_t& steps_;
  std::int64_t& stale_;
  std::int64_t& reanswered_;
  std::int64_t& skipped_;
  std::int64_t& refused_trajectories_;
  cable_cmd_t cmd_msg_{};
  controller_status_t status_msg_{};
  bool have_cmd_ = false;
};

}  // namespace lcdr::control
