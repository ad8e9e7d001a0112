#include "lcdr/control/controller.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "lcdr/contract/messages.h"

namespace lcdr::control {
namespace {

constexpr double kMaxStepDt = 0.05;   // s: a longer gap between estimates is not integrated

}  // namespace

const char* toString(Mode mode) {
  switch (mode) {
    case Mode::kDisabled: return "DISABLED";
    case Mode::kHold: return "HOLD";
    case Mode::kTrack: return "TRACK";
  }
  return "UNKNOWN";
}

const char* toString(Feedback feedback) {
  // Feedback's values are CONTROLLER_STATUS's FEEDBACK_* (checked in controller_node.cpp).
  return contract::feedbackName(static_cast<int>(feedback));
}

Controller::Controller(const config::LcdrConfig& config)
    : config_(config),
      model_(config.robot),
      solver_(model_.numCables(), config.limits.t_min_n, config.limits.t_max_n),
      bounds_(model_.numCables(), model_.winchCables(), config.limits.t_min_n, config.limits.t_max_n,
              model_.massKg() * model_.gravity(), config.robot.com_uncertainty_m),
      delay_us_(static_cast<std::int64_t>(std::llround(config.control.actuation_delay_ms * 1e3))) {
  const int m = model_.numCables(), n_w = model_.numWinches();
  W_.resize(6, m);
  t_.setZero(m);
  t_feasible_.setZero(m);
  out_.cable_tension_n.setZero(m);
  out_.winch_tension_n.setZero(n_w);
  out_.winch_speed_ff_mps.setZero(n_w);
  out_.winch_accel_ff_mps2.setZero(n_w);
  out_.mode_reason = mode_reason_;
  J_ff_.setZero(n_w, 3);
  J_plus_.setZero(n_w, 3);
  J_minus_.setZero(n_w, 3);
}

std::string Controller::setTrajectory(const trajectory::PiecewisePolynomial& trajectory,
                                      std::int64_t start_utime, std::int64_t id) {
  if (fault_latched_) {
    return "trajectory " + std::to_string(id) + " refused: fault stop latched (" + mode_reason_ +
           "); send TRACK to acknowledge";
  }
  if (mode_ == Mode::kDisabled) return "trajectory " + std::to_string(id) + " refused: controller DISABLED";
  if (have_good_ && !hold_pending_) {
    // A resume never jumps: the new path must pass through the current setpoint now.
    const trajectory::Sample now = trajectory.evaluate((last_utime_ + delay_us_ - start_utime) * 1e-6);
    const double jump = (now.p_OM - setpoint_.p_OM).norm();
    if (jump > config_.control.max_setpoint_jump_m) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "trajectory %lld refused: its setpoint now is %.1f mm from the current one",
                    static_cast<long long>(id), jump * 1e3);
      return buf;
    }
  }
  reference_ = trajectory;
  reference_start_utime_ = start_utime;
  trajectory_id_ = id;
  mode_ = Mode::kTrack;
  mode_reason_ = "tracking trajectory " + std::to_string(id);
  return "";
}

void Controller::requestMode(Mode mode, const std::string& reason) {
  switch (mode) {
    case Mode::kDisabled:
      mode_ = Mode::kDisabled;
      mode_reason_ = reason;
      integrator_.setZero();
      has_feedback_ = false;
      reference_.reset();
      trajectory_id_ = 0;
      break;
    case Mode::kHold:
      stop(reason, false);
      break;
    case Mode::kTrack:
      // An explicit TRACK acknowledges a fault stop. It never resumes an old trajectory: the
      // reference stays what it is (at rest, or coming to rest) until a new trajectory.
      fault_latched_ = false;
      if (mode_ == Mode::kDisabled) {
        reference_.reset();
        hold_pending_ = true;   // from DISABLED: hold where the platform is now
      }
      mode_ = Mode::kTrack;
      mode_reason_ = reason;
      trajectory_id_ = 0;
      break;
  }
}

void Controller::stop(const std::string& reason, bool fault) {
  fault_latched_ = fault_latched_ || fault;
  mode_reason_ = reason;
  trajectory_id_ = 0;
  if (mode_ == Mode::kDisabled) {
    // From DISABLED (no tension): hold where the platform is at the next step.
    mode_ = Mode::kHold;
    reference_.reset();
    hold_pending_ = true;
    return;
  }
  mode_ = Mode::kHold;
  if (hold_pending_ || !have_good_) return;   // no setpoint yet: the first one is held
  const bool at_rest = setpoint_.v_OM.squaredNorm() == 0.0 && setpoint_.a_OM.squaredNorm() == 0.0;
  if (at_rest) {
    reference_.reset();
    return;
  }
  reference_ = trajectory::PiecewisePolynomial::stopFrom(setpoint_, config_.limits.max_accel_mps2);
  reference_start_utime_ = last_utime_ + delay_us_;   // setpoint_ is the reference at that time
}

