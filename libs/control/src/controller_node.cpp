#include "lcdr/control/controller_node.h"

#include <cmath>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/heartbeat_t.hpp"

namespace lcdr::control {
namespace {

constexpr int kMaxSegments = 1'000'000;
constexpr double kBoxSlackM = 0.01;   // a trajectory may not leave the box by more than this

bool finite3(const double v[3]) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

std::string fmt3(const Eigen::Vector3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g, %.4g)", p.x(), p.y(), p.z());
  return buf;
}

}  // namespace

std::string parseTrajectory(const trajectory_t& msg, const config::LcdrConfig& config,
                            trajectory::PiecewisePolynomial& out) {
  if (msg.trajectory_id <= 0) return "TRAJECTORY rejected: trajectory_id must be > 0";
  if (msg.num_segments < 1 || msg.num_segments > kMaxSegments ||
      static_cast<std::size_t>(msg.num_segments) != msg.segments.size()) {
    return "TRAJECTORY rejected: num_segments = " + std::to_string(msg.num_segments) + " is not usable";
  }
  std::vector<trajectory::Segment> segments;
  segments.reserve(msg.segments.size());
  for (const auto& s : msg.segments) {
    trajectory::Segment seg;
    seg.duration_s = s.duration_s;
    for (int a = 0; a < 3; ++a) {
      for (int i = 0; i < 6; ++i) seg.coeffs[a][i] = s.coeffs[a][i];
    }
    segments.push_back(seg);
  }
  trajectory::PiecewisePolynomial traj(std::move(segments));
  const std::string problem = traj.validate();
  if (!problem.empty()) return "TRAJECTORY rejected: " + problem;
  // The planner checked the path; the controller still refuses one that leaves the box.
  const Eigen::Vector3d lo = config.limits.workspace_min_m - Eigen::Vector3d::Constant(kBoxSlackM);
  const Eigen::Vector3d hi = config.limits.workspace_max_m + Eigen::Vector3d::Constant(kBoxSlackM);
  const double duration = traj.duration_s();
  const int samples = 200;
  for (int i = 0; i <= samples; ++i) {
    const Eigen::Vector3d p = traj.evaluate(duration * i / samples).p_OM;
    if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) {
      return "TRAJECTORY rejected: it leaves the workspace box at " + fmt3(p) + " m";
    }
  }
  out = std::move(traj);
  return "";
}

ControllerNode::ControllerNode(const config::LcdrConfig& config, lcmio::Node& node)
    : config_(config),
      node_(node),
      controller_(config),
      stale_us_(static_cast<std::int64_t>(config.rates.estimate_stale_ms * 1000.0)),
      rejected_(node.counters()["rejected_msgs"]),
      steps_(node.counters()["steps"]),
      stale_(node.counters()["stale_estimates"]) {
  node_.subscribe<pose_estimate_t>(channels::POSE_ESTIMATE, [this](const pose_estimate_t& m) { onEstimate(m); });
  node_.subscribe<trajectory_t>(channels::TRAJECTORY, [this](const trajectory_t& m) { onTrajectory(m); });
  node_.subscribe<control_mode_t>(channels::CONTROL_MODE, [this](const control_mode_t& m) { onMode(m); });
  node_.subscribe<cable_state_t>(channels::CABLE_STATE, [this](const cable_state_t& m) { onCableState(m); });
}

void ControllerNode::reject(const std::string& why) {
  ++rejected_;
  node_.setError(why);
}

