#include "lcdr/dds_bridge/bridge_core.h"

#include <cmath>
#include <sstream>
#include <utility>

#include "lcdr/channels.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/planning/messages.h"

namespace lcdr::dds_bridge {
namespace {

constexpr std::size_t kUsedIdMemory = 10000;

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

Eigen::Vector3d vec(const double (&a)[3]) { return {a[0], a[1], a[2]}; }


}  // namespace

BridgeCore::BridgeCore(const config::LcdrConfig& config, lcmio::Node& node, OutputSink& sink, Clock clock)
    : config_(config),
      node_(node),
      sink_(sink),
      clock_(clock ? std::move(clock) : Clock(&lcmio::monotonicUtime)),
      bucket_(config.dds.max_commands_per_s, config.dds.command_burst),
      state_decimator_(config.dds.state_rate_hz),
      health_decimator_(config.dds.health_rate_hz),
      stale_us_(static_cast<std::int64_t>(config.dds.stale_ms * 1e3)),
      ack_timeout_us_(static_cast<std::int64_t>(config.dds.ack_timeout_ms * 1e3)),
      heartbeat_timeout_us_(static_cast<std::int64_t>(config.dds.heartbeat_timeout_ms * 1e3)),
      rejected_msgs_(node.counters()["rejected_msgs"]),
      rx_missions_(node.counters()["rx_dds_mission"]),
      rx_modes_(node.counters()["rx_dds_mode"]),
      rejected_commands_(node.counters()["rejected_commands"]),
      rate_limited_(node.counters()["rate_limited_commands"]),
      forwarded_missions_(node.counters()["forwarded_missions"]),
      forwarded_modes_(node.counters()["forwarded_modes"]),
      acks_(node.counters()["tx_dds_ack"]),
      state_samples_(node.counters()["tx_dds_state"]),
      stale_samples_(node.counters()["stale_state_samples"]) {
  node_.subscribe<pose_estimate_t>(channels::POSE_ESTIMATE, [this](const pose_estimate_t& m) { onPose(m); });
  node_.subscribe<controller_status_t>(channels::CONTROLLER_STATUS,
                                       [this](const controller_status_t& m) { onControllerStatus(m); });
  node_.subscribe<planner_status_t>(channels::PLANNER_STATUS, [this](const planner_status_t& m) { onPlannerStatus(m); });
  node_.subscribe<heartbeat_t>(channels::HEARTBEAT, [this](const heartbeat_t& m) { onHeartbeat(m); });
}

// ---- LCM inputs: validated, the last good one kept with its arrival time -------------------

void BridgeCore::onPose(const pose_estimate_t& msg) {
  if (std::string why = contract::validatePoseEstimate(msg, bounds_); !why.empty()) {
    ++rejected_msgs_;
    node_.setError(why);
    return;
  }
  pose_ = msg;
  pose_rx_us_ = clock_();
}

void BridgeCore::onControllerStatus(const controller_status_t& msg) {
  if (std::string why = contract::validateControllerStatus(msg, bounds_); !why.empty()) {
    ++rejected_msgs_;
    node_.setError(why);
    return;
  }
  status_ = msg;
  const std::int64_t now = clock_();
  status_rx_us_ = now;
  if (pending_mode_) {
    if (msg.mode == pending_mode_->mode) {
      const PendingMode p = *pending_mode_;
      pending_mode_.reset();
      ack(kCommandMode, p.request_id, kAccepted,
          std::string("controller in ") + modeName(p.mode) + (msg.mode_reason.empty() ? "" : ": " + msg.mode_reason));
    } else if (now - pending_mode_->forwarded_us > kModeConfirm_us) {
      const PendingMode p = *pending_mode_;
      pending_mode_.reset();
      reject(kCommandMode, p.request_id,
             std::string("controller stays in ") + modeName(msg.mode) + ": " + msg.mode_reason);
    }
  }
}

void BridgeCore::onPlannerStatus(const planner_status_t& msg) {
  if (std::string why = contract::validatePlannerStatus(msg); !why.empty()) {
    ++rejected_msgs_;
    node_.setError(why);
    return;
  }
  planner_ = msg;
  planner_seen_ = true;
  const auto it = pending_missions_.find(msg.request_id);
  if (it == pending_missions_.end()) return;
  if (msg.status == planner_status_t::STATUS_REJECTED) {
    pending_missions_.erase(it);
    reject(kCommandMission, msg.request_id, "planner: " + msg.reason);
  } else if (msg.status != planner_status_t::STATUS_IDLE) {
    // ACCEPTED, or already ACTIVE / COMPLETED (the ACCEPTED datagram was lost).
    pending_missions_.erase(it);
    ack(kCommandMission, msg.request_id, kAccepted, "planner: " + (msg.reason.empty() ? std::string("accepted") : msg.reason));
  }
}

void BridgeCore::onHeartbeat(const heartbeat_t& msg) {
  if (std::string why = contract::validateHeartbeat(msg); !why.empty()) {
    ++rejected_msgs_;
    node_.setError(why);
    return;
  }
  if (processes_.size() >= 256 && processes_.count(msg.name) == 0) {
    ++rejected_msgs_;
    node_.setError("HEARTBEAT rejected: more than 256 process names");
    return;
  }
  Process& p = processes_[msg.name];
  p.last = msg;
  p.rx_us = clock_();
}

// ---- Commands from supervisors --------------------------------------------------------------

std::string BridgeCore::admit(std::int64_t request_id) {
  if (!bucket_.take(clock_())) {
    ++rate_limited_;
    return "rate limit: more than " + num(config_.dds.max_commands_per_s) + " commands/s (burst " +
           std::to_string(config_.dds.command_burst) + ")";
  }
  if (request_id > 0 && used_ids_.count(request_id) != 0) {
    return "request_id " + std::to_string(request_id) + " was already used";
  }
  return {};
}

void BridgeCore::onMission(const MissionCommand& command) {
  ++rx_missions_;
  const std::int64_t id = command.request.request_id;
  if (std::string e = admit(id); !e.empty()) return reject(kCommandMission, id, e);
  if (std::string e = validateMission(command, config_); !e.empty()) return reject(kCommandMission, id, e);
  remember(id);
  mission_request_t msg = planning::toMessage(command.request);
  msg.utime = lcmio::wallUtime();
  pending_missions_[id] = PendingMission{clock_()};
  node_.publish(channels::MISSION_REQUEST, msg);
  ++forwarded_missions_;
}

void BridgeCore::onMode(const ModeCommand& command) {
  ++rx_modes_;
  const std::int64_t id = command.request_id;
  if (std::string e = admit(id); !e.empty()) return reject(kCommandMode, id, e);
  if (std::string e = validateMode(command); !e.empty()) return reject(kCommandMode, id, e);
  remember(id);
  if (pending_mode_) {
    reject(kCommandMode, pending_mode_->request_id, "superseded by request " + std::to_string(id));
  }
  control_mode_t msg{};
  msg.utime = lcmio::wallUtime();
  msg.mode = static_cast<std::int8_t>(command.mode);
  msg.reason = "dds-bridge: " + (command.requester.empty() ? std::string("supervisor") : command.requester) +
               " (request " + std::to_string(id) + ")";
  pending_mode_ = PendingMode{id, command.mode, clock_()};
  node_.publish(channels::CONTROL_MODE, msg);
  ++forwarded_modes_;
}

void BridgeCore::remember(std::int64_t id) {
  used_ids_.insert(id);
  used_order_.push_back(id);
  if (used_order_.size() > kUsedIdMemory) {
    used_ids_.erase(used_order_.front());
    used_order_.pop_front();
  }
}

void BridgeCore::reject(std::uint8_t command, std::int64_t request_id, const std::string& reason) {
  ++rejected_commands_;
  node_.setError("command " + std::to_string(request_id) + " rejected: " + reason);
  ack(command, request_id, kRejected, reason);
}

void BridgeCore::ack(std::uint8_t command, std::int64_t request_id, std::uint8_t result, const std::string& reason) {
  AckSample a;
  a.utime = lcmio::wallUtime();
  a.request_id = request_id;
  a.command = command;
  a.result = result;
  a.reason = reason;
  sink_.publishAck(a);
  ++acks_;
}

// ---- Outputs --------------------------------------------------------------------------------

bool BridgeCore::fresh(const std::optional<std::int64_t>& rx_us, std::int64_t now) const {
  return rx_us && now - *rx_us <= stale_us_;
}

StateSample BridgeCore::currentState() {
  const std::int64_t now = clock_();
  StateSample s;
  s.utime = lcmio::wallUtime();
  s.controller_fresh = fresh(status_rx_us_, now);
  if (s.controller_fresh) {
    s.mode = static_cast<std::uint8_t>(status_.mode);
    s.mode_reason = status_.mode_reason;
    s.trajectory_id = status_.trajectory_id;
    s.desired_position = vec(status_.desired_position_m);
    s.tracking_error = vec(status_.tracking_error_m);
    s.min_tension = status_.min_tension_n;
    s.max_tension = status_.max_tension_n;
    s.solve_status = static_cast<std::uint8_t>(status_.solve_status);
  } else {
    s.mode_reason = status_rx_us_ ? "CONTROLLER_STATUS stale" : "no CONTROLLER_STATUS yet";
  }
  s.estimate_fresh = fresh(pose_rx_us_, now);
  if (s.estimate_fresh) {
    s.estimator_health = static_cast<std::uint8_t>(pose_.health);
    s.estimated_position = vec(pose_.position_m);
    s.estimated_velocity = vec(pose_.velocity_mps);
    s.sensor_utime = pose_.sensor_utime;
  }
  if (planner_seen_) {
    s.planner_request_id = planner_.request_id;
    s.planner_status = static_cast<std::uint8_t>(planner_.status);
    s.planner_progress = planner_.progress;
  }
  return s;
}

HealthSample BridgeCore::currentHealth() {
  const std::int64_t now = clock_();
  HealthSample h;
  h.utime = lcmio::wallUtime();
  for (const auto& [name, p] : processes_) {
    ProcessHealthSample s;
    s.name = name;
    s.pid = p.last.pid;
    s.age_s = static_cast<double>(now - p.rx_us) * 1e-6;
    s.heartbeat_state = now - p.rx_us > heartbeat_timeout_us_ ? kSilent : static_cast<std::uint8_t>(p.last.state);
    s.last_error = p.last.last_error;
    h.processes.push_back(std::move(s));
  }
  return h;
}

void BridgeCore::tick() {
  const std::int64_t now = clock_();
  // Answers that did not come.
  for (auto it = pending_missions_.begin(); it != pending_missions_.end();) {
    if (now - it->second.forwarded_us > ack_timeout_us_) {
      const std::int64_t id = it->first;
      it = pending_missions_.erase(it);
      reject(kCommandMission, id,
             "no PLANNER_STATUS for this request within " + num(config_.dds.ack_timeout_ms) + " ms (planner down?)");
    } else {
      ++it;
    }
  }
  if (pending_mode_ && now - pending_mode_->forwarded_us > ack_timeout_us_) {
    const std::int64_t id = pending_mode_->request_id;
    pending_mode_.reset();
    reject(kCommandMode, id, "no CONTROLLER_STATUS within " + num(config_.dds.ack_timeout_ms) + " ms (controller down?)");
  }
  if (state_decimator_.due(now)) {
    StateSample s = currentState();
    s.seq = state_seq_++;
    if (!s.estimate_fresh || !s.controller_fresh) ++stale_samples_;
    sink_.publishState(s);
    if (s.estimate_fresh) sink_.publishPosition(s.estimated_position, s.utime);
    ++state_samples_;
    if (s.estimate_fresh && s.controller_fresh) {
      node_.setState(heartbeat_t::STATE_RUNNING);
    } else {
      node_.setState(heartbeat_t::STATE_DEGRADED);
      node_.setError(!s.estimate_fresh ? "POSE_ESTIMATE stale: state reported as not fresh" : "CONTROLLER_STATUS stale: state reported as not fresh");
    }
  }
  if (health_decimator_.due(now)) {
    HealthSample h = currentHealth();
    h.seq = health_seq_++;
    sink_.publishHealth(h);
  }
}

std::int64_t BridgeCore::untilDue() {
  const std::int64_t now = clock_();
  return std::min(state_decimator_.untilDue(now), health_decimator_.untilDue(now));
}

}  // namespace lcdr::dds_bridge
