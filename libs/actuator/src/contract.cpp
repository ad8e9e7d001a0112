#include "lcdr/actuator/contract.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Cholesky>

#include "lcdr/cable_state_t.hpp"

namespace lcdr::actuator {
namespace {

int countOn(const model::RobotModel& model, int w) {
  return static_cast<int>(model.winchCables()[static_cast<std::size_t>(w)].size());
}

// The first entry of v outside [lo, hi] or non-finite; -1 if none. *not_finite says which.
int firstBad(const std::vector<double>& v, double lo, double hi, bool* not_finite) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      *not_finite = true;
      return static_cast<int>(i);
    }
    if (v[i] < lo || v[i] > hi) {
      *not_finite = false;
      return static_cast<int>(i);
    }
  }
  return -1;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

const char* toString(ActuatorContract::State state) {
  switch (state) {
    case ActuatorContract::State::kStartup: return "startup";
    case ActuatorContract::State::kActive: return "active";
    case ActuatorContract::State::kDisabled: return "disabled";
    case ActuatorContract::State::kHolding: return "holding";
    case ActuatorContract::State::kStopping: return "safe stop";
  }
  return "unknown";
}

const char* toString(ActuatorContract::Decision d) {
  switch (d) {
    case ActuatorContract::Decision::kAccepted: return "accepted";
    case ActuatorContract::Decision::kLate: return "late";
    case ActuatorContract::Decision::kOutOfOrder: return "out of order";
    case ActuatorContract::Decision::kRejected: return "rejected";
    case ActuatorContract::Decision::kResumeRefused: return "resume refused";
  }
  return "unknown";
}

Invalid validateCableCmd(const cable_cmd_t& cmd, const model::RobotModel& model, const config::LimitsConfig& limits,
                         int* index) {
  int dummy = -1;
  int& at = index ? *index : dummy;
  at = -1;
  const int m = model.numCables(), n_w = model.numWinches();
  if (cmd.mode != cable_cmd_t::MODE_DISABLED && cmd.mode != cable_cmd_t::MODE_HOLD &&
      cmd.mode != cable_cmd_t::MODE_TRACK) {
    return Invalid::kMode;
  }
  if (cmd.num_cables != m) return Invalid::kNumCables;
  if (cmd.num_winches != n_w) return Invalid::kNumWinches;
  if (static_cast<int>(cmd.cable_tension_n.size()) != m || static_cast<int>(cmd.winch_tension_n.size()) != n_w ||
      static_cast<int>(cmd.winch_speed_ff_mps.size()) != n_w || static_cast<int>(cmd.winch_accel_ff_mps2.size()) != n_w) {
    return Invalid::kArraySize;
  }
  const bool enabled = cmd.mode != cable_cmd_t::MODE_DISABLED;
  const double lo = enabled ? limits.t_min_n : 0.0;
  bool nf = false;
  if ((at = firstBad(cmd.cable_tension_n, lo, limits.t_max_n, &nf)) >= 0) {
    return nf ? Invalid::kNotFinite : Invalid::kCableTension;
  }
  for (int w = 0; w < n_w; ++w) {
    const double v = cmd.winch_tension_n[static_cast<std::size_t>(w)];
    const double n_k = countOn(model, w);
    at = w;
    if (!std::isfinite(v)) return Invalid::kNotFinite;
    if (v < n_k * lo - kWinchSumToleranceN || v > n_k * limits.t_max_n + kWinchSumToleranceN) return Invalid::kWinchTension;
    double sum = 0.0;
    for (int k : model.winchCables()[static_cast<std::size_t>(w)]) sum += cmd.cable_tension_n[static_cast<std::size_t>(k)];
    if (std::abs(v - sum) > kWinchSumToleranceN) return Invalid::kWinchSum;
  }
  if ((at = firstBad(cmd.winch_speed_ff_mps, -kMaxSpeedMps, kMaxSpeedMps, &nf)) >= 0) {
    return nf ? Invalid::kNotFinite : Invalid::kSpeedFf;
  }
  if ((at = firstBad(cmd.winch_accel_ff_mps2, -kMaxAccelMps2, kMaxAccelMps2, &nf)) >= 0) {
    return nf ? Invalid::kNotFinite : Invalid::kAccelFf;
  }
  at = -1;
  return Invalid::kNone;
}

