// Message-level test of the lcdr-controller process on a private LCM port.
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/config/config.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/testing/messages.h"
#include "lcdr/testing/process.h"
#include "lcdr/trajectory_t.hpp"

namespace lcdr {
namespace {

pose_estimate_t estimate(std::int64_t utime, double x = 0.0, double z = -0.4) {
  return testing::poseEstimateAt(utime, Eigen::Vector3d(x, 0.0, z));
}

// The CABLE_STATE of the platform at (x, 0, z), at rest, holding.
cable_state_t sample(std::int64_t utime, double x = 0.0, double z = -0.4) {
  static const config::LcdrConfig config = config::loadConfig(LCDR_DEFAULT_CONFIG);
  static const model::RobotModel model(config.robot);
  return testing::cableStateAt(model, utime, Eigen::Vector3d(x, 0.0, z), Eigen::Vector3d::Zero(),
                               cable_state_t::ACT_HOLD);
}

struct Rx {
  std::vector<cable_cmd_t> cmds;
  std::vector<controller_status_t> status;
  std::vector<heartbeat_t> beats;
};

class ControllerProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    url_ = testing::privateLcmUrl(30);
    node_ = std::make_unique<lcmio::Node>("test", url_);
    node_->subscribe<cable_cmd_t>(channels::CABLE_CMD, [this](const cable_cmd_t& m) { rx_.cmds.push_back(m); });
    node_->subscribe<controller_status_t>(channels::CONTROLLER_STATUS,
                                          [this](const controller_status_t& m) { rx_.status.push_back(m); });
    node_->subscribe<heartbeat_t>(channels::HEARTBEAT, [this](const heartbeat_t& m) { rx_.beats.push_back(m); });
    proc_ = std::make_unique<testing::ChildProcess>(
        std::vector<std::string>{testing::binary("lcdr-controller"), "--lcm-url", url_, "--cable-model", "ideal"}, dir_.path() + "/ctl.log");
    // Wait for its first heartbeat: it is subscribed.
    for (int i = 0; i < 200 && rx_.beats.empty(); ++i) node_->handle(10);
    ASSERT_FALSE(rx_.beats.empty()) << proc_->log();
  }

  // Publishes a sample and its estimate, as they come live, and waits for the command
  // answering it.
  const cable_cmd_t* exchange(pose_estimate_t e) {
    cable_state_t s = sample(e.sensor_utime, e.position_m[0], e.position_m[2]);
    node_->publish(channels::CABLE_STATE, s);
    node_->publish(channels::POSE_ESTIMATE, e);
    return awaitCommand(e.sensor_utime);
  }

  const cable_cmd_t* awaitCommand(std::int64_t utime) {
    for (int i = 0; i < 200; ++i) {
      node_->handle(5);
      for (const auto& c : rx_.cmds) {
        if (c.sensor_utime == utime) return &c;
      }
    }
    return nullptr;
  }

  void drain(int ms) {
    for (int i = 0; i < ms / 5; ++i) node_->handle(5);
  }

  testing::TempDir dir_;
  std::string url_;
  std::unique_ptr<lcmio::Node> node_;
  std::unique_ptr<testing::ChildProcess> proc_;
  Rx rx_;
};