void ControllerNode::onEstimate(const pose_estimate_t& msg) {
  if (!finite3(msg.position_m) || !finite3(msg.velocity_mps) ||
      (msg.health != pose_estimate_t::HEALTH_OK && msg.health != pose_estimate_t::HEALTH_DEGRADED &&
       msg.health != pose_estimate_t::HEALTH_LOST)) {
    reject("POSE_ESTIMATE rejected: non-finite position/velocity or unknown health " + std::to_string(msg.health));
    return;
  }
  // A late estimate still says the estimator is alive and how far it has got: count it for
  // freshness even when its sample was already answered (as stale, from CABLE_STATE).
  // Otherwise an estimator that fell behind once would be judged stale for ever: every
  // CABLE_STATE would come first, be answered with HOLD, and make every estimate "late".
  if (!have_estimate_ || msg.sensor_utime > last_estimate_sensor_utime_) {
    last_estimate_sensor_utime_ = msg.sensor_utime;
    have_estimate_ = true;
  }
  if (msg.sensor_utime <= last_answered_utime_) return;   // already answered this sample
  Estimate e;
  e.sensor_utime = msg.sensor_utime;
  e.p_OM = Eigen::Vector3d(msg.position_m[0], msg.position_m[1], msg.position_m[2]);
  e.v_OM = Eigen::Vector3d(msg.velocity_mps[0], msg.velocity_mps[1], msg.velocity_mps[2]);
  e.healthy = msg.health != pose_estimate_t::HEALTH_LOST;
  publish(controller_.step(e));
}

void ControllerNode::onCableState(const cable_state_t& msg) {
  // Only the sensor time matters here: is the latest estimate too old for this sample?
  if (!have_estimate_ || msg.utime <= last_answered_utime_) return;
  if (msg.utime - last_estimate_sensor_utime_ <= stale_us_) return;
  controller_.declareStale("POSE_ESTIMATE stale: none for " +
                           std::to_string((msg.utime - last_estimate_sensor_utime_) / 1000) + " ms");
  Estimate e;
  e.sensor_utime = msg.utime;
  e.p_OM = controller_.lastGoodPosition();
  e.healthy = false;   // no new information: hold the last good position at rest
  publish(controller_.step(e));
}

void ControllerNode::onTrajectory(const trajectory_t& msg) {
  if (msg.trajectory_id != 0 && msg.trajectory_id == last_trajectory_id_) return;   // the planner's 1 Hz re-send
  trajectory::PiecewisePolynomial traj;
  const std::string why = parseTrajectory(msg, config_, traj);
  if (!why.empty()) {
    reject(why);
    return;
  }
  controller_.setTrajectory(traj, msg.start_utime, msg.trajectory_id);
  last_trajectory_id_ = msg.trajectory_id;
  node_.counters()["trajectories"]++;
}

void ControllerNode::onMode(const control_mode_t& msg) {
  if (msg.mode != control_mode_t::MODE_DISABLED && msg.mode != control_mode_t::MODE_HOLD &&
      msg.mode != control_mode_t::MODE_TRACK) {
    reject("CONTROL_MODE rejected: unknown mode " + std::to_string(msg.mode));
    return;
  }
  const std::string reason = "CONTROL_MODE " + std::string(toString(static_cast<Mode>(msg.mode))) +
                             (msg.reason.empty() ? "" : ": " + msg.reason);
  controller_.requestMode(static_cast<Mode>(msg.mode), reason);
}

void ControllerNode::publish(const Output& out) {
  last_answered_utime_ = out.sensor_utime;
  ++steps_;
  stale_ = controller_.staleSteps();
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

  controller_status_t& st = status_msg_;
  st.utime = out.sensor_utime;
  st.sensor_utime = out.sensor_utime;
  st.mode = static_cast<std::int8_t>(out.mode);
  st.mode_reason = out.mode_reason;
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
  st.stale_estimates = static_cast<std::int32_t>(controller_.staleSteps());
  node_.publish(channels::CONTROLLER_STATUS, st);

  const bool degraded = controller_.faultLatched() || out.solve_status == SolveStatus::kInfeasible;
  node_.setState(degraded ? heartbeat_t::STATE_DEGRADED : heartbeat_t::STATE_RUNNING);
  node_.heartbeatIfDue(out.sensor_utime, config_.rates.heartbeat_rate_hz);
}

void ControllerNode::run() {
  node_.setState(heartbeat_t::STATE_STARTING);
  node_.publishHeartbeat(0);
  while (!lcmio::stopRequested()) {
    node_.handle(100);
    node_.heartbeatIfDue(last_answered_utime_ < 0 ? 0 : last_answered_utime_, config_.rates.heartbeat_rate_hz);
  }
  node_.setState(heartbeat_t::STATE_STOPPING);
  node_.publishHeartbeat(last_answered_utime_ < 0 ? 0 : last_answered_utime_);
}

}  // namespace lcdr::control
