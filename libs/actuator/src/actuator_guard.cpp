#include "lcdr/actuator/actuator_guard.h"

#include <cmath>

#include "lcdr/cable_state_t.hpp"

namespace lcdr::actuator {
namespace {

std::string checkArray(const std::vector<double>& v, int expected_size, const char* name, double lo,
                       double hi) {
  if (static_cast<int>(v.size()) != expected_size) {
    return std::string(name) + " has " + std::to_string(v.size()) + " entries, expected " +
           std::to_string(expected_size);
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) return std::string(name) + "[" + std::to_string(i) + "] is not finite";
    if (v[i] < lo || v[i] > hi) {
      return std::string(name) + "[" + std::to_string(i) + "] = " + std::to_string(v[i]) +
             " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    }
  }
  return "";
}

}  // namespace

const char* toString(ActuatorGuard::State state) {
  switch (state) {
    case ActuatorGuard::State::kStartup: return "startup";
    case ActuatorGuard::State::kActive: return "active";
    case ActuatorGuard::State::kDisabled: return "disabled";
    case ActuatorGuard::State::kBraked: return "braked";
  }
  return "unknown";
}

std::string validateCableCmd(const cable_cmd_t& cmd, const model::RobotModel& model, double t_max_n) {
  const int m = model.numCables(), n_w = model.numWinches();
  if (cmd.mode != cable_cmd_t::MODE_DISABLED && cmd.mode != cable_cmd_t::MODE_HOLD &&
      cmd.mode != cable_cmd_t::MODE_TRACK) {
    return "unknown mode " + std::to_string(cmd.mode);
  }
  if (cmd.num_cables != m) {
    return "num_cables = " + std::to_string(cmd.num_cables) + ", expected " + std::to_string(m);
  }
  if (cmd.num_winches != n_w) {
    return "num_winches = " + std::to_string(cmd.num_winches) + ", expected " + std::to_string(n_w);
  }
  std::string e = checkArray(cmd.cable_tension_n, m, "cable_tension_n", 0.0, t_max_n);
  if (!e.empty()) return e;
  e = checkArray(cmd.winch_speed_ff_mps, n_w, "winch_speed_ff_mps", -kMaxSpeedMps, kMaxSpeedMps);
  if (!e.empty()) return e;
  e = checkArray(cmd.winch_accel_ff_mps2, n_w, "winch_accel_ff_mps2", -kMaxAccelMps2, kMaxAccelMps2);
  if (!e.empty()) return e;
  if (static_cast<int>(cmd.winch_tension_n.size()) != n_w) {
    return "winch_tension_n has " + std::to_string(cmd.winch_tension_n.size()) + " entries, expected " +
           std::to_string(n_w);
  }
  for (int w = 0; w < n_w; ++w) {
    const double cap = t_max_n * static_cast<double>(model.winchCables()[static_cast<std::size_t>(w)].size());
    e = checkArray({cmd.winch_tension_n[static_cast<std::size_t>(w)]}, 1,
                   ("winch_tension_n[" + std::to_string(w) + "]").c_str(), 0.0, cap);
    if (!e.empty()) return e;
  }
  return "";
}

ActuatorGuard::ActuatorGuard(const config::LcdrConfig& config, const model::RobotModel& model)
    : model_(model),
      t_max_n_(config.limits.t_max_n),
      watchdog_us_(static_cast<std::int64_t>(config.rates.command_watchdog_ms * 1000.0)) {
  setpoint_.cable_tension_n.setZero(model.numCables());
  setpoint_.winch_tension_n.setZero(model.numWinches());
  setpoint_.winch_speed_ff_mps.setZero(model.numWinches());
  setpoint_.winch_accel_ff_mps2.setZero(model.numWinches());
}

bool ActuatorGuard::offer(const cable_cmd_t& cmd, std::int64_t now_us) {
  const std::string why = validateCableCmd(cmd, model_, t_max_n_);
  if (!why.empty()) {
    ++rejected_;
    last_was_rejected_ = true;
    last_rejection_ = "CABLE_CMD rejected: " + why;
    return false;
  }
  ++accepted_;
  last_was_rejected_ = false;
  last_valid_us_ = now_us;
  if (cmd.mode == cable_cmd_t::MODE_DISABLED) {
    state_ = State::kDisabled;   // also the acknowledgement that clears a watchdog latch
    setpoint_.mode = cmd.mode;
    return true;
  }
  if (state_ == State::kBraked) return true;   // latched: needs DISABLED first
  setpoint_.mode = cmd.mode;
  setpoint_.sensor_utime = cmd.sensor_utime;
  for (int k = 0; k < model_.numCables(); ++k) setpoint_.cable_tension_n[k] = cmd.cable_tension_n[static_cast<std::size_t>(k)];
  for (int w = 0; w < model_.numWinches(); ++w) {
    const auto i = static_cast<std::size_t>(w);
    setpoint_.winch_tension_n[w] = cmd.winch_tension_n[i];
    setpoint_.winch_speed_ff_mps[w] = cmd.winch_speed_ff_mps[i];
    setpoint_.winch_accel_ff_mps2[w] = cmd.winch_accel_ff_mps2[i];
  }
  state_ = State::kActive;
  return true;
}

void ActuatorGuard::tick(std::int64_t now_us) {
  if (!watchdog_enabled_ || state_ != State::kActive) return;
  if (now_us - last_valid_us_ > watchdog_us_) {
    state_ = State::kBraked;
    ++watchdog_trips_;
  }
}

std::int8_t ActuatorGuard::actuatorMode() const {
  switch (state_) {
    case State::kStartup: return cable_state_t::ACT_HOLD;
    case State::kActive: return setpoint_.mode == cable_cmd_t::MODE_TRACK ? cable_state_t::ACT_TRACK : cable_state_t::ACT_HOLD;
    case State::kDisabled: return cable_state_t::ACT_DISABLED;
    case State::kBraked: return cable_state_t::ACT_BRAKED;
  }
  return cable_state_t::ACT_BRAKED;
}

std::int32_t ActuatorGuard::faultBits() const {
  std::int32_t bits = 0;
  if (brakesOn()) bits |= cable_state_t::FAULT_BRAKED;
  if (state_ == State::kBraked) bits |= cable_state_t::FAULT_WATCHDOG;
  if (last_was_rejected_) bits |= cable_state_t::FAULT_COMMS;
  return bits;
}

}  // namespace lcdr::actuator