TEST_F(ControllerProcess, AnswersEachEstimateAndTracksATrajectory) {
  const cable_cmd_t* c = exchange(estimate(0));
  ASSERT_NE(c, nullptr) << proc_->log();
  EXPECT_EQ(c->mode, cable_cmd_t::MODE_HOLD);
  EXPECT_EQ(c->num_cables, 9);
  EXPECT_GE(c->cable_tension_n[0], 20.0);   // t_min plus the pair margin (controller_test)
  EXPECT_NEAR(c->winch_tension_n[0], c->cable_tension_n[0] + c->cable_tension_n[1], 1e-9);
  EXPECT_EQ(c->solve_status, cable_cmd_t::SOLVE_OK);

  // A 1 s move 5 cm along -x as one quintic segment: x(tau) = -0.05 (10 s^3 - 15 s^4 + 6 s^5).
  trajectory_t t{};
  t.trajectory_id = 5;
  t.start_utime = 1000;
  t.num_segments = 1;
  trajectory_segment_t seg{};
  seg.duration_s = 1.0;
  seg.coeffs[0][3] = -0.5;
  seg.coeffs[0][4] = 0.75;
  seg.coeffs[0][5] = -0.3;
  seg.coeffs[2][0] = -0.4;
  t.segments.push_back(seg);
  node_->publish(channels::TRAJECTORY, t);
  drain(50);
  const cable_cmd_t* c2 = exchange(estimate(501000));
  ASSERT_NE(c2, nullptr);
  EXPECT_EQ(c2->mode, cable_cmd_t::MODE_TRACK);
  EXPECT_NE(c2->winch_speed_ff_mps[0], 0.0);   // feedforward along the path
  drain(20);
  ASSERT_FALSE(rx_.status.empty());
  const controller_status_t& st = rx_.status.back();
  EXPECT_EQ(st.trajectory_id, 5);
  // The setpoint is taken where the command acts: control.actuation_delay_ms after the sample
  // (half way at tau = 0.5 s without it).
  const double tau = 0.5 + config::loadConfig(LCDR_DEFAULT_CONFIG).control.actuation_delay_ms * 1e-3;
  const double x_d = -0.05 * (10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5));
  EXPECT_NEAR(st.desired_position_m[0], x_d, 1e-12);
  EXPECT_NEAR(st.tracking_error_m[0], x_d, 1e-9);   // the platform at rest at x = 0

  // An operator HOLD sticks: the planner's 1 Hz re-send of the same trajectory does not
  // put the controller back into TRACK.
  control_mode_t hold{};
  hold.mode = control_mode_t::MODE_HOLD;
  hold.reason = "operator";
  node_->publish(channels::CONTROL_MODE, hold);
  drain(30);
  node_->publish(channels::TRAJECTORY, t);
  drain(30);
  const cable_cmd_t* c3 = exchange(estimate(502000));
  ASSERT_NE(c3, nullptr);
  EXPECT_EQ(c3->mode, cable_cmd_t::MODE_HOLD);
}

TEST_F(ControllerProcess, RejectsBadInputAndKeepsRunning) {
  ASSERT_NE(exchange(estimate(0)), nullptr);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  cable_state_t s1 = sample(1000);
  node_->publish(channels::CABLE_STATE, s1);
  pose_estimate_t bad = estimate(1000);
  bad.position_m[1] = nan;
  node_->publish(channels::POSE_ESTIMATE, bad);
  pose_estimate_t absurd = estimate(1000);
  absurd.position_m[0] = 1e9;   // well formed, not this robot
  node_->publish(channels::POSE_ESTIMATE, absurd);
  // A sample from the far future, and one of a robot with 100 winches: neither may become
  // the sensor clock, neither is answered.
  cable_state_t future = sample(1'500'000'000'000'000'000);
  node_->publish(channels::CABLE_STATE, future);
  cable_state_t wrong = sample(3000);
  wrong.num_winches = 100;
  node_->publish(channels::CABLE_STATE, wrong);
  trajectory_t t{};
  t.trajectory_id = 9;
  t.num_segments = 1;
  trajectory_segment_t seg{};
  seg.duration_s = 1.0;
  seg.coeffs[0][0] = nan;
  t.segments.push_back(seg);
  node_->publish(channels::TRAJECTORY, t);
  control_mode_t m{};
  m.mode = 9;
  node_->publish(channels::CONTROL_MODE, m);
  drain(50);
  // Still answering real samples, still holding, nothing tracked.
  const cable_cmd_t* c = exchange(estimate(2000));
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->mode, cable_cmd_t::MODE_HOLD);
  drain(20);
  EXPECT_EQ(rx_.status.back().rejected_msgs, 6);
  EXPECT_EQ(rx_.status.back().trajectory_id, 0);
  for (const auto& cmd : rx_.cmds) {
    EXPECT_NE(cmd.sensor_utime, 3000);
    EXPECT_NE(cmd.sensor_utime, 1'500'000'000'000'000'000);
  }
}

