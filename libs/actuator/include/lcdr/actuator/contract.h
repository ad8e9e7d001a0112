// The actuator contract: what the robot side (the simulator's SimulatorNode and the drive
// gateway's DriveGateway) does with CABLE_CMD, written once so that a controller cannot
// tell simulation from hardware. Config section `actuator:` (config/lcdr.yaml).
//
// Validation (validateCableCmd; rejected commands are counted, the previous one stays):
//   - sizes equal to the robot, every number finite, a known mode;
//   - HOLD/TRACK: every cable tension in [t_min, t_max] and every winch setpoint in
//     [n_k t_min, n_k t_max] (n_k cables on winch k). One rule for both front ends: the
//     tension distribution never produces a tension below t_min, so a command below it is
//     malformed, and applying it would slacken a cable (the ideal model applies cable
//     tensions, the elastic one and the drives winch tensions: both must be taut);
//   - winch setpoint = the sum of its cables' tensions (within kWinchSumToleranceN): the
//     ideal model applies the cable tensions, the elastic model and the drives the winch
//     ones, so a mismatch would show in one model only;
//   - DISABLED: tensions in [0, t_max] (a disabled controller sends zeros);
//   - feedforward speed and acceleration within kMaxSpeedMps, kMaxAccelMps2;
//   - sensor_utime not newer than the newest sample taken (a command cannot answer a sample
//     the robot never produced).
//
// Command timing (a constant delay, so jitter inside the period has no effect): sample k is
// taken at step boundary k (sampleTaken). The command answering it (sensor_utime = utime of
// sample k) is due by boundary k + 1, where latch() takes the newest valid command received
// so far; it applies over step k + 1 -> k + 2, as a synchronous RPDO does. A boundary whose
// latched command does not answer the previous sample is a missed step; a valid command for
// an older sample is counted late, and is still used if it is the newest valid one (never an
// older one after a newer: no replay).
//
// Watchdog, hold, safe stop, latch (on the front end's clock, now_us):
//   - no valid command for actuator.watchdog_ms: kHolding. The layer brakes the platform
//     itself, tension-controlled (stopSetpoint): every step, from the measured winch lengths
//     and speeds, the platform position (closed-form FK) and velocity (least squares on the
//     winch length Jacobian), then the tensions (Eq. 22, in [t_min, t_max]) for a critically
//     damped return at actuator.stop_bandwidth_radps to the position where the braking
//     began, the acceleration changing by at most actuator.stop_jerk_mps3. A valid
//     HOLD/TRACK command resumes. Never a brake lock of moving drums (the cables would ring
//     down to slack);
//   - after actuator.hold_grace_ms more: kStopping, the same braking, latched.
//   - A new (or recovered) controller on the stopped robot: only a HOLD answering the current
//     sample, on time (sensor_utime = the newest sample taken), resumes control: its hold
//     point then comes from a position measured on the stopped robot, never from a frozen
//     estimate or an expired trajectory. TRACK and late HOLDs are refused (counted) during
//     the stop; DISABLED is taken but changes nothing (no brake lock of drums that may still
//     be moving). So a restarted controller resumes by itself with its first HOLD.
//   - DISABLED otherwise: drives off, brakes on. Before the first valid command the owner's
//     start-up set is applied and the watchdog is not armed.
//   - operatorDisable() (CONTROL_MODE DISABLED at the gateway): brakes on, whatever the state.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/tension/cable_bounds.h"
#include "lcdr/tension/tension_solver.h"

