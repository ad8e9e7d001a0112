// In-process tests of PlannerNode over LCM's memq:// transport (one LCM instance: what the node
// publishes is delivered to the test's subscribers on the same instance). Deterministic: the test
// drives the sensor clock through the POSE_ESTIMATEs it publishes.
#include "lcdr/planning/planner_node.h"

#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/planning/messages.h"
#include "lcdr/trajectory_t.hpp"
#include "lcdr/controller_status_t.hpp"
#include "test_helpers.h"

namespace lcdr::planning {
namespace {

using test::contains;

constexpr std::int64_t kT0_us = 1000000;

class PlannerNodeTest : public ::testing::Test {
 protected:
  PlannerNodeTest() : config_(test::defaultConfig()), node_("planner", "memq://") {
    node_.subscribe<planner_status_t>(channels::PLANNER_STATUS, [this](const planner_status_t& m) {
      statuses_.push_back(m);
      events_.push_back("status");
    });
    node_.subscribe<trajectory_t>(channels::TRAJECTORY, [this](const trajectory_t& m) {
      trajectories_.push_back(m);
      events_.push_back("trajectory");
    });
    node_.subscribe<heartbeat_t>(channels::HEARTBEAT, [this](const heartbeat_t& m) { beats_.push_back(m); });
  }

  void pose(std::int64_t sensor_utime) {
    pose_estimate_t m{};
    m.sensor_utime = m.utime = sensor_utime;
    m.position_m[2] = -0.4;
    m.health = pose_estimate_t::HEALTH_OK;
    m.excluded_winch = -1;
    m.num_winches = 6;
    m.residual_m.assign(6, 0.0);
    node_.publish(channels::POSE_ESTIMATE, m);
  }

  void request(const MissionRequest& r) {
    mission_request_t m = toMessage(r);
    node_.publish(channels::MISSION_REQUEST, m);
  }

  // Handles everything queued on the memq instance (one message per spinOnce).
  static void spin(PlannerNode& planner) {
    for (int i = 0; i < 200; ++i) planner.spinOnce(0);
  }

  std::vector<planner_status_t> withStatus(std::int8_t status) const {
    std::vector<planner_status_t> out;
    for (const auto& s : statuses_) {
      if (s.status == status) out.push_back(s);
    }
    return out;
  }