std::string describe(Invalid why, int i, const cable_cmd_t& cmd, const model::RobotModel& model,
                     const config::LimitsConfig& limits) {
  const auto u = static_cast<std::size_t>(std::max(i, 0));
  const bool enabled = cmd.mode != cable_cmd_t::MODE_DISABLED;
  const double lo = enabled ? limits.t_min_n : 0.0;
  const std::string idx = "[" + std::to_string(i) + "]";
  switch (why) {
    case Invalid::kNone: return "";
    case Invalid::kMode: return "unknown mode " + std::to_string(cmd.mode);
    case Invalid::kNumCables:
      return "num_cables = " + std::to_string(cmd.num_cables) + ", expected " + std::to_string(model.numCables());
    case Invalid::kNumWinches:
      return "num_winches = " + std::to_string(cmd.num_winches) + ", expected " + std::to_string(model.numWinches());
    case Invalid::kArraySize: return "an array's length differs from num_cables / num_winches";
    case Invalid::kNotFinite: {
      // Which array: the first non-finite entry, in validation order.
      for (const auto& [name, v] : {std::pair<const char*, const std::vector<double>*>{"cable_tension_n", &cmd.cable_tension_n},
                                    {"winch_tension_n", &cmd.winch_tension_n},
                                    {"winch_speed_ff_mps", &cmd.winch_speed_ff_mps},
                                    {"winch_accel_ff_mps2", &cmd.winch_accel_ff_mps2}}) {
        for (std::size_t k = 0; k < v->size(); ++k) {
          if (!std::isfinite((*v)[k])) return std::string(name) + "[" + std::to_string(k) + "] is not finite";
        }
      }
      return "a value is not finite";
    }
    case Invalid::kCableTension:
      return "cable_tension_n" + idx + " = " + num(cmd.cable_tension_n[u]) + " is outside [" + num(lo) + ", " +
             num(limits.t_max_n) + "]" + (enabled ? " (t_min, t_max: HOLD/TRACK keep every cable taut)" : "");
    case Invalid::kWinchTension: {
      const double n_k = countOn(model, i);
      return "winch_tension_n" + idx + " = " + num(cmd.winch_tension_n[u]) + " is outside [" + num(n_k * lo) + ", " +
             num(n_k * limits.t_max_n) + "] (n_k [t_min, t_max])";
    }
    case Invalid::kWinchSum: {
      double sum = 0.0;
      for (int k : model.winchCables()[u]) sum += cmd.cable_tension_n[static_cast<std::size_t>(k)];
      return "winch_tension_n" + idx + " = " + num(cmd.winch_tension_n[u]) + " is not the sum of its cables' tensions (" +
             num(sum) + ")";
    }
    case Invalid::kSpeedFf:
      return "winch_speed_ff_mps" + idx + " = " + num(cmd.winch_speed_ff_mps[u]) + " is outside [-" + num(kMaxSpeedMps) +
             ", " + num(kMaxSpeedMps) + "]";
    case Invalid::kAccelFf:
      return "winch_accel_ff_mps2" + idx + " = " + num(cmd.winch_accel_ff_mps2[u]) + " is outside [-" +
             num(kMaxAccelMps2) + ", " + num(kMaxAccelMps2) + "]";
    case Invalid::kFutureSample:
      return "sensor_utime " + std::to_string(cmd.sensor_utime) + " is newer than any sample taken";
  }
  return "invalid";
}