namespace lcdr::actuator {

inline constexpr double kMaxSpeedMps = 10.0;      // no LCDR cable moves this fast
inline constexpr double kMaxAccelMps2 = 1000.0;
inline constexpr double kWinchSumToleranceN = 1e-6;   // float sums of up to 2 tensions < 2 kN

/// A validated command in the units the actuators use.
struct Setpoint {
  std::int8_t mode = cable_cmd_t::MODE_DISABLED;
  Eigen::VectorXd cable_tension_n;
  Eigen::VectorXd winch_tension_n;
  Eigen::VectorXd winch_speed_ff_mps;
  Eigen::VectorXd winch_accel_ff_mps2;
  std::int64_t sensor_utime = -1;
};

/// Why a command was invalid; kNone if valid. The text comes from describe().
enum class Invalid : std::uint8_t {
  kNone, kMode, kNumCables, kNumWinches, kArraySize, kNotFinite, kCableTension, kWinchTension,
  kWinchSum, kSpeedFf, kAccelFf, kFutureSample,
};

/// Checks `cmd` against the robot and limits (not the time rule: see ActuatorContract).
/// Allocation-free; on failure `index` is the offending entry (or -1).
Invalid validateCableCmd(const cable_cmd_t& cmd, const model::RobotModel& model, const config::LimitsConfig& limits,
                         int* index = nullptr);
/// A readable reason (allocates; only on the rejection path).
std::string describe(Invalid why, int index, const cable_cmd_t& cmd, const model::RobotModel& model,
                     const config::LimitsConfig& limits);

class ActuatorContract {
 public:
  enum class State {
    kStartup,    ///< no valid command yet: the owner's start-up set applies
    kActive,     ///< following valid HOLD/TRACK commands
    kDisabled,   ///< DISABLED commanded: drives off, brakes on
    kHolding,    ///< watchdog: braking (stopSetpoint), a valid command resumes
    kStopping,   ///< safe stop (latched): the same braking goes on, see the header comment
  };
  /// What offer() did with a command.
  enum class Decision : std::uint8_t {
    kAccepted,        ///< valid, on time, newest
    kLate,            ///< valid, answers an older sample than the one due (still used if newest)
    kOutOfOrder,      ///< valid but older than a command already taken: dropped (no replay)
    kRejected,        ///< invalid (validateCableCmd)
    kResumeRefused,   ///< during the safe stop: TRACK, or a HOLD not for the current sample
  };

  ActuatorContract(const config::LcdrConfig& config, const model::RobotModel& model);

  /// Sample k was taken (and is being published) with this utime.
  void sampleTaken(std::int64_t sample_utime) { newest_sample_utime_ = sample_utime; }
  /// A received command at time now_us. Allocation-free unless it is rejected.
  Decision offer(const cable_cmd_t& cmd, std::int64_t now_us);
  /// Step boundary at now_us (before the next sampleTaken): takes the newest valid command
  /// for the next step, counts a missed step, runs the watchdog.
  void latch(std::int64_t now_us);
  /// CONTROL_MODE DISABLED from an operator: brakes on, the latch cleared.
  void operatorDisable();

  /// While braking() (kHolding, kStopping): the tensions to apply now, from the measured winch
  /// lengths [m] and speeds [m/s, + paying out]. Returns the setpoint (mode HOLD, no feedforward).
  const Setpoint& stopSetpoint(const Eigen::VectorXd& winch_length_m, const Eigen::VectorXd& winch_speed_mps);

  State state() const { return state_; }
  bool brakesOn() const { return state_ == State::kDisabled; }
  /// Torque control with the applied() setpoint (kActive); braking() uses stopSetpoint(),
  /// kStartup the owner's start-up set.
  bool following() const { return state_ == State::kActive; }
  /// kHolding or kStopping: no live controller, the layer brakes the platform itself.
  bool braking() const { return state_ == State::kHolding || state_ == State::kStopping; }
  /// The latched safe stop (only a HOLD for the current sample resumes).
  bool stopping() const { return state_ == State::kStopping; }
  /// The command latched for the current step (meaningful when following()).
  const Setpoint& applied() const { return applied_; }
  /// The newest valid HOLD/TRACK command not latched yet (nullptr if none): for actuators
  /// that act on reception (event-driven RPDOs), the one exception to the step timing.
  const Setpoint* newest() const {
    return have_pending_ && pending_.mode != cable_cmd_t::MODE_DISABLED ? &pending_ : nullptr;
  }
  /// cable_state_t.ACT_*: the mode applied; ACT_BRAKED for DISABLED-with-brakes is
  /// ACT_DISABLED, and the latched safe stop reports ACT_BRAKED (stopped by the layer).
  std::int8_t actuatorMode() const;
  /// cable_state_t.FAULT_* bits for every winch: BRAKED while the brakes are on, WATCHDOG
  /// while holding or stopping, COMMS while the most recent CABLE_CMD was rejected.
  std::int32_t faultBits() const;

