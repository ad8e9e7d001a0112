// EstimatorNode in-process on "memq://" (LCM's in-process queue): CABLE_STATE in,
// POSE_ESTIMATE out, validation, counters and heartbeat state. The process itself is
// tested in estimator_process_test.cpp.
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/config/config.h"
#include "lcdr/estimation/estimator_node.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/pose_estimate_t.hpp"

namespace lcdr::estimation {
namespace {

cable_state_t cableState(const model::RobotModel& model, const Eigen::Vector3d& p_OM, std::int64_t utime) {
  Eigen::VectorXd L;
  model.winchLengths(p_OM, L);
  cable_state_t m{};
  m.utime = utime;
  m.source = cable_state_t::SOURCE_SIMULATOR;
  m.num_winches = static_cast<std::int16_t>(L.size());
  m.length_m.assign(L.data(), L.data() + L.size());
  m.speed_mps.assign(L.size(), 0.0);
  m.tension_n.assign(L.size(), 0.0);
  m.setpoint_tension_n.assign(L.size(), 0.0);
  m.fault.assign(L.size(), 0);
  m.drive_state.assign(L.size(), cable_state_t::DRIVE_NONE);
  return m;
}

class EstimatorNodeTest : public ::testing::Test {
 protected:
  EstimatorNodeTest()
      : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)), model_(config_.robot), node_("estimator", "memq://"),
        estimator_(config_, node_) {
    node_.subscribe<pose_estimate_t>(channels::POSE_ESTIMATE, [this](const pose_estimate_t& m) { estimates_.push_back(m); });
  }
  void send(cable_state_t m) {
    node_.publish(channels::CABLE_STATE, m);
    while (node_.handle(10) > 0) {
    }
  }

  config::LcdrConfig config_;
  model::RobotModel model_;
  lcmio::Node node_;
  EstimatorNode estimator_;
  std::vector<pose_estimate_t> estimates_;
};

TEST_F(EstimatorNodeTest, AnswersEverySampleWithItsSensorTime) {
  EXPECT_EQ(node_.state(), heartbeat_t::STATE_STARTING);
  for (int k = 0; k < 5; ++k) send(cableState(model_, Eigen::Vector3d(0.001 * k, 0.0, -0.4), 1000 + 1000 * k));
  ASSERT_EQ(estimates_.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    const pose_estimate_t& e = estimates_[static_cast<std::size_t>(k)];
    EXPECT_EQ(e.sensor_utime, 1000 + 1000 * k);
    EXPECT_EQ(e.utime, e.sensor_utime);
    EXPECT_EQ(e.seq, k);
    EXPECT_EQ(e.health, pose_estimate_t::HEALTH_OK);
    EXPECT_EQ(e.excluded_winch, -1);
    EXPECT_NEAR(e.position_m[0], 0.001 * k, 1e-9);
    EXPECT_NEAR(e.position_m[2], -0.4, 1e-9);
    EXPECT_EQ(e.num_winches, 6);
    EXPECT_EQ(e.residual_m.size(), 6u);
    EXPECT_GT(e.covariance_m2[0][0], 0.0);
    EXPECT_EQ(e.covariance_m2[0][1], e.covariance_m2[1][0]);
    EXPECT_GE(e.solve_time_us, 0.0);
    // The identification runs (the default config): a scale near the model's, no offset yet
    // from five samples of the model's own lengths.
    EXPECT_GT(e.compliance_scale, 0.9);
    EXPECT_LT(e.compliance_scale, 1.1);
    EXPECT_LT(std::hypot(e.com_offset_m[0], e.com_offset_m[1]), 1e-3);
  }
  EXPECT_EQ(node_.counters().value("estimates"), 5);
  EXPECT_EQ(node_.state(), heartbeat_t::STATE_RUNNING);
}

// Without identification the published scale says so: 0, and no offset.
TEST(EstimatorNode, PublishesNoIdentificationWhenItIsOff) {
  config::LcdrConfig c = config::loadConfig(LCDR_DEFAULT_CONFIG);
  c.estimator.identify_compliance = false;
  const model::RobotModel model(c.robot);
  lcmio::Node node("estimator", "memq://");
  EstimatorNode estimator(c, node);
  std::vector<pose_estimate_t> got;
  node.subscribe<pose_estimate_t>(channels::POSE_ESTIMATE, [&](const pose_estimate_t& m) { got.push_back(m); });
  cable_state_t sample = cableState(model, Eigen::Vector3d(0.0, 0.0, -0.4), 1000);
  node.publish(channels::CABLE_STATE, sample);
  while (node.handle(10) > 0) {
  }
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].compliance_scale, 0.0);
  EXPECT_EQ(got[0].com_offset_m[0], 0.0);
  EXPECT_EQ(got[0].com_offset_m[1], 0.0);
}