trajectory::Sample Controller::referenceAt(std::int64_t utime) const {
  if (!reference_) {
    trajectory::Sample rest;
    rest.p_OM = setpoint_.p_OM;
    return rest;
  }
  return reference_->evaluate((utime - reference_start_utime_) * 1e-6);
}

void Controller::feedforward(const trajectory::Sample& desired) {
  if (!model_.isParallelogram()) {
    // The winch length s_w(p) includes the platform's rotation R_OM(p) (docs/model.md §15):
    // ds_w/dt = J_w v and d2s_w/dt2 = J_w a + (dJ_w/dt) v, with dJ/dt from a central
    // difference of J along the path over +-kDt (its error ~ (v kDt)^2 |d3s/dp3|: nil).
    constexpr double kDt = 1e-3;   // s
    model_.winchLengthJacobian(desired.p_OM, J_ff_);
    model_.winchLengthJacobian(desired.p_OM + kDt * desired.v_OM, J_plus_);
    model_.winchLengthJacobian(desired.p_OM - kDt * desired.v_OM, J_minus_);
    for (int w = 0; w < model_.numWinches(); ++w) {
      out_.winch_speed_ff_mps[w] = J_ff_.row(w).dot(desired.v_OM);
      out_.winch_accel_ff_mps2[w] = J_ff_.row(w).dot(desired.a_OM) +
                                    (J_plus_.row(w) - J_minus_.row(w)).dot(desired.v_OM) / (2.0 * kDt);
    }
    return;
  }
  // Cable k along the path: l = p + b_k - a_k, L = |l|, Ld = E.v, Ldd = E.a + (v.v - Ld^2) / L;
  // a winch pays out the mean of its cables (equal for a parallelogram, the case here).
  for (int w = 0; w < model_.numWinches(); ++w) {
    const auto& cables = model_.winchCables()[static_cast<std::size_t>(w)];
    double speed = 0.0, accel = 0.0;
    for (int k : cables) {
      const Eigen::Vector3d l = desired.p_OM + model_.attachments().col(k) - model_.anchors().col(k);
      const double L = l.norm();
      const Eigen::Vector3d e = l / L;
      const double L_dot = e.dot(desired.v_OM);
      speed += L_dot;
      accel += e.dot(desired.a_OM) + (desired.v_OM.squaredNorm() - L_dot * L_dot) / L;
    }
    out_.winch_speed_ff_mps[w] = speed / static_cast<double>(cables.size());
    out_.winch_accel_ff_mps2[w] = accel / static_cast<double>(cables.size());
  }
}