  std::int64_t accepted() const { return accepted_; }
  std::int64_t rejected() const { return rejected_; }
  std::int64_t lateCommands() const { return late_; }
  std::int64_t outOfOrder() const { return out_of_order_; }
  std::int64_t refused() const { return refused_; }
  std::int64_t missedSteps() const { return missed_steps_; }
  std::int64_t watchdogHolds() const { return holds_; }
  std::int64_t safeStops() const { return stops_; }
  const std::string& lastRejection() const { return last_rejection_; }
  /// Where the safe stop brings the platform (valid in kStopping once stopSetpoint ran).
  const Eigen::Vector3d& stopPoint() const { return p_stop_; }

 private:
  void take(const cable_cmd_t& cmd);

  const model::RobotModel& model_;
  config::LimitsConfig limits_;
  std::int64_t watchdog_us_, stop_after_us_;
  double omega_;
  double max_jerk_mps3_, period_s_;
  State state_ = State::kStartup;
  Setpoint pending_, applied_, stop_;
  bool have_pending_ = false;
  std::int64_t newest_sample_utime_ = -1;
  std::int64_t due_utime_ = -1;          // sample whose answer the next latch expects
  std::int64_t last_valid_us_ = 0;
  bool last_was_rejected_ = false;
  std::int64_t accepted_ = 0, rejected_ = 0, late_ = 0, out_of_order_ = 0, refused_ = 0, missed_steps_ = 0,
               holds_ = 0, stops_ = 0;
  std::string last_rejection_;
  // Safe stop.
  tension::TensionSolver solver_;
  tension::CableBounds bounds_;   // the controller's band (the stop keeps the same margins)
  bool stop_started_ = false;
  Eigen::Vector3d p_stop_ = Eigen::Vector3d::Zero(), p_last_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_last_ = Eigen::Vector3d::Zero();   // the braking acceleration of the previous step
  Eigen::MatrixX3d J_;
  model::Matrix6Xd W_;
  Eigen::VectorXd t_;
};

const char* toString(ActuatorContract::State state);
const char* toString(ActuatorContract::Decision decision);

/// Sample -> command latency on the front end's monotonic clock: the publish time of each
/// sample, the receipt of the first valid command answering it. p50/p99/max over the last
/// kWindow pairs and since start (1 us bins up to kMaxBinUs, beyond that counted in the
/// last bin; max exact). Allocation-free after construction.
class LatencyMeter {
 public:
  static constexpr int kWindow = 1000;
  static constexpr int kMaxBinUs = 20000;
  struct Figures {
    std::int64_t p50_us = 0, p99_us = 0, max_us = 0, count = 0;
  };

  LatencyMeter();
  void published(std::int64_t sample_utime, std::int64_t mono_us);
  /// A valid command for `sensor_utime` received at mono_us; false if that sample was
  /// not published recently or was already answered.
  bool answered(std::int64_t sensor_utime, std::int64_t mono_us);
  Figures window() const;
  Figures sinceStart() const;

 private:
  static constexpr int kRing = 64;
  struct Pending {
    std::int64_t utime = -1, mono_us = 0;
    bool answered = true;
  };
  std::array<Pending, kRing> ring_{};
  int ring_next_ = 0;
  std::vector<std::int64_t> window_;
  int window_next_ = 0, window_count_ = 0;
  mutable std::vector<std::int64_t> scratch_;
  std::vector<std::int64_t> bins_;
  std::int64_t count_ = 0, max_us_ = 0;
};

/// Real-time pacing of a front end's steps on its monotonic clock: a tick every period. A
/// tick served more than half a period late re-anchors the grid at the present (an overrun):
/// the missed periods are skipped, never replayed as a burst of steps, so two steps are
/// never less than half a period apart.
class Pacer {
 public:
  Pacer(std::int64_t period_us, std::int64_t start_us) : period_us_(period_us), next_us_(start_us + period_us) {}
  /// When the next tick is due.
  std::int64_t next() const { return next_us_; }
  /// The due tick was served at now_us (>= next()); true if it was an overrun.
  bool served(std::int64_t now_us) {
    if (now_us - next_us_ > period_us_ / 2) {
      next_us_ = now_us + period_us_;
      ++overruns_;
      return true;
    }
    next_us_ += period_us_;
    return false;
  }
  std::int64_t overruns() const { return overruns_; }

 private:
  std::int64_t period_us_, next_us_;
  std::int64_t overruns_ = 0;
};

}  // namespace lcdr::actuator
