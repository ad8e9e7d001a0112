#include "lcdr/control/controller_node.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/heartbeat_t.hpp"

namespace lcdr::control {

// The controller's enums are the message's constants (docs/architecture.md, "The LCM contract").
static_assert(static_cast<int>(Mode::kDisabled) == cable_cmd_t::MODE_DISABLED, "Mode = cable_cmd_t.MODE_*");
static_assert(static_cast<int>(Mode::kHold) == cable_cmd_t::MODE_HOLD, "Mode = cable_cmd_t.MODE_*");
static_assert(static_cast<int>(Mode::kTrack) == cable_cmd_t::MODE_TRACK, "Mode = cable_cmd_t.MODE_*");
static_assert(cable_cmd_t::MODE_TRACK == controller_status_t::MODE_TRACK &&
                  cable_cmd_t::MODE_HOLD == controller_status_t::MODE_HOLD &&
                  cable_cmd_t::MODE_DISABLED == controller_status_t::MODE_DISABLED &&
                  cable_cmd_t::MODE_TRACK == control_mode_t::MODE_TRACK &&
                  cable_cmd_t::MODE_HOLD == control_mode_t::MODE_HOLD &&
                  cable_cmd_t::MODE_DISABLED == control_mode_t::MODE_DISABLED,
              "MODE_* agree across messages");
static_assert(static_cast<int>(SolveStatus::kOk) == cable_cmd_t::SOLVE_OK, "SolveStatus = SOLVE_*");
static_assert(static_cast<int>(SolveStatus::kSaturated) == cable_cmd_t::SOLVE_SATURATED, "SolveStatus = SOLVE_*");
static_assert(static_cast<int>(SolveStatus::kInfeasible) == cable_cmd_t::SOLVE_INFEASIBLE, "SolveStatus = SOLVE_*");
static_assert(cable_cmd_t::SOLVE_SATURATED == controller_status_t::SOLVE_SATURATED &&
                  cable_cmd_t::SOLVE_INFEASIBLE == controller_status_t::SOLVE_INFEASIBLE,
              "SOLVE_* agree across messages");
static_assert(static_cast<int>(Feedback::kEstimator) == controller_status_t::FEEDBACK_ESTIMATOR &&
                  static_cast<int>(Feedback::kKinematics) == controller_status_t::FEEDBACK_KINEMATICS &&
                  static_cast<int>(Feedback::kExtrapolated) == controller_status_t::FEEDBACK_EXTRAPOLATED,
              "Feedback = controller_status_t.FEEDBACK_*");
ControllerNode::ControllerNode(const config::LcdrConfig& config, lcmio::Node& node)
    : config_(config),
      node_(node),
      controller_(config),
      bounds_(contract::boundsFor(config)),
      model_(config.robot),
      clock_(contract::sensorClock()),
      wait_us_(static_cast<std::int64_t>(config.control.estimate_wait_ms * 1000.0)),
      fallback_max_us_(static_cast<std::int64_t>(config.control.fallback_max_s * 1e6)),
      extrapolate_max_us_(static_cast<std::int64_t>(config.control.extrapolate_max_ms * 1000.0)),
      period_us_(std::max<std::int64_t>(1, std::llround(1e6 / config.rates.control_rate_hz))),
      own_estimator_(config),
      lengths_(Eigen::VectorXd::Zero(model_.numWinches())),
      tensions_(Eigen::VectorXd::Zero(model_.numWinches())),
      setpoints_(Eigen::VectorXd::Zero(model_.numWinches())),
      rejected_(node.counters()["rejected_msgs"]),
      steps_(node.counters()["steps"]),
      stale_(node.counters()["stale_estimates"]),
      reanswered_(node.counters()["reanswered_samples"]),
      skipped_(node.counters()["skipped_samples"]),
      refused_trajectories_(node.counters()["refused_trajectories"]) {
  node_.subscribe<pose_estimate_t>(channels::POSE_ESTIMATE, [this](const pose_estimate_t& m) { onEstimate(m); });
  node_.subscribe<trajectory_t>(channels::TRAJECTORY, [this](const trajectory_t& m) { onTrajectory(m); });
  node_.subscribe<control_mode_t>(channels::CONTROL_MODE, [this](const control_mode_t& m) { onMode(m); });
  node_.subscribe<cable_state_t>(channels::CABLE_STATE, [this](const cable_state_t& m) { onCableState(m); });
}

void ControllerNode::reject(const std::string& why) {
  ++rejected_;
  node_.setError(why);
}

void ControllerNode::catchUp() {
  if (newest_answered_) feedOwnEstimator();
}

void ControllerNode::feedOwnEstimator() {
  // The controller's own estimator: the estimator process's algorithm (lcdr::estimation, with
  // the same config and cable model) on every sample, so that the feedback keeps its
  // character when it takes over. A cheaper closed form on the raw pay-out (with an
  // alpha-beta velocity) shook the elastic robot to slack cables within 0.4 s: its position
  // depends on the tensions this controller commands (stretch, tilt: docs/model.md §10-11).
  // Fed after the sample is answered (catchUp(), off the sample -> command path) unless the
  // answer needs it; every sample once, in order.
  if (raw_fed_ || raw_utime_ < 0) return;
  raw_fed_ = true;
  Kinematics& k = kinematics_[static_cast<std::size_t>((raw_utime_ / period_us_) % static_cast<std::int64_t>(kinematics_.size()))];
  k = Kinematics{};
  k.utime = raw_utime_;
  const estimation::Estimate& est = own_estimator_.update(raw_utime_, lengths_, tensions_, raw_bad_,
                                                         setpoints_.head(raw_setpoints_ ? setpoints_.size() : 0));
  if (est.health == estimation::Health::kLost) return;
  k.ok = true;
  k.p_OM = est.p_OM;
  k.v_OM = est.v_OM;
}

const ControllerNode::Kinematics* ControllerNode::findKinematics(std::int64_t utime) const {
  for (const Kinematics& k : kinematics_) {
    if (k.utime == utime) return &k;
  }
  return nullptr;
}

void ControllerNode::onEstimate(const pose_estimate_t& msg) {
  const std::string why = contract::validatePoseEstimate(msg, bounds_);
  if (!why.empty()) {
    reject(why);
    return;
  }
  if (msg.sensor_utime != newest_utime_ && findKinematics(msg.sensor_utime) == nullptr) {
    // Not a sample this controller has seen from the actuator layer (or far too old).
    reject("POSE_ESTIMATE rejected: sensor_utime " + std::to_string(msg.sensor_utime) +
           " is not a recent CABLE_STATE sample");
    return;
  }
  const bool healthy = msg.health != pose_estimate_t::HEALTH_LOST;
  const Eigen::Vector3d p(msg.position_m[0], msg.position_m[1], msg.position_m[2]);
  const Eigen::Vector3d v(msg.velocity_mps[0], msg.velocity_mps[1], msg.velocity_mps[2]);
  if (healthy) {
    have_estimate_ = true;
    if (in_fallback_ && msg.sensor_utime == newest_utime_) {
      // The estimator keeps up again. Back to it only once it agrees with the kinematics that
      // answered this very sample (a restarted estimator's first velocity is a guess, and a step
      // in the feedback would be a step in the tensions).
      constexpr double kAgreeM = 0.5e-3, kAgreeMps = 0.02;
      constexpr int kAgreeSamples = 20;
      const bool agrees = last_feedback_utime_ == msg.sensor_utime && (p - last_p_).norm() <= kAgreeM &&
                          (v - last_v_).norm() <= kAgreeMps;
      agree_count_ = agrees ? agree_count_ + 1 : 0;
      if (agree_count_ >= kAgreeSamples) {
        in_fallback_ = false;
        agree_count_ = 0;
        node_.setError("POSE_ESTIMATE back after " +
                       std::to_string((newest_utime_ - fallback_since_utime_) / 1000) + " ms on own kinematics");
      }
    }
  }
  if (msg.sensor_utime != newest_utime_ || newest_answered_) return;   // late: that sample is answered or skipped
  if (!healthy) {
    answerWithoutEstimate(msg.sensor_utime, "POSE_ESTIMATE LOST");
    return;
  }
  Estimate e;
  e.sensor_utime = msg.sensor_utime;
  e.p_OM = p;
  e.v_OM = v;
  e.healthy = true;
  e.source = Feedback::kEstimator;
  last_p_ = p;
  last_v_ = v;
  last_feedback_utime_ = msg.sensor_utime;
  publish(controller_.step(e));
}

void ControllerNode::answerWithoutEstimate(std::int64_t utime, const std::string& why) {
  if (!have_estimate_) return;   // never started on an estimate: nothing to fall back from
  if (!in_fallback_) {
    in_fallback_ = true;
    fallback_since_utime_ = utime;
    fallback_reason_ = why;
    node_.setError(why + ": answering from own kinematics");
  }
  ++fallback_steps_;
  stale_ = fallback_steps_;
  Estimate e;
  e.sensor_utime = utime;
  if (utime == raw_utime_) feedOwnEstimator();
  const Kinematics* k = findKinematics(utime);
  if (k != nullptr && k->ok) {
    e.p_OM = k->p_OM;
    e.v_OM = k->v_OM;
    e.source = Feedback::kKinematics;
  } else if (last_feedback_utime_ >= 0 && utime - last_feedback_utime_ <= extrapolate_max_us_) {
    e.p_OM = last_p_ + last_v_ * ((utime - last_feedback_utime_) * 1e-6);
    e.v_OM = last_v_;
    e.source = Feedback::kExtrapolated;
  } else {
    e.healthy = false;   // blind: hold the last good position
    e.source = Feedback::kExtrapolated;
    if (controller_.mode() != Mode::kDisabled && !controller_.faultLatched()) {
      controller_.stop(why + ", and no usable cable lengths: fault stop", true);
    }
  }
  if (e.healthy && e.source == Feedback::kKinematics) {
    last_p_ = e.p_OM;
    last_v_ = e.v_OM;
    last_feedback_utime_ = utime;
  }
  checkFallbackLimit(utime);
  publish(controller_.step(e));
}

void ControllerNode::checkFallbackLimit(std::int64_t utime) {
  if (!in_fallback_ || controller_.faultLatched() || controller_.mode() == Mode::kDisabled) return;
  if (utime - fallback_since_utime_ > fallback_max_us_) {
    controller_.stop(fallback_reason_ + " for " + std::to_string((utime - fallback_since_utime_) / 1000) +
                         " ms: fault stop on own kinematics",
                     true);
  }
}

void ControllerNode::onCableState(const cable_state_t& msg) {
  const contract::CableStateCheck check = contract::checkCableState(msg, bounds_);
  if (!check.ok()) {
    reject(check.error);
    return;
  }
  switch (clock_.offer(msg.utime, msg.seq)) {
    case contract::SampleClock::Verdict::kRejected:
      reject("CABLE_STATE rejected: utime " + std::to_string(msg.utime) + " is out of line with the sensor clock (" +
             std::to_string(clock_.now()) + ")");
      return;
    case contract::SampleClock::Verdict::kRepeat:
      // The actuator layer repeats a sample it has no command for: the command was lost.
      if (newest_answered_ && last_answered_utime_ == msg.utime) republish();
      return;
    case contract::SampleClock::Verdict::kAccepted:
      break;
  }
  if (!newest_answered_ && newest_utime_ >= 0) ++skipped_;   // its estimate never came in time
  const bool previous_unanswered = !newest_answered_ && newest_utime_ >= 0;
  newest_utime_ = msg.utime;
  newest_rx_mono_us_ = lcmio::monotonicUtime();
  newest_answered_ = false;
  feedOwnEstimator();   // the previous sample, if its answer did not need it
  for (int w = 0; w < model_.numWinches(); ++w) {
    lengths_[w] = msg.length_m[static_cast<std::size_t>(w)];
    tensions_[w] = msg.tension_n[static_cast<std::size_t>(w)];
    setpoints_[w] = msg.setpoint_tension_n[static_cast<std::size_t>(w)];
  }
  raw_setpoints_ = check.setpoint_usable;
  raw_utime_ = msg.utime;
  raw_bad_ = check.bad_winches;
  raw_fed_ = false;
  if (previous_unanswered) {
    answerWithoutEstimate(msg.utime, "POSE_ESTIMATE late (a newer sample came first)");
  } else if (in_fallback_) {
    answerWithoutEstimate(msg.utime, fallback_reason_);
  }
}

void ControllerNode::onTimer(std::int64_t now_us) {
  if (newest_answered_ || newest_utime_ < 0) return;
  if (now_us - newest_rx_mono_us_ < wait_us_) return;
  answerWithoutEstimate(newest_utime_, "POSE_ESTIMATE late (none within " +
                                           std::to_string(static_cast<int>(config_.control.estimate_wait_ms)) +
                                           " ms)");
}

std::int64_t ControllerNode::nextTimerUs() const {
  if (newest_answered_ || newest_utime_ < 0 || !have_estimate_) return -1;
  return newest_rx_mono_us_ + wait_us_;
}

void ControllerNode::onTrajectory(const trajectory_t& msg) {
  if (msg.trajectory_id != 0 && msg.trajectory_id == last_trajectory_id_) return;   // the planner's 1 Hz re-send
  trajectory::PiecewisePolynomial traj;
  const std::string why = contract::trajectoryFromMessage(msg, bounds_, traj);
  if (!why.empty()) {
    reject(why);
    return;
  }
  last_trajectory_id_ = msg.trajectory_id;
  const std::string refused = controller_.setTrajectory(traj, msg.start_utime, msg.trajectory_id);
  if (!refused.empty()) {
    ++refused_trajectories_;
    node_.setError(refused);
    return;
  }
  node_.counters()["trajectories"]++;
}

void ControllerNode::onMode(const control_mode_t& msg) {
  if (msg.mode != control_mode_t::MODE_DISABLED && msg.mode != control_mode_t::MODE_HOLD &&
      msg.mode != control_mode_t::MODE_TRACK) {
    reject("CONTROL_MODE rejected: unknown mode " + std::to_string(msg.mode));
    return;
  }
  const std::string reason = "CONTROL_MODE " + std::string(toString(static_cast<Mode>(msg.mode))) +
                             (msg.reason.empty() ? "" : ": " + contract::printableText(msg.reason));
  controller_.requestMode(static_cast<Mode>(msg.mode), reason);
}

void ControllerNode::republish() {
  if (!have_cmd_) return;
  ++reanswered_;
  node_.publish(channels::CABLE_CMD, cmd_msg_);
}

void ControllerNode::publish(const Output& out) {
  last_answered_utime_ = out.sensor_utime;
  if (out.sensor_utime == newest_utime_) newest_answered_ = true;
  ++steps_;
  const int m = static_cast<int>(out.cable_tension_n.size());
  const int n_w = static_cast<int>(out.winch_tension_n.size());

  // Members, so that after the first step the 1 kHz loop allocates nothing here.
  cable_cmd_t& cmd = cmd_msg_;
  cmd.utime = out.sensor_utime;
  cmd.sensor_utime = out.sensor_utime;
  cmd.mode = static_cast<std::int8_t>(out.mode);
  cmd.num_cables = static_cast<std::int16_t>(m);
  cmd.cable_tension_n.assign(out.cable_tension_n.data(), out.cable_tension_n.data() + m);
  cmd.num_winches = static_cast<std::int16_t>(n_w);
  cmd.winch_tension_n.assign(out.winch_tension_n.data(), out.winch_tension_n.data() + n_w);
  cmd.winch_speed_ff_mps.assign(out.winch_speed_ff_mps.data(), out.winch_speed_ff_mps.data() + n_w);
  cmd.winch_accel_ff_mps2.assign(out.winch_accel_ff_mps2.data(), out.winch_accel_ff_mps2.data() + n_w);
  cmd.solve_status = static_cast<std::int8_t>(out.solve_status);
  node_.publish(channels::CABLE_CMD, cmd);
  have_cmd_ = true;

  controller_status_t& st = status_msg_;
  st.utime = out.sensor_utime;
  st.sensor_utime = out.sensor_utime;
  st.mode = static_cast<std::int8_t>(out.mode);
  if (out.feedback == Feedback::kEstimator) {
    st.mode_reason = out.mode_reason;
  } else {
    // Built in place: the message's string keeps its capacity, so a ride-through on own
    // kinematics (every sample, for up to control.fallback_max_s) allocates nothing here.
    std::string& reason = st.mode_reason;
    reason.assign(out.mode_reason);
    reason.append(" [degraded: ").append(toString(out.feedback)).append(", ").append(fallback_reason_).append("]");
  }
  st.trajectory_id = out.trajectory_id;
  for (int i = 0; i < 3; ++i) {
    st.desired_position_m[i] = out.p_desired[i];
    st.estimated_position_m[i] = out.p_estimated[i];
    st.tracking_error_m[i] = out.error[i];
    st.integrator_ms[i] = out.integrator[i];
  }
  st.solve_status = static_cast<std::int8_t>(out.solve_status);
  st.min_tension_n = out.min_tension_n;
  st.max_tension_n = out.max_tension_n;
  st.solve_time_us = out.solve_time_us;
  st.rejected_msgs = static_cast<std::int32_t>(rejected_);
  st.stale_estimates = static_cast<std::int32_t>(fallback_steps_);
  st.feedback = static_cast<std::int8_t>(out.feedback);
  st.fault_latched = controller_.faultLatched();
  node_.publish(channels::CONTROLLER_STATUS, st);

  const bool degraded = controller_.faultLatched() || in_fallback_ || out.solve_status == SolveStatus::kInfeasible;
  node_.setState(degraded ? heartbeat_t::STATE_DEGRADED : heartbeat_t::STATE_RUNNING);
  node_.heartbeatIfDue(config_.rates.heartbeat_rate_hz);
}

void ControllerNode::run() {
  node_.setState(heartbeat_t::STATE_STARTING);
  lcmio::NodeLoop loop(node_, config_.rates.heartbeat_rate_hz, 100'000);
  loop.spin([this](std::int64_t now_us) {
    catchUp();
    onTimer(now_us);
    const std::int64_t timer = nextTimerUs();
    return timer >= 0 ? timer : lcmio::NodeLoop::kNoDeadline;
  });
}

}  // namespace lcdr::control