const Output& Controller::step(const Estimate& estimate) {
  out_.sensor_utime = estimate.sensor_utime;
  double dt = 0.0;
  if (have_last_utime_) dt = std::clamp((estimate.sensor_utime - last_utime_) * 1e-6, 0.0, kMaxStepDt);
  last_utime_ = estimate.sensor_utime;
  have_last_utime_ = true;

  const bool valid = estimate.healthy && estimate.p_OM.allFinite() && estimate.v_OM.allFinite();
  Eigen::Vector3d p = estimate.p_OM, v = estimate.v_OM;
  if (valid) {
    have_good_ = true;
    last_good_p_ = p;
  } else {
    p = last_good_p_;   // no information: act on the last good position, at rest
    v.setZero();
  }
  out_.feedback = estimate.source;
  out_.winch_speed_ff_mps.setZero();
  out_.winch_accel_ff_mps2.setZero();
  out_.trajectory_id = trajectory_id_;
  out_.p_estimated = p;

  if (!have_good_ || mode_ == Mode::kDisabled) {
    // Nothing to hold yet, or disabled: no tension (the actuator layer brakes).
    out_.mode = Mode::kDisabled;
    out_.mode_reason = have_good_ ? mode_reason_ : "waiting for a valid POSE_ESTIMATE";
    out_.cable_tension_n.setZero();
    out_.winch_tension_n.setZero();
    out_.solve_status = SolveStatus::kOk;
    out_.min_tension_n = out_.max_tension_n = 0.0;
    out_.error.setZero();
    out_.p_desired = p;
    out_.a_command.setZero();
    a_expected_.setZero();
    setpoint_ = trajectory::Sample{};
    setpoint_.p_OM = p;
    integrator_.setZero();
    has_feedback_ = false;
    out_.integrator = integrator_;
    return out_;
  }
  if (hold_pending_) {   // the first setpoint: where the platform is, at rest
    setpoint_ = trajectory::Sample{};
    setpoint_.p_OM = p;
    hold_pending_ = false;
  }

  // The command acts actuation_delay_ms after the sample (the actuator layer's fixed timing):
  // predict the state to then and take the reference there, so the known delay does not eat
  // into the loop's phase margin. The position is predicted with the acceleration the last
  // command gives the platform: the command without its integral term, since the integral is
  // the loop's estimate of what the model leaves out (an external force, a mass error) and
  // cancels it. Predicted with the whole command, the position was off by ki int(E) d^2 / 2
  // for as long as a force acted (13 um under the 20 N disturbance), and the integral, which
  // zeroes the predicted error, held the platform off the path by as much. The velocity keeps
  // the whole command: predicting it without the integral term too raised the disturbance's
  // overshoot (docs/stability.md). Its offset, I d, reaches a_pd through kd and leaves
  // kd I d^3 / 2 (~2 um at 20 N) of the position offset.
  const double d = config_.control.actuation_delay_ms * 1e-3;
  const std::int64_t act_utime = estimate.sensor_utime + delay_us_;
  if (valid && d > 0.0) {
    p = p + v * d + 0.5 * a_expected_ * d * d;
    v = v + out_.a_command * d;
  }

  // Desired state: the reference (the mission's trajectory, or a stop) at the time the command
  // acts, or the setpoint at rest.
  const trajectory::Sample desired = referenceAt(act_utime);
  setpoint_ = desired;
  if (reference_) feedforward(desired);

  // Eq. 19: a = Xdd_d + Kd Ed + Kp E + Ki int(E).
  const Eigen::Vector3d E = desired.p_OM - p;
  const Eigen::Vector3d Ed = desired.v_OM - v;
  const auto& g = config_.control;
  // The feedback through a first-order low-pass (control.feedback_lowpass_hz): the drums' and
  // the platform's rotation modes (70-85 Hz) are beyond the model of Eq. 12-17 and the loop
  // (6.4 Hz) need not act there; without it a faster velocity filter drove them unstable
  // (docs/model.md §6, "The feedback's low-pass").
  const Eigen::Vector3d feedback = g.kd.cwiseProduct(Ed) + g.kp.cwiseProduct(E);
  if (g.feedback_lowpass_hz > 0.0 && has_feedback_) {
    feedback_ += (1.0 - std::exp(-2.0 * M_PI * g.feedback_lowpass_hz * dt)) * (feedback - feedback_);
  } else {
    feedback_ = feedback;
  }
  has_feedback_ = true;
  const Eigen::Vector3d a_pd = desired.a_OM + feedback_;
  const Eigen::Vector3d a = a_pd + g.ki.cwiseProduct(integrator_);

  // Eq. 16 and 22 at the estimated position.
  model_.wrenchMatrix(p, W_);
  const model::Vector6d w = model_.requiredWrench(a);
  bounds_.apply(W_, solver_);
  const auto t0 = std::chrono::steady_clock::now();
  const tension::Result r = solver_.solve(W_, w, t_);
  out_.solve_time_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();

  if (r.ok()) {
    t_feasible_ = t_;
    have_feasible_ = true;
    out_.solve_status = r.saturated() ? SolveStatus::kSaturated : SolveStatus::kOk;
    out_.cable_tension_n = t_;
    // Anti-windup: integrate only while the requested wrench is delivered unsaturated.
    if (out_.solve_status == SolveStatus::kOk && valid) {
      integrator_ += E * dt;
      const double lim = g.integrator_limit_ms;
      integrator_ = integrator_.cwiseMax(-lim).cwiseMin(lim);
    }
  } else {
    out_.solve_status = SolveStatus::kInfeasible;
    if (!have_feasible_) {
      // Never solved yet: fall back to the static-hold set at this position, if any.
      solver_.resetWarmStart();
      if (solver_.solve(W_, model_.requiredWrench(Eigen::Vector3d::Zero()), t_).ok()) {
        t_feasible_ = t_;
        have_feasible_ = true;
      }
    }
    out_.cable_tension_n = t_feasible_;   // keep the last feasible tensions
  }
  model_.winchTensions(out_.cable_tension_n, out_.winch_tension_n);
  out_.min_tension_n = out_.cable_tension_n.minCoeff();
  out_.max_tension_n = out_.cable_tension_n.maxCoeff();
  out_.mode = mode_;
  out_.mode_reason = mode_reason_;
  out_.p_desired = desired.p_OM;
  out_.error = E;
  out_.integrator = integrator_;
  out_.a_command = a;
  a_expected_ = a_pd;
  return out_;
}

}  // namespace lcdr::control