ActuatorContract::ActuatorContract(const config::LcdrConfig& config, const model::RobotModel& model)
    : model_(model),
      limits_(config.limits),
      watchdog_us_(static_cast<std::int64_t>(std::llround(config.actuator.watchdog_ms * 1000.0))),
      stop_after_us_(static_cast<std::int64_t>(std::llround((config.actuator.watchdog_ms + config.actuator.hold_grace_ms) * 1000.0))),
      omega_(config.actuator.stop_bandwidth_radps),
      max_jerk_mps3_(config.actuator.stop_jerk_mps3),
      period_s_(1.0 / config.rates.control_rate_hz),
      solver_(model.numCables(), config.limits.t_min_n, config.limits.t_max_n),
      bounds_(model.numCables(), model.winchCables(), config.limits.t_min_n, config.limits.t_max_n,
              model.massKg() * model.gravity(), config.robot.com_uncertainty_m) {
  const int m = model.numCables(), n_w = model.numWinches();
  for (Setpoint* s : {&pending_, &applied_, &stop_}) {
    s->cable_tension_n.setZero(m);
    s->winch_tension_n.setZero(n_w);
    s->winch_speed_ff_mps.setZero(n_w);
    s->winch_accel_ff_mps2.setZero(n_w);
  }
  J_.setZero(n_w, 3);
  W_.setZero(6, m);
  t_.setZero(m);
  last_rejection_.reserve(256);
}

void ActuatorContract::take(const cable_cmd_t& cmd) {
  pending_.mode = cmd.mode;
  pending_.sensor_utime = cmd.sensor_utime;
  for (int k = 0; k < model_.numCables(); ++k) pending_.cable_tension_n[k] = cmd.cable_tension_n[static_cast<std::size_t>(k)];
  for (int w = 0; w < model_.numWinches(); ++w) {
    const auto i = static_cast<std::size_t>(w);
    pending_.winch_tension_n[w] = cmd.winch_tension_n[i];
    pending_.winch_speed_ff_mps[w] = cmd.winch_speed_ff_mps[i];
    pending_.winch_accel_ff_mps2[w] = cmd.winch_accel_ff_mps2[i];
  }
  have_pending_ = true;
}

ActuatorContract::Decision ActuatorContract::offer(const cable_cmd_t& cmd, std::int64_t now_us) {
  int index = -1;
  Invalid why = validateCableCmd(cmd, model_, limits_, &index);
  if (why == Invalid::kNone && cmd.sensor_utime > newest_sample_utime_) why = Invalid::kFutureSample;
  if (why != Invalid::kNone) {
    ++rejected_;
    last_was_rejected_ = true;
    last_rejection_ = "CABLE_CMD rejected: ";
    last_rejection_ += describe(why, index, cmd, model_, limits_);
    return Decision::kRejected;
  }
  last_was_rejected_ = false;
  last_valid_us_ = now_us;   // a live, sane controller: the watchdog is fed
  const std::int64_t taken = have_pending_ ? pending_.sensor_utime : applied_.sensor_utime;
  if (cmd.sensor_utime < taken) {
    ++out_of_order_;
    return Decision::kOutOfOrder;
  }
  if (state_ == State::kStopping && cmd.mode != cable_cmd_t::MODE_DISABLED &&
      (cmd.mode != cable_cmd_t::MODE_HOLD || cmd.sensor_utime != newest_sample_utime_)) {
    ++refused_;
    return Decision::kResumeRefused;
  }
  if (state_ == State::kStopping && cmd.mode == cable_cmd_t::MODE_DISABLED) {
    ++accepted_;
    return Decision::kAccepted;   // no brake lock while the stop may still be moving it
  }
  const bool late = cmd.sensor_utime < newest_sample_utime_;
  take(cmd);
  ++accepted_;
  if (late) {
    ++late_;
    return Decision::kLate;
  }
  return Decision::kAccepted;
}

