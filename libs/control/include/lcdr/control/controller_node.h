// lcdr-controller's LCM side: POSE_ESTIMATE, TRAJECTORY, CONTROL_MODE and CABLE_STATE
// in; CABLE_CMD, CONTROLLER_STATUS and HEARTBEAT out. Event-driven: one control step
// per POSE_ESTIMATE, nothing between messages.
//
// Staleness is judged on the sensor clock, so it means the same in lockstep and in real
// time: when CABLE_STATE samples keep coming but no POSE_ESTIMATE newer than
// rates.estimate_stale_ms has arrived, the controller goes to HOLD at the last good
// estimate (latched, reported) and answers each further CABLE_STATE with that HOLD
// command, so the actuator layer keeps receiving valid setpoints.
//
// Every input is validated; a bad message is rejected (counted, reported in HEARTBEAT
// and CONTROLLER_STATUS), and the previous state stays.
#pragma once

#include <cstdint>
#include <string>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/config/config.h"
#include "lcdr/control/controller.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/trajectory_t.hpp"

namespace lcdr::control {

/// Converts and validates a TRAJECTORY; returns an error message, or "" and fills `out`.
std::string parseTrajectory(const trajectory_t& msg, const config::LcdrConfig& config,
                            trajectory::PiecewisePolynomial& out);

class ControllerNode {
 public:
  ControllerNode(const config::LcdrConfig& config, lcmio::Node& node);

  /// Runs until a stop is requested.
  void run();

  const Controller& controller() const { return controller_; }

  // Message handlers (public for in-process tests).
  void onEstimate(const pose_estimate_t& msg);
  void onTrajectory(const trajectory_t& msg);
  void onMode(const control_mode_t& msg);
  void onCableState(const cable_state_t& msg);

 private:
  void publish(const Output& out);
  void reject(const std::string& why);

  config::LcdrConfig config_;
  lcmio::Node& node_;
  Controller controller_;
  std::int64_t last_estimate_sensor_utime_ = 0;
  bool have_estimate_ = false;
  std::int64_t last_answered_utime_ = -1;
  std::int64_t last_trajectory_id_ = 0;   // the trajectory already handed to the controller
  std::int64_t stale_us_ = 0;
  std::int64_t& rejected_;
  std::int64_t& steps_;
  std::int64_t& stale_;
  cable_cmd_t cmd_msg_{};
  controller_status_t status_msg_{};
};

}  // namespace lcdr::control
