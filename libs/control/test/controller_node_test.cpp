// ControllerNode in process (memq://): the ride-through policy, message by message, with no
// timing involved (the handlers are called directly, as log replay does).
#include "lcdr/control/controller_node.h"

#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/channels.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/testing/messages.h"

namespace lcdr::control {
namespace {

class ControllerNodeTest : public ::testing::Test {
 protected:
  ControllerNodeTest()
      : config_(idealCables(config::loadConfig(LCDR_DEFAULT_CONFIG))), model_(config_.robot),
        node_("controller", "memq://"), controller_(config_, node_) {}

  // The samples below are the geometric lengths (inextensible cables), as an ideal-cable
  // deployment runs the controller (--cable-model ideal).
  static config::LcdrConfig idealCables(config::LcdrConfig c) {
    config::applyCableModel(c, config::CableModel::kIdeal);
    return c;
  }

  cable_state_t sample(std::int64_t utime, const Eigen::Vector3d& p, const Eigen::Vector3d& v = Eigen::Vector3d::Zero()) {
    cable_state_t s = testing::cableStateAt(model_, utime, p, v);
    s.seq = seq_++;   // the simulator's message counter
    return s;
  }

  pose_estimate_t estimate(std::int64_t utime, const Eigen::Vector3d& p, std::int8_t health = pose_estimate_t::HEALTH_OK) {
    return testing::poseEstimateAt(utime, p, health);
  }

  // The last CONTROLLER_STATUS the node published (memq delivers on handle()).
  void collect() {
    while (node_.handle(0) > 0) {
    }
  }

  void SetUp() override {
    node_.subscribe<controller_status_t>(channels::CONTROLLER_STATUS,
                                         [this](const controller_status_t& m) { status_.push_back(m); });
    node_.subscribe<cable_cmd_t>(channels::CABLE_CMD, [this](const cable_cmd_t& m) { cmds_.push_back(m); });
    controller_.onCableState(sample(0, home_));
    controller_.onEstimate(estimate(0, home_));
    collect();
    ASSERT_EQ(cmds_.size(), 1u);
  }