void ActuatorContract::latch(std::int64_t now_us) {
  const bool following_before = following() || state_ == State::kHolding;
  const std::int64_t taken = have_pending_ ? pending_.sensor_utime : applied_.sensor_utime;
  if (following_before && newest_sample_utime_ >= 0 && taken < newest_sample_utime_) ++missed_steps_;
  if (have_pending_) {
    have_pending_ = false;
    if (pending_.mode == cable_cmd_t::MODE_DISABLED) {
      if (state_ != State::kStopping) state_ = State::kDisabled;
      applied_.mode = pending_.mode;
      applied_.sensor_utime = pending_.sensor_utime;
    } else {
      applied_ = pending_;   // same sizes: no allocation
      state_ = State::kActive;
      stop_started_ = false;
    }
  }
  const std::int64_t silent_us = now_us - last_valid_us_;
  if (state_ == State::kActive && silent_us > watchdog_us_) {
    // No live controller: brake at once (stopSetpoint), from the last safe tensions without the
    // feedforward of a motion nobody commands any more. Holding those tensions instead would
    // let the platform coast at path speed through the grace (docs/architecture.md, "Safety
    // chain"); a valid command still resumes.
    state_ = State::kHolding;
    ++holds_;
    stop_started_ = false;
    stop_ = applied_;
    stop_.winch_speed_ff_mps.setZero();
    stop_.winch_accel_ff_mps2.setZero();
  }
  if (state_ == State::kHolding && silent_us > stop_after_us_) {
    state_ = State::kStopping;   // the same braking, now latched
    ++stops_;
  }
}

void ActuatorContract::operatorDisable() {
  state_ = State::kDisabled;
  have_pending_ = false;
  applied_.mode = cable_cmd_t::MODE_DISABLED;
}

const Setpoint& ActuatorContract::stopSetpoint(const Eigen::VectorXd& winch_length_m,
                                               const Eigen::VectorXd& winch_speed_mps) {
  const model::ForwardKinematics fk = model_.forwardKinematics(winch_length_m, stop_started_ ? &p_last_ : nullptr);
  const Eigen::Vector3d p = fk.status == model::FkStatus::kOk ? fk.p_OM : p_last_;
  if (!stop_started_) {
    p_stop_ = p;
    a_last_.setZero();
    stop_started_ = true;
    solver_.resetWarmStart();
  }
  p_last_ = p;
  // Velocity: least squares on speed = J v (J the winch length Jacobian: all six winches).
  model_.winchLengthJacobian(p, J_);
  const Eigen::Matrix3d JtJ = J_.transpose() * J_;
  const Eigen::Vector3d Jts = J_.transpose() * winch_speed_mps;
  const Eigen::Vector3d v = JtJ.ldlt().solve(Jts);
  // Critically damped return to the stop point, bounded by the planner's acceleration limit.
  Eigen::Vector3d a = -2.0 * omega_ * v - omega_ * omega_ * (p - p_stop_);
  const double a_norm = a.norm();
  if (a_norm > limits_.max_accel_mps2) a *= limits_.max_accel_mps2 / a_norm;
  // Jerk-limited: a step of the winch torques rings the elastic cables against the drums'
  // inertia, and the undershoot of a full-deceleration step took a cable to half of t_min.
  const Eigen::Vector3d da = a - a_last_;
  const double da_max = max_jerk_mps3_ * period_s_;
  if (da.norm() > da_max) a = a_last_ + da * (da_max / da.norm());
  a_last_ = a;
  model_.wrenchMatrix(p, W_);
  bounds_.apply(W_, solver_);
  tension::Result r = solver_.solve(W_, model_.requiredWrench(a), t_);
  if (!r.ok()) r = solver_.solve(W_, model_.requiredWrench(Eigen::Vector3d::Zero()), t_);   // static balance
  if (r.ok()) {
    stop_.cable_tension_n = t_;
    model_.winchTensions(stop_.cable_tension_n, stop_.winch_tension_n);
  }   // else: keep the previous (taut) set
  stop_.mode = cable_cmd_t::MODE_HOLD;
  stop_.winch_speed_ff_mps.setZero();
  stop_.winch_accel_ff_mps2.setZero();
  return stop_;
}