// The estimator falls silent: every sample is still answered, from the controller's own
// kinematics of that sample (degraded, reported, counted once per sample), and the loop stays
// closed; when estimates come back they are used again. No fault HOLD.
TEST_F(ControllerProcess, ASilentEstimatorIsRiddenThroughOnOwnKinematics) {
  ASSERT_NE(exchange(estimate(0)), nullptr);
  for (int k = 1; k <= 10; ++k) {   // samples 1..10 ms, 0.1 mm along -x each, no estimate
    cable_state_t s = sample(k * 1000, -0.0001 * k);
    node_->publish(channels::CABLE_STATE, s);
    ASSERT_NE(awaitCommand(k * 1000), nullptr) << "sample " << k << " unanswered";
  }
  drain(20);
  ASSERT_FALSE(rx_.status.empty());
  const controller_status_t& st = rx_.status.back();
  EXPECT_EQ(st.sensor_utime, 10000);
  EXPECT_EQ(st.mode, controller_status_t::MODE_HOLD);
  EXPECT_EQ(st.feedback, controller_status_t::FEEDBACK_KINEMATICS);
  EXPECT_NE(st.mode_reason.find("own kinematics"), std::string::npos) << st.mode_reason;
  EXPECT_NEAR(st.estimated_position_m[0], -0.0010, 0.2e-3);   // the closed form of sample 10, tracked
  EXPECT_EQ(st.stale_estimates, 10);                           // once per sample, not twice
  for (const auto& cmd : rx_.cmds) EXPECT_EQ(cmd.mode, cable_cmd_t::MODE_HOLD);
  // The estimator is back: once its estimates agree with the kinematics for a while, the
  // controller uses them again.
  for (int k = 11; k <= 60; ++k) ASSERT_NE(exchange(estimate(k * 1000, -0.0010)), nullptr);
  drain(20);
  EXPECT_EQ(rx_.status.back().sensor_utime, 60000);
  EXPECT_EQ(rx_.status.back().feedback, controller_status_t::FEEDBACK_ESTIMATOR) << rx_.status.back().mode_reason;
  EXPECT_LT(rx_.status.back().stale_estimates, 60);
}

// Lockstep: the simulator repeats a sample whose command was lost; the controller answers it
// again with the same command.
TEST_F(ControllerProcess, ARepeatedSampleIsAnsweredAgain) {
  const cable_cmd_t* c = exchange(estimate(0));
  ASSERT_NE(c, nullptr);
  const cable_cmd_t first = *c;
  rx_.cmds.clear();
  cable_state_t again = sample(0);
  node_->publish(channels::CABLE_STATE, again);
  const cable_cmd_t* c2 = awaitCommand(0);
  ASSERT_NE(c2, nullptr);
  EXPECT_EQ(c2->cable_tension_n, first.cable_tension_n);
  EXPECT_EQ(c2->mode, first.mode);
}

TEST_F(ControllerProcess, DisabledCommandsZeroTension) {
  ASSERT_NE(exchange(estimate(0)), nullptr);
  control_mode_t m{};
  m.mode = control_mode_t::MODE_DISABLED;
  m.reason = "test";
  node_->publish(channels::CONTROL_MODE, m);
  drain(30);
  const cable_cmd_t* c = exchange(estimate(20000));
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->mode, cable_cmd_t::MODE_DISABLED);
  EXPECT_EQ(c->cable_tension_n[0], 0.0);
}

}  // namespace
}  // namespace lcdr