  config::LcdrConfig config_;
  lcmio::Node node_;
  std::vector<planner_status_t> statuses_;
  std::vector<trajectory_t> trajectories_;
  std::vector<heartbeat_t> beats_;
  std::vector<std::string> events_;
};

TEST_F(PlannerNodeTest, AcceptedCirclePublishesTheTrajectoryThenTheAnswer) {
  PlannerNode planner(config_, node_, {});
  pose(kT0_us);
  spin(planner);
  request(test::circle(42));
  spin(planner);
  ASSERT_EQ(statuses_.size(), 1u);
  const planner_status_t& s = statuses_[0];
  EXPECT_EQ(s.request_id, 42);
  EXPECT_EQ(s.status, planner_status_t::STATUS_ACCEPTED) << s.reason;
  EXPECT_TRUE(contains(s.reason, "CIRCLE")) << s.reason;
  ASSERT_EQ(trajectories_.size(), 1u);
  EXPECT_EQ(events_, (std::vector<std::string>{"trajectory", "status"}));
  const trajectory_t& t = trajectories_[0];
  EXPECT_EQ(t.trajectory_id, s.active_trajectory_id);
  EXPECT_EQ(t.trajectory_id, 1);
  EXPECT_EQ(t.start_utime, kT0_us + kStartLead_us);
  EXPECT_EQ(t.utime, kT0_us);
  EXPECT_EQ(t.num_segments, 500);
  trajectory::PiecewisePolynomial path;
  EXPECT_EQ(contract::trajectoryFromMessage(t, contract::boundsFor(test::defaultConfig()), path), "");
  EXPECT_EQ(node_.counters().value("requests"), 1);
  EXPECT_EQ(node_.counters().value("accepted"), 1);
}

TEST_F(PlannerNodeTest, ReportsActiveAtTenHertzCompletedOnceAndRepublishesAtOneHertz) {
  PlannerNode planner(config_, node_, {});
  pose(kT0_us);
  spin(planner);
  request(test::circle(7));
  spin(planner);
  ASSERT_EQ(trajectories_.size(), 1u);
  const std::int64_t id = trajectories_[0].trajectory_id;
  // 6.5 s of sensor time in 10 ms steps; the circle runs from T0 + 0.2 s to T0 + 5.2 s.
  for (std::int64_t t = kT0_us + 10000; t <= kT0_us + 6500000; t += 10000) {
    pose(t);
    spin(planner);
  }
  const auto active = withStatus(planner_status_t::STATUS_ACTIVE);
  EXPECT_NEAR(static_cast<double>(active.size()), 52.0, 1.0);   // 5.2 s at 10 Hz
  double last = 0.0;
  for (const auto& a : active) {
    EXPECT_EQ(a.request_id, 7);
    EXPECT_EQ(a.active_trajectory_id, id);
    EXPECT_GE(a.progress, last);
    EXPECT_LE(a.progress, 1.0);
    last = a.progress;
  }
  const auto completed = withStatus(planner_status_t::STATUS_COMPLETED);
  ASSERT_EQ(completed.size(), 1u);
  EXPECT_EQ(completed[0].request_id, 7);
  EXPECT_EQ(completed[0].active_trajectory_id, id);
  EXPECT_EQ(completed[0].progress, 1.0);
  EXPECT_GE(completed[0].utime, kT0_us + kStartLead_us + 5000000);
  EXPECT_LE(completed[0].utime, kT0_us + kStartLead_us + 5010000);
  // The first publication; with no controller taking it up, every 50 ms until kTakeOverUs after
  // its start (T0 + 0.4 s); then one per second of sensor time (also after it has ended).
  ASSERT_EQ(trajectories_.size(), 15u);
  for (std::size_t i = 0; i < trajectories_.size(); ++i) {
    EXPECT_EQ(trajectories_[i].trajectory_id, id);
    const std::int64_t expected = i <= 8 ? kT0_us + static_cast<std::int64_t>(i) * kTakeUpRepublishPeriod_us
                                         : kT0_us + 400000 + static_cast<std::int64_t>(i - 8) * kRepublishPeriod_us;
    EXPECT_EQ(trajectories_[i].utime, expected) << i;
  }
}

// A lost TRAJECTORY must not cost the mission: until the controller tracks it, it goes out every
// 50 ms; once the controller does, at 1 Hz again.
TEST_F(PlannerNodeTest, ATrajectoryIsSentOftenUntilTheControllerTakesItUp) {
  PlannerNode planner(config_, node_, {});
  const auto status = [this](std::int64_t utime, std::int8_t mode, std::int64_t trajectory_id) {
    controller_status_t c{};
    c.utime = c.sensor_utime = utime;
    c.mode = mode;
    c.trajectory_id = trajectory_id;
    c.mode_reason = mode == controller_status_t::MODE_TRACK ? "tracking" : "start-up";
    c.desired_position_m[2] = c.estimated_position_m[2] = -0.4;
    c.min_tension_n = 20.0;
    c.max_tension_n = 40.0;
    node_.publish(channels::CONTROLLER_STATUS, c);
  };
  pose(kT0_us);
  status(kT0_us, controller_status_t::MODE_HOLD, 0);
  spin(planner);
  request(test::circle(5));
  spin(planner);
  ASSERT_EQ(trajectories_.size(), 1u);
  const std::int64_t id = trajectories_[0].trajectory_id;
  const std::int64_t start = trajectories_[0].start_utime;
  for (std::int64_t t = kT0_us + 10000; t <= kT0_us + 3000000; t += 10000) {
    pose(t);
    const bool tracking = t >= start;   // the controller takes it up at its start
    status(t, tracking ? controller_status_t::MODE_TRACK : controller_status_t::MODE_HOLD, tracking ? id : 0);
    spin(planner);
  }
  std::vector<std::int64_t> sent;
  for (const auto& t : trajectories_) sent.push_back(t.utime - kT0_us);
  // T0, every 50 ms up to the take-up at the start (T0 + 0.2 s), then 1 s after the last.
  EXPECT_EQ(sent, (std::vector<std::int64_t>{0, 50000, 100000, 150000, 200000, 1200000, 2200000}));
  EXPECT_EQ(withStatus(planner_status_t::STATUS_REJECTED).size(), 0u);
}

// What the controller does with the plan decides its outcome: a trajectory it stops following
// is "not completed" (REJECTED with the controller's reason), never COMPLETED; while it is in a
// fault stop, missions are refused.
TEST_F(PlannerNodeTest, ATrajectoryTheControllerAbandonedIsNotCompleted) {
  PlannerNode planner(config_, node_, {});
  const auto status = [this](std::int64_t utime, std::int8_t mode, std::int64_t trajectory_id, bool fault,
                             const std::string& reason) {
    controller_status_t c{};
    c.utime = c.sensor_utime = utime;
    c.mode = mode;
    c.trajectory_id = trajectory_id;
    c.fault_latched = fault;
    c.mode_reason = reason;
    c.desired_position_m[2] = c.estimated_position_m[2] = -0.4;
    c.min_tension_n = 20.0;
    c.max_tension_n = 40.0;
    node_.publish(channels::CONTROLLER_STATUS, c);
  };
  pose(kT0_us);
  status(kT0_us, controller_status_t::MODE_HOLD, 0, false, "start-up");
  spin(planner);
  request(test::circle(8));
  spin(planner);
  ASSERT_EQ(trajectories_.size(), 1u);
  const std::int64_t id = trajectories_[0].trajectory_id;
  for (std::int64_t t = kT0_us + 10000; t <= kT0_us + 6000000; t += 10000) {
    pose(t);
    const bool faulted = t > kT0_us + 2000000;   // a fault stop 2 s into the circle
    status(t, faulted ? controller_status_t::MODE_HOLD : controller_status_t::MODE_TRACK, faulted ? 0 : id, faulted,
           faulted ? "POSE_ESTIMATE LOST, and no usable cable lengths: fault stop" : "tracking");
    spin(planner);
  }
  EXPECT_TRUE(withStatus(planner_status_t::STATUS_COMPLETED).empty());
  const auto rejected = withStatus(planner_status_t::STATUS_REJECTED);
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_EQ(rejected[0].request_id, 8);
  EXPECT_TRUE(contains(rejected[0].reason, "not completed")) << rejected[0].reason;
  EXPECT_TRUE(contains(rejected[0].reason, "fault stop")) << rejected[0].reason;
  // A new mission while the fault stop holds is refused with what to do.
  request(test::circle(9));
  spin(planner);
  ASSERT_EQ(statuses_.back().request_id, 9);
  EXPECT_EQ(statuses_.back().status, planner_status_t::STATUS_REJECTED);
  EXPECT_TRUE(contains(statuses_.back().reason, "mode track")) << statuses_.back().reason;
}

TEST_F(PlannerNodeTest, BadRequestsAreRejectedWithAReasonAndCounted) {
  PlannerNode planner(config_, node_, {});
  request(test::moveTo(1, Eigen::Vector3d(0, 0, -0.5)));   // no estimate yet
  spin(planner);
  pose(kT0_us);
  MissionRequest nan_radius = test::circle(2, Eigen::Vector3d::Zero(), std::nan(""));
  request(nan_radius);
  request(test::moveTo(3, Eigen::Vector3d(0.5, 0, -0.4)));   // outside the box
  mission_request_t bad_count = toMessage(test::stop(4));
  bad_count.kind = mission_request_t::KIND_WAYPOINTS;
  node_.publish(channels::MISSION_REQUEST, bad_count);   // WAYPOINTS without waypoints
  // Undecodable bytes: counted by lcmio as a decode error, cannot be answered.
  const std::vector<std::uint8_t> garbage(7, 0xab);
  node_.lcm().publish(channels::MISSION_REQUEST, garbage.data(), static_cast<unsigned>(garbage.size()));
  pose_estimate_t bad_pose{};
  bad_pose.num_winches = 0;   // not the robot's 6
  node_.publish(channels::POSE_ESTIMATE, bad_pose);
  spin(planner);

  ASSERT_EQ(statuses_.size(), 4u);
  for (const auto& s : statuses_) EXPECT_EQ(s.status, planner_status_t::STATUS_REJECTED);
  EXPECT_EQ(statuses_[0].request_id, 1);
  EXPECT_TRUE(contains(statuses_[0].reason, "no POSE_ESTIMATE received yet")) << statuses_[0].reason;
  EXPECT_EQ(statuses_[1].reason, "radius must be > 0 and finite, got nan");
  EXPECT_EQ(statuses_[2].reason, "target (0.5, 0, -0.4) m is outside the workspace box x in [-0.3, 0.3] m");
  EXPECT_EQ(statuses_[3].reason, "WAYPOINTS needs at least 1 waypoint, got 0");
  EXPECT_TRUE(trajectories_.empty());
  EXPECT_EQ(node_.counters().value("requests"), 4);
  EXPECT_EQ(node_.counters().value("rejected"), 4);
  EXPECT_EQ(node_.counters().value("rejected_msgs"), 3);   // NaN, num_waypoints, the pose
  EXPECT_EQ(node_.counters().value("decode_errors"), 1);
  // The counters are in HEARTBEAT.
  beats_.clear();
  node_.publishHeartbeat();
  spin(planner);
  ASSERT_FALSE(beats_.empty());
  const heartbeat_t& hb = beats_.back();
  for (const char* name : {"requests", "accepted", "rejected", "rejected_msgs", "decode_errors"}) {
    EXPECT_NE(std::find(hb.counter_names.begin(), hb.counter_names.end(), name), hb.counter_names.end()) << name;
  }
  // And it still plans.
  request(test::moveTo(5, Eigen::Vector3d(0, 0, -0.5)));
  spin(planner);
  EXPECT_EQ(statuses_.back().status, planner_status_t::STATUS_ACCEPTED) << statuses_.back().reason;
}

TEST_F(PlannerNodeTest, BusyRuleAndStopOverMessages) {
  PlannerNode planner(config_, node_, {});
  pose(kT0_us);
  request(test::circle(1));
  spin(planner);
  pose(kT0_us + 2000000);
  request(test::moveTo(2, Eigen::Vector3d(0, 0, -0.5)));
  request(test::stop(3));
  spin(planner);
  std::vector<planner_status_t> answers;   // leave out the ACTIVE reports
  for (const auto& s : statuses_) {
    if (s.status == planner_status_t::STATUS_ACCEPTED || s.status == planner_status_t::STATUS_REJECTED) {
      answers.push_back(s);
    }
  }
  ASSERT_EQ(answers.size(), 3u);
  EXPECT_EQ(answers[1].request_id, 2);
  EXPECT_EQ(answers[1].status, planner_status_t::STATUS_REJECTED);
  EXPECT_TRUE(contains(answers[1].reason, "busy: send STOP first")) << answers[1].reason;
  EXPECT_EQ(answers[1].active_trajectory_id, trajectories_[0].trajectory_id);
  EXPECT_EQ(answers[2].request_id, 3);
  EXPECT_EQ(answers[2].status, planner_status_t::STATUS_ACCEPTED) << answers[2].reason;
  // The circle (published, then re-published at 1 Hz), then the stop.
  ASSERT_GE(trajectories_.size(), 2u);
  const trajectory_t& stop = trajectories_.back();
  EXPECT_EQ(stop.trajectory_id, trajectories_[0].trajectory_id + 1);
  EXPECT_EQ(stop.start_utime, kT0_us + 2000000);   // a STOP starts now (see planner.h)
  EXPECT_EQ(answers[2].active_trajectory_id, stop.trajectory_id);
}

TEST_F(PlannerNodeTest, RequestsAreRefusedWhileEstimatesAreStale) {
  PlannerNodeOptions options;
  options.estimate_stale_ms = 20.0;
  PlannerNode planner(config_, node_, options);
  pose(kT0_us);
  spin(planner);
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  request(test::moveTo(1, Eigen::Vector3d(0, 0, -0.5)));
  spin(planner);
  ASSERT_EQ(statuses_.size(), 1u);
  EXPECT_EQ(statuses_[0].status, planner_status_t::STATUS_REJECTED);
  EXPECT_TRUE(contains(statuses_[0].reason, "is stale")) << statuses_[0].reason;
  EXPECT_EQ(node_.state(), heartbeat_t::STATE_DEGRADED);
  pose(kT0_us + 1000);
  request(test::moveTo(2, Eigen::Vector3d(0, 0, -0.5)));
  spin(planner);
  EXPECT_EQ(statuses_.back().status, planner_status_t::STATUS_ACCEPTED) << statuses_.back().reason;
  EXPECT_EQ(node_.state(), heartbeat_t::STATE_RUNNING);
}

}  // namespace
}  // namespace lcdr::planning
