// The actuator layer's own safety, shared by the simulator and the drive gateway
// (architecture.md, "Safety chain"): every CABLE_CMD is validated before it can reach a
// motor, and a watchdog brakes the winches when valid commands stop arriving.
//
//   - A command is rejected (counted, the previous valid one stays) if any size differs
//     from the robot, any number is non-finite, the mode is unknown, a cable tension is
//     outside [0, t_max], a winch setpoint outside [0, n_k t_max] (n_k cables on it), or
//     a feedforward speed or acceleration is absurd (> kMaxSpeedMps, kMaxAccelMps2).
//   - DISABLED: the drives are off and the brakes engaged.
//   - Watchdog (when enabled, i.e. in real time): no valid command for
//     rates.command_watchdog_ms -> braked and latched (FAULT_WATCHDOG). HOLD/TRACK
//     commands resume control only after an explicit DISABLED first (an operator or the
//     controller must acknowledge the stop).
//   - Before the first valid command the layer holds its start-up set (which the owner
//     chose, e.g. the static-hold tensions) and the watchdog is not armed.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"

namespace lcdr::actuator {

inline constexpr double kMaxSpeedMps = 10.0;      // no LCDR cable moves this fast
inline constexpr double kMaxAccelMps2 = 1000.0;

/// A validated command in the units the actuators use.
struct Setpoint {
  std::int8_t mode = cable_cmd_t::MODE_DISABLED;
  Eigen::VectorXd cable_tension_n;
  Eigen::VectorXd winch_tension_n;
  Eigen::VectorXd winch_speed_ff_mps;
  Eigen::VectorXd winch_accel_ff_mps2;
  std::int64_t sensor_utime = 0;
};

/// Returns an empty string if `cmd` is valid for the robot, else why not.
std::string validateCableCmd(const cable_cmd_t& cmd, const model::RobotModel& model, double t_max_n);

class ActuatorGuard {
 public:
  enum class State {
    kStartup,   ///< no valid command yet: the start-up set is applied
    kActive,    ///< following valid HOLD/TRACK commands
    kDisabled,  ///< DISABLED commanded: brakes on
    kBraked,    ///< watchdog tripped: brakes on, latched until DISABLED
  };

  ActuatorGuard(const config::LcdrConfig& config, const model::RobotModel& model);

  /// Offers a received command at (monotonic or sim) time now_us. Returns true if it
  /// was valid (then setpoint() may have changed), false if rejected.
  bool offer(const cable_cmd_t& cmd, std::int64_t now_us);

  /// Runs the watchdog at time now_us (call every control step).
  void tick(std::int64_t now_us);

  void setWatchdogEnabled(bool enabled) { watchdog_enabled_ = enabled; }

  State state() const { return state_; }
  bool brakesOn() const { return state_ == State::kDisabled || state_ == State::kBraked; }
  /// The last valid setpoint (meaningful in kActive).
  const Setpoint& setpoint() const { return setpoint_; }
  /// cable_state_t.ACT_* for CABLE_STATE.
  std::int8_t actuatorMode() const;
  /// cable_state_t.FAULT_* bits that apply to every winch: BRAKED while the brakes are
  /// on, WATCHDOG while the watchdog latch holds, COMMS while the most recent CABLE_CMD
  /// was rejected (the command link delivers unusable data).
  std::int32_t faultBits() const;

  std::int64_t rejected() const { return rejected_; }
  std::int64_t accepted() const { return accepted_; }
  std::int64_t watchdogTrips() const { return watchdog_trips_; }
  const std::string& lastRejection() const { return last_rejection_; }

 private:
  const model::RobotModel& model_;
  double t_max_n_;
  std::int64_t watchdog_us_;
  bool watchdog_enabled_ = true;
  State state_ = State::kStartup;
  Setpoint setpoint_;
  std::int64_t last_valid_us_ = 0;
  std::int64_t rejected_ = 0, accepted_ = 0, watchdog_trips_ = 0;
  std::string last_rejection_;
  bool last_was_rejected_ = false;
};

const char* toString(ActuatorGuard::State state);

}  // namespace lcdr::actuator
