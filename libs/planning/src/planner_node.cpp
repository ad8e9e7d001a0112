#include "lcdr/planning/planner_node.h"

#include <cstdio>
#include <utility>

#include "format.h"
#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/planning/messages.h"
#include "lcdr/trajectory_t.hpp"

namespace lcdr::planning {

PlannerNode::PlannerNode(const config::LcdrConfig& config, lcmio::Node& node, const PlannerNodeOptions& options)
    : config_(config),
      options_(options),
      node_(node),
      planner_(config, options.first_trajectory_id),
      requests_(node.counters()["requests"]),
      accepted_(node.counters()["accepted"]),
      rejected_(node.counters()["rejected"]),
      rejected_msgs_(node.counters()["rejected_msgs"]),
      clock_resets_(node.counters()["clock_resets"]),
      late_estimates_(node.counters()["late_estimates"]) {
  node_.setState(heartbeat_t::STATE_STARTING);
  node_.subscribe<mission_request_t>(channels::MISSION_REQUEST,
                                     [this](const mission_request_t& m) { onRequest(m); });
  node_.subscribe<pose_estimate_t>(channels::POSE_ESTIMATE, [this](const pose_estimate_t& m) { onPose(m); });
  node_.subscribe<controller_status_t>(channels::CONTROLLER_STATUS,
                                       [this](const controller_status_t& m) { onControllerStatus(m); });
}

void PlannerNode::onControllerStatus(const controller_status_t& msg) {
  const std::string why = contract::validateControllerStatus(msg, bounds_);
  if (!why.empty()) {
    ++rejected_msgs_;
    node_.setError(why);
    return;
  }
  have_controller_ = true;
  controller_mode_ = msg.mode;
  controller_fault_ = msg.fault_latched;
  controller_reason_ = contract::printableText(msg.mode_reason);
  const ActiveTrajectory* a = planner_.active();
  if (a == nullptr || !planner_.running()) return;
  if (msg.mode == controller_status_t::MODE_TRACK && msg.trajectory_id == a->trajectory_id) {
    followed_id_ = a->trajectory_id;
  } else if (msg.sensor_utime >= a->start_utime && abandoned_id_ != a->trajectory_id &&
             (followed_id_ == a->trajectory_id || msg.sensor_utime - a->start_utime > kTakeOverUs)) {
    // Tracked and then left, or never taken up although it has started.
    abandoned_id_ = a->trajectory_id;
    abandoned_reason_ = "not completed: the controller stopped following trajectory " +
                        std::to_string(a->trajectory_id) + " (" + controller_reason_ + ")";
  }
}

void PlannerNode::spinOnce(int timeout_ms) {
  node_.handle(timeout_ms);
  afterWake();
  node_.heartbeatIfDue(config_.rates.heartbeat_rate_hz);
}

void PlannerNode::afterWake() {
  processQueue();
  std::string stale;
  if (last_pose_mono_us_ != 0) {
    if (estimateStale(&stale)) {
      if (node_.state() != heartbeat_t::STATE_DEGRADED) node_.setError(stale);
      node_.setState(heartbeat_t::STATE_DEGRADED);
    } else {
      node_.setState(heartbeat_t::STATE_RUNNING);
    }
  }
}

void PlannerNode::run() {
  lcmio::NodeLoop loop(node_, config_.rates.heartbeat_rate_hz, 100'000);
  loop.spin([this](std::int64_t) {
    afterWake();
    return lcmio::NodeLoop::kNoDeadline;
  });
}

void PlannerNode::onRequest(const mission_request_t& msg) {
  ++requests_;
  if (queue_.size() >= kMaxQueuedRequests) {
    ++rejected_;
    const ActiveTrajectory* a = planner_.running() ? planner_.active() : nullptr;
    publishStatus(msg.request_id, planner_status_t::STATUS_REJECTED,
                  "planner overloaded: " + std::to_string(queue_.size()) + " requests are waiting",
                  a ? a->trajectory_id : 0, a ? a->progress(planner_.now_utime()) : 0.0);
    return;
  }
  queue_.push_back(msg);
}

void PlannerNode::onPose(const pose_estimate_t& msg) {
  PoseInput in;
  const std::string invalid = fromMessage(msg, bounds_, in);
  if (!invalid.empty()) {
    ++rejected_msgs_;
    node_.setError(invalid);
    return;
  }
  // A far jump of the sensor clock is never adopted from one message (a restarted chain is
  // followed once its estimates come steadily: SampleClock).
  if (clock_.offer(in.sensor_utime, msg.seq) == contract::SampleClock::Verdict::kRejected) {
    ++rejected_msgs_;
    node_.setError("POSE_ESTIMATE rejected: sensor_utime " + std::to_string(in.sensor_utime) +
                   " is out of line with the sensor clock (" + std::to_string(clock_.now()) + ")");
    return;
  }
  const std::int64_t before_utime = planner_.now_utime();
  const ClockEvent event = planner_.observe(in.sensor_utime, in.p_OM, in.position_valid);
  if (event == ClockEvent::kLate) {
    ++late_estimates_;
    return;
  }
  if (event == ClockEvent::kReset) {
    ++clock_resets_;
    node_.setError("the sensor clock went back from " + std::to_string(before_utime) + " to " +
                   std::to_string(in.sensor_utime) + " us: restarted, active trajectory dropped");
    last_active_utime_ = last_published_utime_ = in.sensor_utime;
    completed_id_ = 0;
  }
  last_pose_mono_us_ = lcmio::monotonicUtime();
  periodic();
}

bool PlannerNode::estimateStale(std::string* reason) const {
  if (last_pose_mono_us_ == 0) return false;   // none yet: the planner says so itself
  const double age_ms = static_cast<double>(lcmio::monotonicUtime() - last_pose_mono_us_) * 1e-3;
  if (age_ms <= options_.estimate_stale_ms) return false;
  *reason = "no POSE_ESTIMATE for " + detail::seconds(age_ms * 1e-3) +
            " s: the planner's clock (the sensor clock) is stale, refusing to plan";
  return true;
}

void PlannerNode::processQueue() {
  while (!queue_.empty()) {
    const mission_request_t msg = std::move(queue_.front());
    queue_.pop_front();
    answer(msg);
  }
}

void PlannerNode::answer(const mission_request_t& msg) {
  const auto runningId = [this]() { return planner_.running() ? planner_.active()->trajectory_id : 0; };
  const auto runningProgress = [this]() {
    return planner_.running() ? planner_.active()->progress(planner_.now_utime()) : 0.0;
  };
  const auto refuse = [&](const std::string& reason) {
    ++rejected_;
    publishStatus(msg.request_id, planner_status_t::STATUS_REJECTED, reason, runningId(), runningProgress());
  };

  MissionRequest request;
  const std::string invalid = fromMessage(msg, request);
  if (!invalid.empty()) {
    ++rejected_msgs_;
    node_.setError("MISSION_REQUEST " + std::to_string(msg.request_id) + ": " + invalid);
    refuse(invalid);
    return;
  }
  std::string stale;
  if (estimateStale(&stale)) {
    refuse(stale);
    return;
  }
  if (have_controller_ && request.kind != MissionKind::kStop &&
      (controller_fault_ || controller_mode_ == controller_status_t::MODE_DISABLED)) {
    refuse(std::string("the controller is ") + (controller_fault_ ? "in a fault stop" : "DISABLED") + " (" +
           controller_reason_ + "): acknowledge with CONTROL_MODE TRACK (lcdr-mission mode track) first");
    return;
  }
  Plan plan = planner_.plan(request);
  if (!plan.accepted) {
    refuse(plan.reason);
    return;
  }
  if (plan.path && plan.floating_start) {
    // Bring the clock up to date, so the start lead counts from now, not from before the check.
    const std::int64_t resets = clock_resets_;
    drain();
    if (clock_resets_ != resets) {   // the world restarted meanwhile: plan again from it
      plan = planner_.plan(request);
      if (!plan.accepted) {
        refuse(plan.reason);
        return;
      }
    }
  }
  const ActiveTrajectory* committed = planner_.commit(plan);
  ++accepted_;
  if (committed != nullptr) {
    publishTrajectory();
    last_active_utime_ = planner_.now_utime();
    publishStatus(msg.request_id, planner_status_t::STATUS_ACCEPTED,
                  "trajectory " + std::to_string(committed->trajectory_id) + ": " + plan.reason,
                  committed->trajectory_id, 0.0);
  } else {
    publishStatus(msg.request_id, planner_status_t::STATUS_ACCEPTED, plan.reason, runningId(), runningProgress());
  }
}

void PlannerNode::drain() {
  if (draining_) return;
  draining_ = true;
  // Bounded: at 1 kHz of estimates the queue empties long before.
  for (int i = 0; i < 100000 && node_.handle(0) > 0; ++i) {
  }
  draining_ = false;
}

void PlannerNode::periodic() {
  const ActiveTrajectory* a = planner_.active();
  if (a == nullptr) return;
  const std::int64_t now = planner_.now_utime();
  const bool awaiting_take_up = planner_.running() && followed_id_ != a->trajectory_id &&
                                abandoned_id_ != a->trajectory_id && now <= a->start_utime + kTakeOverUs;
  if (now - last_published_utime_ >= (awaiting_take_up ? kTakeUpRepublishPeriod_us : kRepublishPeriod_us)) {
    publishTrajectory();
  }
  if (planner_.running()) {
    if (now - last_active_utime_ >= kActivePeriod_us) {
      publishStatus(a->request_id, planner_status_t::STATUS_ACTIVE, "", a->trajectory_id, a->progress(now));
      last_active_utime_ = now;
    }
  } else if (completed_id_ != a->trajectory_id) {
    completed_id_ = a->trajectory_id;
    if (abandoned_id_ == a->trajectory_id) {
      ++rejected_;
      publishStatus(a->request_id, planner_status_t::STATUS_REJECTED, abandoned_reason_, a->trajectory_id, 1.0);
    } else {
      publishStatus(a->request_id, planner_status_t::STATUS_COMPLETED, "", a->trajectory_id, 1.0);
    }
  }
}

void PlannerNode::publishStatus(std::int64_t request_id, std::int8_t status, const std::string& reason,
                                std::int64_t trajectory_id, double progress) {
  planner_status_t s{};
  s.utime = planner_.now_utime();
  s.request_id = request_id;
  s.status = status;
  s.reason = reason;
  s.active_trajectory_id = trajectory_id;
  s.progress = progress;
  node_.publish(channels::PLANNER_STATUS, s);
}

void PlannerNode::publishTrajectory() {
  const ActiveTrajectory* a = planner_.active();
  if (a == nullptr) return;
  trajectory_t msg = toMessage(*a, planner_.now_utime());
  node_.publish(channels::TRAJECTORY, msg);
  last_published_utime_ = planner_.now_utime();
}

}  // namespace lcdr::planning