std::int8_t ActuatorContract::actuatorMode() const {
  switch (state_) {
    case State::kStartup: return cable_state_t::ACT_HOLD;
    case State::kActive:
      return applied_.mode == cable_cmd_t::MODE_TRACK ? cable_state_t::ACT_TRACK : cable_state_t::ACT_HOLD;
    case State::kHolding: return cable_state_t::ACT_HOLD;
    case State::kDisabled: return cable_state_t::ACT_DISABLED;
    case State::kStopping: return cable_state_t::ACT_BRAKED;
  }
  return cable_state_t::ACT_BRAKED;
}

std::int32_t ActuatorContract::faultBits() const {
  std::int32_t bits = 0;
  if (brakesOn()) bits |= cable_state_t::FAULT_BRAKED;
  if (state_ == State::kHolding || state_ == State::kStopping) bits |= cable_state_t::FAULT_WATCHDOG;
  if (last_was_rejected_) bits |= cable_state_t::FAULT_COMMS;
  return bits;
}

// ---- LatencyMeter ------------------------------------------------------------------

LatencyMeter::LatencyMeter() : window_(kWindow, 0), scratch_(kWindow, 0), bins_(kMaxBinUs + 1, 0) {}

void LatencyMeter::published(std::int64_t sample_utime, std::int64_t mono_us) {
  Pending& p = ring_[static_cast<std::size_t>(ring_next_)];
  p.utime = sample_utime;
  p.mono_us = mono_us;
  p.answered = false;
  ring_next_ = (ring_next_ + 1) % kRing;
}

bool LatencyMeter::answered(std::int64_t sensor_utime, std::int64_t mono_us) {
  for (Pending& p : ring_) {
    if (p.utime != sensor_utime || p.answered) continue;
    p.answered = true;
    const std::int64_t us = std::max<std::int64_t>(0, mono_us - p.mono_us);
    window_[static_cast<std::size_t>(window_next_)] = us;
    window_next_ = (window_next_ + 1) % kWindow;
    window_count_ = std::min(window_count_ + 1, kWindow);
    ++bins_[static_cast<std::size_t>(std::min<std::int64_t>(us, kMaxBinUs))];
    ++count_;
    max_us_ = std::max(max_us_, us);
    return true;
  }
  return false;
}

LatencyMeter::Figures LatencyMeter::window() const {
  Figures f;
  f.count = window_count_;
  if (window_count_ == 0) return f;
  std::copy(window_.begin(), window_.begin() + window_count_, scratch_.begin());
  const auto begin = scratch_.begin(), end = scratch_.begin() + window_count_;
  const auto at = [&](double q) {
    const auto k = static_cast<std::ptrdiff_t>(std::ceil(q * window_count_)) - 1;
    std::nth_element(begin, begin + std::max<std::ptrdiff_t>(0, k), end);
    return *(begin + std::max<std::ptrdiff_t>(0, k));
  };
  f.p50_us = at(0.5);
  f.p99_us = at(0.99);
  f.max_us = *std::max_element(begin, end);
  return f;
}

LatencyMeter::Figures LatencyMeter::sinceStart() const {
  Figures f;
  f.count = count_;
  f.max_us = max_us_;
  if (count_ == 0) return f;
  const auto rank = [&](double q) { return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(q * count_))); };
  const std::int64_t r50 = rank(0.5), r99 = rank(0.99);
  std::int64_t cum = 0;
  bool have50 = false;
  for (int us = 0; us <= kMaxBinUs; ++us) {
    cum += bins_[static_cast<std::size_t>(us)];
    if (!have50 && cum >= r50) {
      f.p50_us = us;
      have50 = true;
    }
    if (cum >= r99) {
      f.p99_us = us;
      break;
    }
  }
  // Beyond the last bin the exact maximum is the best bound there is.
  if (f.p50_us >= kMaxBinUs) f.p50_us = max_us_;
  if (f.p99_us >= kMaxBinUs) f.p99_us = max_us_;
  return f;
}

}  // namespace lcdr::actuator