TEST_F(EstimatorNodeTest, MalformedSamplesAreRejectedCountedAndUnanswered) {
  cable_state_t m = cableState(model_, Eigen::Vector3d(0, 0, -0.4), 1000);
  cable_state_t bad = m;
  bad.num_winches = 5;
  bad.length_m.resize(5);
  bad.speed_mps.resize(5);
  bad.tension_n.resize(5);
  bad.fault.resize(5);
  bad.drive_state.resize(5);
  send(bad);
  EXPECT_NE(node_.lastError().find("num_winches"), std::string::npos) << node_.lastError();
  bad = m;
  bad.drive_state[2] = 99;
  send(bad);
  EXPECT_TRUE(estimates_.empty());
  EXPECT_EQ(node_.counters().value("rejected_msgs"), 2);
  send(m);   // still alive
  ASSERT_EQ(estimates_.size(), 1u);
  EXPECT_EQ(estimates_[0].sensor_utime, 1000);
  // A sample far from the sensor clock is not adopted as the clock.
  cable_state_t future = cableState(model_, Eigen::Vector3d(0, 0, -0.4), 1'500'000'000'000'000'000);
  send(future);
  EXPECT_EQ(estimates_.size(), 1u);
  EXPECT_EQ(node_.counters().value("rejected_msgs"), 3);
  cable_state_t next = cableState(model_, Eigen::Vector3d(0, 0, -0.4), 2000);
  send(next);
  ASSERT_EQ(estimates_.size(), 2u);
  EXPECT_EQ(estimates_[1].sensor_utime, 2000);
}

// One policy for a bad reading, whatever is wrong with it: that winch is excluded and the
// estimate is DEGRADED; the sample is never dropped.
TEST_F(EstimatorNodeTest, ABadReadingExcludesItsWinch) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::int64_t utime = 1000;
  const auto variants = {0, 1, 2, 3};
  for (int variant : variants) {
    cable_state_t m = cableState(model_, Eigen::Vector3d(0.01, 0.0, -0.4), utime);
    switch (variant) {
      case 0: m.length_m[3] = nan; break;
      case 1: m.length_m[3] = 0.0; break;
      case 2: m.tension_n[3] = -1.0; break;
      case 3: m.speed_mps[3] = std::numeric_limits<double>::infinity(); break;
    }
    send(m);
    ASSERT_EQ(estimates_.size(), static_cast<std::size_t>(variant + 1)) << "variant " << variant;
    EXPECT_EQ(estimates_.back().health, pose_estimate_t::HEALTH_DEGRADED) << "variant " << variant;
    EXPECT_EQ(estimates_.back().excluded_winch, 3) << "variant " << variant;
    EXPECT_NEAR(estimates_.back().position_m[0], 0.01, 1e-9);
    EXPECT_NE(node_.lastError().find("winch 4"), std::string::npos) << node_.lastError();
    utime += 1000;
  }
  EXPECT_EQ(node_.counters().value("bad_readings"), 4);
  EXPECT_EQ(node_.counters().value("rejected_msgs"), 0);
}

// A setpoint no actuator layer can have applied is reported and counted, and only keeps the
// setpoints from the velocity filter: no winch is excluded, the sample is estimated.
TEST_F(EstimatorNodeTest, AnImplausibleSetpointIsReportedNotExcluded) {
  cable_state_t m = cableState(model_, Eigen::Vector3d(0.01, 0.0, -0.4), 1000);
  m.setpoint_tension_n.assign(6, 40.0);
  m.setpoint_tension_n[2] = std::numeric_limits<double>::quiet_NaN();
  send(m);
  ASSERT_EQ(estimates_.size(), 1u);
  EXPECT_EQ(estimates_[0].health, pose_estimate_t::HEALTH_OK);
  EXPECT_EQ(estimates_[0].excluded_winch, -1);
  EXPECT_NEAR(estimates_[0].position_m[0], 0.01, 1e-9);
  EXPECT_EQ(node_.counters().value("bad_readings"), 1);
  EXPECT_EQ(node_.counters().value("rejected_msgs"), 0);
  EXPECT_NE(node_.lastError().find("winch 3: setpoint_tension_n = nan"), std::string::npos) << node_.lastError();
}

TEST_F(EstimatorNodeTest, EncoderFaultBitExcludesThatWinch) {
  cable_state_t m = cableState(model_, Eigen::Vector3d(0.02, 0.01, -0.5), 1000);
  m.fault[4] = cable_state_t::FAULT_ENCODER | cable_state_t::FAULT_DRIVE;
  m.length_m[4] += 0.01;   // and its reading is garbage
  send(m);
  ASSERT_EQ(estimates_.size(), 1u);
  EXPECT_EQ(estimates_[0].health, pose_estimate_t::HEALTH_DEGRADED);
  EXPECT_EQ(estimates_[0].excluded_winch, 4);
  EXPECT_NEAR(estimates_[0].position_m[0], 0.02, 1e-9);
  EXPECT_EQ(node_.counters().value("degraded"), 1);
  EXPECT_EQ(node_.state(), heartbeat_t::STATE_DEGRADED);
  // Two encoder faults: LOST, heartbeat FAULT.
  m.utime = 2000;
  m.fault[1] = cable_state_t::FAULT_ENCODER;
  send(m);
  ASSERT_EQ(estimates_.size(), 2u);
  EXPECT_EQ(estimates_[1].health, pose_estimate_t::HEALTH_LOST);
  EXPECT_EQ(node_.counters().value("lost"), 1);
  EXPECT_EQ(node_.state(), heartbeat_t::STATE_FAULT);
  EXPECT_NEAR(estimates_[1].position_m[0], 0.02, 1e-9);   // the last good one
}

}  // namespace
}  // namespace lcdr::estimation
