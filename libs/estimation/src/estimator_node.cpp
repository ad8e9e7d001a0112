#include "lcdr/estimation/estimator_node.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"

namespace lcdr::estimation {
namespace {

static_assert(static_cast<int>(Health::kOk) == pose_estimate_t::HEALTH_OK, "Health must match HEALTH_*");
static_assert(static_cast<int>(Health::kDegraded) == pose_estimate_t::HEALTH_DEGRADED, "Health must match HEALTH_*");
static_assert(static_cast<int>(Health::kLost) == pose_estimate_t::HEALTH_LOST, "Health must match HEALTH_*");

}  // namespace

EstimatorNode::EstimatorNode(const config::LcdrConfig& config, lcmio::Node& node)
    : config_(config),
      node_(node),
      estimator_(config),
      estimates_(node.counters()["estimates"]),
      rejected_(node.counters()["rejected_msgs"]),
      degraded_(node.counters()["degraded"]),
      lost_(node.counters()["lost"]),
      bad_readings_(node.counters()["bad_readings"]),
      bounds_(contract::boundsFor(config)),
      clock_(contract::sensorClock()) {
  msg_.num_winches = static_cast<std::int16_t>(estimator_.model().numWinches());
  msg_.residual_m.assign(static_cast<std::size_t>(msg_.num_winches), 0.0);
  node_.subscribe<cable_state_t>(channels::CABLE_STATE, [this](const cable_state_t& m) { onCableState(m); });
}

void EstimatorNode::toMessage(const Estimate& e, pose_estimate_t& msg) {
  msg.utime = e.sensor_utime;   // sensor time: deterministic in lockstep
  msg.sensor_utime = e.sensor_utime;
  for (int i = 0; i < 3; ++i) {
    msg.position_m[i] = e.p_OM[i];
    msg.velocity_mps[i] = e.v_OM[i];
    for (int j = 0; j < 3; ++j) msg.covariance_m2[i][j] = e.cov_p_OM(i, j);
  }
  msg.health = static_cast<std::int8_t>(e.health);
  msg.excluded_winch = static_cast<std::int8_t>(e.excluded_winch);
  msg.num_winches = static_cast<std::int16_t>(e.residual_m.size());
  msg.residual_m.resize(static_cast<std::size_t>(msg.num_winches));
  for (int w = 0; w < msg.num_winches; ++w) msg.residual_m[static_cast<std::size_t>(w)] = e.residual_m[w];
  msg.solver_iterations = e.iterations;
  msg.solve_time_us = e.solve_time_us;
  msg.compliance_scale = e.identified ? e.compliance_scale : 0.0;
  msg.com_offset_m[0] = e.com_offset_m.x();
  msg.com_offset_m[1] = e.com_offset_m.y();
}

void EstimatorNode::onCableState(const cable_state_t& msg) {
  const int n_w = estimator_.model().numWinches();
  const contract::CableStateCheck check = contract::checkCableState(msg, bounds_);
  if (!check.ok()) {
    ++rejected_;
    node_.setError(check.error);
    return;
  }
  const contract::SampleClock::Verdict verdict = clock_.offer(msg.utime, msg.seq);
  if (verdict == contract::SampleClock::Verdict::kRejected) {
    ++rejected_;
    node_.setError("CABLE_STATE rejected: utime " + std::to_string(msg.utime) +
                   " is out of line with the sensor clock (" + std::to_string(clock_.now()) + ")");
    return;
  }
  if (verdict == contract::SampleClock::Verdict::kRepeat && estimates_ > 0) {
    node_.publish(channels::POSE_ESTIMATE, msg_);   // a re-sent sample: the same answer
    return;
  }
  // A bad reading excludes its winch (DEGRADED), never the whole sample.
  const std::uint32_t invalid = check.bad_winches;
  if (invalid != 0) {
    ++bad_readings_;
    node_.setError("CABLE_STATE " + check.winch_problem + ": winch excluded");
  }
  if (!check.setpoint_problem.empty()) {
    ++bad_readings_;
    node_.setError("CABLE_STATE " + check.setpoint_problem + ": the measured tensions alone drive the velocity");
  }
  const Eigen::Map<const Eigen::VectorXd> lengths(msg.length_m.data(), n_w);
  const Eigen::Map<const Eigen::VectorXd> tensions(msg.tension_n.data(), n_w);
  const Eigen::Map<const Eigen::VectorXd> setpoints(msg.setpoint_tension_n.data(), check.setpoint_usable ? n_w : 0);
  const Estimate& e = estimator_.update(msg.utime, lengths, tensions, invalid, setpoints);
  toMessage(e, msg_);
  node_.publish(channels::POSE_ESTIMATE, msg_);
  ++estimates_;
  switch (e.health) {
    case Health::kOk:
      node_.setState(heartbeat_t::STATE_RUNNING);
      break;
    case Health::kDegraded:
      ++degraded_;
      if (node_.state() != heartbeat_t::STATE_DEGRADED) {
        node_.setError("estimate DEGRADED: winch " + std::to_string(e.excluded_winch + 1) +
                       " excluded (inconsistent with the others)");
      }
      node_.setState(heartbeat_t::STATE_DEGRADED);
      break;
    case Health::kLost:
      ++lost_;
      if (node_.state() != heartbeat_t::STATE_FAULT) {
        node_.setError("estimate LOST: the winch lengths are not consistent with one position");
      }
      node_.setState(heartbeat_t::STATE_FAULT);
      break;
  }
}

void EstimatorNode::run() {
  // All the work is in the CABLE_STATE handler; the loop waits at most one heartbeat period.
  const double rate_hz = config_.rates.heartbeat_rate_hz;
  lcmio::NodeLoop loop(node_, rate_hz, static_cast<std::int64_t>(1e6 / rate_hz));
  loop.spin();
}

}  // namespace lcdr::estimation