  const Eigen::Vector3d home_{0.0, 0.0, -0.4};
  std::int64_t seq_ = 0;
  config::LcdrConfig config_;
  model::RobotModel model_;
  lcmio::Node node_;
  ControllerNode controller_;
  std::vector<controller_status_t> status_;
  std::vector<cable_cmd_t> cmds_;
};

// A LOST estimate is replaced by the controller's own estimate of that sample (the estimator's
// algorithm on the same lengths), not by the estimator's last word.
TEST_F(ControllerNodeTest, ALostEstimateIsReplacedByTheControllersOwnEstimate) {
  const Eigen::Vector3d offset(0.0002, -0.0001, 0.0003);
  const Eigen::Vector3d p = home_ + Eigen::Vector3d(0.001, 0.0, 0.0);
  for (int k = 1; k <= 200; ++k) {
    controller_.onCableState(sample(k * 1000, p));
    controller_.onEstimate(estimate(k * 1000, p + offset));   // an estimator that is off
    collect();
  }
  controller_.onCableState(sample(201000, p));
  controller_.onEstimate(estimate(201000, p + offset, pose_estimate_t::HEALTH_LOST));
  collect();
  const controller_status_t& st = status_.back();
  EXPECT_EQ(st.sensor_utime, 201000);
  EXPECT_EQ(st.feedback, controller_status_t::FEEDBACK_KINEMATICS);
  EXPECT_FALSE(st.fault_latched);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(st.estimated_position_m[i], p[i], 2e-6) << i;
}

// A DEGRADED estimate (five winches, still over-determined) is feedback as an OK one is; and one
// bad reading is left out of the controller's own estimate as the estimator leaves it out
// (docs/architecture.md, "Safety chain"): flagged, non-finite, or plausible but far off (a stuck
// encoder), the own estimate of that sample is still the platform's position.
TEST_F(ControllerNodeTest, DegradedIsFeedbackAndOneBadReadingIsLeftOutOfTheOwnEstimate) {
  const Eigen::Vector3d offset(0.0002, -0.0001, 0.0003);
  const Eigen::Vector3d p = home_ + Eigen::Vector3d(0.001, -0.002, 0.0);
  std::int64_t t = 0;
  for (int k = 1; k <= 50; ++k) {
    t = k * 1000;
    controller_.onCableState(sample(t, p));
    pose_estimate_t e = estimate(t, p + offset, pose_estimate_t::HEALTH_DEGRADED);
    e.excluded_winch = 2;
    controller_.onEstimate(e);
    collect();
    const controller_status_t& st = status_.back();
    ASSERT_EQ(st.sensor_utime, t);
    EXPECT_EQ(st.feedback, controller_status_t::FEEDBACK_ESTIMATOR) << t;
    for (int i = 0; i < 3; ++i) EXPECT_EQ(st.estimated_position_m[i], p[i] + offset[i]) << t;
  }
  EXPECT_EQ(controller_.fallbackSteps(), 0);
  for (int k = 1; k <= 30; ++k) {
    t += 1000;
    cable_state_t s = sample(t, p);
    switch (k % 3) {
      case 0: s.fault[3] = cable_state_t::FAULT_ENCODER; s.length_m[3] += 0.05; break;   // flagged
      case 1: s.length_m[3] = std::numeric_limits<double>::quiet_NaN(); break;           // unusable
      case 2: s.length_m[3] += 0.03; break;                                              // stuck: plausible, 30 mm off
    }
    controller_.onCableState(s);
    controller_.onEstimate(estimate(t, p, pose_estimate_t::HEALTH_LOST));   // answered from the own estimate
    collect();
    const controller_status_t& st = status_.back();
    ASSERT_EQ(st.sensor_utime, t);
    EXPECT_EQ(st.feedback, controller_status_t::FEEDBACK_KINEMATICS) << "variant " << k % 3;
    EXPECT_FALSE(st.fault_latched);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(st.estimated_position_m[i], p[i], 2e-6) << "variant " << k % 3 << " axis " << i;
  }
  EXPECT_EQ(controller_.fallbackSteps(), 30);
}

// The own estimate's velocity comes from the estimator's filter on the fitted positions (not
// the raw drum speeds): on a platform moving at constant velocity it settles onto the truth.
TEST_F(ControllerNodeTest, OwnEstimateTracksAMovingPlatform) {
  const Eigen::Vector3d v(0.1, -0.05, 0.02);
  for (int k = 1; k <= 300; ++k) {
    controller_.onCableState(sample(k * 1000, home_ + v * (k * 1e-3), v));
    collect();
  }
  const controller_status_t& st = status_.back();
  EXPECT_EQ(st.sensor_utime, 300000);
  EXPECT_EQ(st.feedback, controller_status_t::FEEDBACK_KINEMATICS);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(st.estimated_position_m[i], home_[i] + v[i] * 0.3, 5e-6) << i;
  EXPECT_EQ(controller_.fallbackSteps(), 299);   // 1000 waited for its estimate; 2000 came first
}

TEST_F(ControllerNodeTest, TooLongOnOwnKinematicsIsAFaultStopStillClosedOnThem) {
  const std::int64_t limit_us = static_cast<std::int64_t>(config_.control.fallback_max_s * 1e6);
  std::int64_t t = 1000;
  controller_.onCableState(sample(t, home_));
  for (t = 2000; t <= limit_us + 10000; t += 1000) {
    controller_.onCableState(sample(t, home_));
    collect();   // memq queues at most 30 messages per subscription
  }
  const controller_status_t& st = status_.back();
  EXPECT_TRUE(st.fault_latched);
  EXPECT_EQ(st.mode, controller_status_t::MODE_HOLD);
  EXPECT_EQ(st.feedback, controller_status_t::FEEDBACK_KINEMATICS);   // not blind
  EXPECT_NE(st.mode_reason.find("fault stop"), std::string::npos) << st.mode_reason;
  // Every sample was answered exactly once, but 1000 (its estimate was awaited, 2000 came first).
  EXPECT_EQ(static_cast<std::int64_t>(cmds_.size()), t / 1000 - 1);
}

TEST_F(ControllerNodeTest, NoUsableKinematicsExtrapolatesThenStops) {
  const std::int64_t extrapolate_us = static_cast<std::int64_t>(config_.control.extrapolate_max_ms * 1000.0);
  std::int64_t t = 1000;
  for (; t <= extrapolate_us + 5000; t += 1000) {
    cable_state_t s = sample(t, home_);
    s.fault[0] = cable_state_t::FAULT_ENCODER;   // two bad encoders: no own estimate either
    s.fault[1] = cable_state_t::FAULT_ENCODER;
    controller_.onCableState(s);
    controller_.onTimer(lcmio::monotonicUtime() + 1'000'000);   // its estimate never comes
    collect();
    if (t <= extrapolate_us) {
      EXPECT_EQ(status_.back().feedback, controller_status_t::FEEDBACK_EXTRAPOLATED) << t;
      EXPECT_FALSE(status_.back().fault_latched) << t;
    }
  }
  EXPECT_TRUE(status_.back().fault_latched);
  EXPECT_EQ(status_.back().mode, controller_status_t::MODE_HOLD);
}

// A sample answered without its estimate counts once in stale_estimates (CONTROLLER_STATUS and
// HEARTBEAT), however many times the timer fires for it, its estimate comes late, it is LOST, or
// the actuator layer repeats it; a sample answered from its estimate never counts.
TEST_F(ControllerNodeTest, EachSampleAnsweredWithoutItsEstimateCountsExactlyOnce) {
  const std::int64_t far_future = lcmio::monotonicUtime() + 1'000'000'000;
  std::int64_t expected = 0;
  // Late by the timer (fired three times), then its estimate after the answer.
  controller_.onCableState(sample(1000, home_));
  for (int i = 0; i < 3; ++i) controller_.onTimer(far_future);
  controller_.onEstimate(estimate(1000, home_));
  collect();
  ++expected;
  EXPECT_EQ(controller_.fallbackSteps(), expected);
  // On own kinematics now: each sample answered on arrival; the timer, a LOST estimate, a late
  // healthy one and a repeat of the sample add nothing.
  for (std::int64_t t = 2000; t <= 5000; t += 1000) {
    const cable_state_t s = sample(t, home_);
    controller_.onCableState(s);
    controller_.onTimer(far_future);
    controller_.onEstimate(estimate(t, home_, pose_estimate_t::HEALTH_LOST));
    controller_.onEstimate(estimate(t, home_));
    cable_state_t again = s;   // the simulator's re-send: the same sample, a newer seq
    again.seq = seq_++;
    controller_.onCableState(again);   // a repeat, answered again
    collect();
    ++expected;
    EXPECT_EQ(controller_.fallbackSteps(), expected) << t;
  }
  EXPECT_EQ(node_.counters().value("reanswered_samples"), 4);
  // Estimates in time again: the controller returns to them once they agree; the samples up to
  // then are still answered from its kinematics, one count each, and none after.
  std::int64_t t = 6000;
  for (; t <= 60000; t += 1000) {
    controller_.onCableState(sample(t, home_));
    controller_.onEstimate(estimate(t, home_));
    collect();
  }
  ASSERT_EQ(status_.back().feedback, controller_status_t::FEEDBACK_ESTIMATOR) << status_.back().mode_reason;
  // Every CONTROLLER_STATUS after the first (set-up) one is the answer to one sample.
  std::int64_t answered_without = 0;
  for (const controller_status_t& st : status_) answered_without += st.feedback != controller_status_t::FEEDBACK_ESTIMATOR;
  EXPECT_EQ(static_cast<std::int64_t>(status_.size()), 1 + (t - 1000) / 1000);
  EXPECT_GT(answered_without, expected);   // the agreement took some samples
  EXPECT_LT(answered_without, 40);
  EXPECT_EQ(controller_.fallbackSteps(), answered_without);
  EXPECT_EQ(status_.back().stale_estimates, answered_without);
  EXPECT_EQ(node_.counters().value("stale_estimates"), answered_without);
  // And stays: estimated samples add nothing.
  for (; t <= 70000; t += 1000) {
    controller_.onCableState(sample(t, home_));
    controller_.onEstimate(estimate(t, home_));
    collect();
  }
  EXPECT_EQ(controller_.fallbackSteps(), answered_without);
  EXPECT_EQ(status_.back().stale_estimates, answered_without);
}

TEST_F(ControllerNodeTest, AnEstimateOfASampleNeverSeenIsRejected) {
  controller_.onEstimate(estimate(777000, home_));
  collect();
  EXPECT_EQ(node_.counters().value("rejected_msgs"), 1);
  EXPECT_EQ(cmds_.size(), 1u);
}

}  // namespace
}  // namespace lcdr::control
