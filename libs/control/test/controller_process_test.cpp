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
#include "lcdr/lcmio/node.h"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/testing/process.h"
#include "lcdr/trajectory_t.hpp"

namespace lcdr {
namespace {

pose_estimate_t estimate(std::int64_t utime, double x = 0.0, double z = -0.4) {
  pose_estimate_t e{};
  e.utime = utime;
  e.sensor_utime = utime;
  e.position_m[0] = x;
  e.position_m[2] = z;
  e.health = pose_estimate_t::HEALTH_OK;
  e.excluded_winch = -1;
  e.num_winches = 6;
  e.residual_m.assign(6, 0.0);
  return e;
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
        std::vector<std::string>{testing::binary("lcdr-controller"), "--lcm-url", url_}, dir_.path() + "/ctl.log");
    // Wait for its first heartbeat: it is subscribed.
    for (int i = 0; i < 200 && rx_.beats.empty(); ++i) node_->handle(10);
    ASSERT_FALSE(rx_.beats.empty()) << proc_->log();
  }

  // Publishes and waits for the command answering `utime`.
  const cable_cmd_t* exchange(pose_estimate_t e) {
    node_->publish(channels::POSE_ESTIMATE, e);
    for (int i = 0; i < 200; ++i) {
      node_->handle(5);
      for (const auto& c : rx_.cmds) {
        if (c.sensor_utime == e.sensor_utime) return &c;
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
  EXPECT_NEAR(c->cable_tension_n[0], 20.0, 1e-9);
  EXPECT_NEAR(c->winch_tension_n[0], 40.0, 1e-9);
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
  EXPECT_NEAR(st.desired_position_m[0], -0.025, 1e-12);   // half way at tau = 0.5 s
  EXPECT_NEAR(st.tracking_error_m[0], -0.025, 1e-12);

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
  pose_estimate_t bad = estimate(1000);
  bad.position_m[1] = nan;
  node_->publish(channels::POSE_ESTIMATE, bad);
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
  // Still answering, still holding, nothing tracked.
  const cable_cmd_t* c = exchange(estimate(2000));
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->mode, cable_cmd_t::MODE_HOLD);
  drain(20);
  EXPECT_EQ(rx_.status.back().rejected_msgs, 3);
  EXPECT_EQ(rx_.status.back().trajectory_id, 0);
  for (const auto& cmd : rx_.cmds) EXPECT_NE(cmd.sensor_utime, 1000);   // the NaN estimate got no answer
}

TEST_F(ControllerProcess, StaleEstimatesOnTheSensorClockForceHold) {
  ASSERT_NE(exchange(estimate(0)), nullptr);
  // CABLE_STATE keeps coming, estimates stop: after rates.estimate_stale_ms (5 ms) of
  // sensor time the controller answers the samples itself with a latched HOLD.
  for (int k = 1; k <= 10; ++k) {
    cable_state_t s{};
    s.utime = k * 1000;
    s.num_winches = 0;
    node_->publish(channels::CABLE_STATE, s);
  }
  drain(100);
  bool answered_stale = false;
  for (const auto& c : rx_.cmds) answered_stale = answered_stale || c.sensor_utime == 10000;
  EXPECT_TRUE(answered_stale);
  ASSERT_FALSE(rx_.status.empty());
  EXPECT_EQ(rx_.status.back().mode, controller_status_t::MODE_HOLD);
  EXPECT_NE(rx_.status.back().mode_reason.find("stale"), std::string::npos) << rx_.status.back().mode_reason;
  EXPECT_GT(rx_.status.back().stale_estimates, 0);
  // CONTROL_MODE DISABLED -> zero tensions.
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

// An estimator that falls behind once (its estimates arrive after the samples they answer
// were already answered as stale) is fresh again as soon as it catches up: the next sample
// is answered from its estimate, and an explicit TRACK resumes tracking. (Before, the late
// estimates were dropped unread, every later sample was judged stale: HOLD for ever.)
TEST_F(ControllerProcess, AnEstimatorThatCatchesUpIsFreshAgain) {
  ASSERT_NE(exchange(estimate(0)), nullptr);
  for (int k = 1; k <= 10; ++k) {   // samples 1..10 ms, no estimate: stale from 6 ms on
    cable_state_t s{};
    s.utime = k * 1000;
    node_->publish(channels::CABLE_STATE, s);
  }
  drain(50);
  ASSERT_FALSE(rx_.status.empty());
  EXPECT_NE(rx_.status.back().mode_reason.find("stale"), std::string::npos) << rx_.status.back().mode_reason;
  for (int k = 1; k <= 10; ++k) {   // then the estimator catches up
    pose_estimate_t late = estimate(k * 1000);
    node_->publish(channels::POSE_ESTIMATE, late);
  }
  drain(30);
  const std::int32_t stale_before = rx_.status.back().stale_estimates;
  // Sample 11 and its estimate, in the order they come live.
  cable_state_t s{};
  s.utime = 11000;
  node_->publish(channels::CABLE_STATE, s);
  const cable_cmd_t* c = exchange(estimate(11000));
  ASSERT_NE(c, nullptr);
  drain(20);
  EXPECT_EQ(rx_.status.back().sensor_utime, 11000);
  EXPECT_EQ(rx_.status.back().stale_estimates, stale_before) << "sample 11 was judged stale again";
  // The operator's TRACK (the acknowledgement of the stale fault) is accepted and stays.
  control_mode_t m{};
  m.mode = control_mode_t::MODE_TRACK;
  m.reason = "test: resume";
  node_->publish(channels::CONTROL_MODE, m);
  drain(20);
  for (int k = 12; k <= 20; ++k) {
    cable_state_t st{};
    st.utime = k * 1000;
    node_->publish(channels::CABLE_STATE, st);
    ASSERT_NE(exchange(estimate(k * 1000)), nullptr);
  }
  drain(20);
  EXPECT_EQ(rx_.status.back().mode, controller_status_t::MODE_TRACK) << rx_.status.back().mode_reason;
  EXPECT_EQ(rx_.status.back().stale_estimates, stale_before);
}

}  // namespace
}  // namespace lcdr
