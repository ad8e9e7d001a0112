// Message-level tests of the lcdr-estimator process: the test plays the actuator layer
// on a private LCM port, publishes CABLE_STATE and reads POSE_ESTIMATE and HEARTBEAT.
// Every child process is stopped when the test ends, pass or fail.
#include <chrono>
#include <fstream>
#include <iterator>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/config/config.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

using testing::ChildProcess;
using testing::TempDir;

// LCM port slots of this file (10..19 belong to the estimator, tests/CMakeLists.txt).
enum Slot { kAnswers = 10, kBadMessages = 11, kIdealCables = 12 };

struct Recorder {
  std::vector<pose_estimate_t> estimates;
  std::vector<heartbeat_t> beats;
};

std::int64_t counter(const heartbeat_t& hb, const std::string& name) {
  for (int i = 0; i < hb.num_counters; ++i) {
    if (hb.counter_names[static_cast<std::size_t>(i)] == name) return hb.counter_values[static_cast<std::size_t>(i)];
  }
  return -1;
}

class EstimatorProcessTest : public ::testing::Test {
 protected:
  EstimatorProcessTest() : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)), model_(config_.robot) {}

  std::unique_ptr<lcmio::Node> listen(const std::string& url, Recorder& rec) {
    auto node = std::make_unique<lcmio::Node>("test", url);
    node->subscribe<pose_estimate_t>(channels::POSE_ESTIMATE, [&rec](const pose_estimate_t& m) { rec.estimates.push_back(m); });
    node->subscribe<heartbeat_t>(channels::HEARTBEAT, [&rec](const heartbeat_t& m) {
      if (m.name == "est_under_test") rec.beats.push_back(m);
    });
    return node;
  }

  std::unique_ptr<ChildProcess> start(const std::string& url, const std::string& log,
                                      const std::vector<std::string>& extra = {}) {
    std::vector<std::string> argv{testing::binary("lcdr-estimator"), "--lcm-url", url, "--name", "est_under_test"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<ChildProcess>(argv, dir_.path() + "/" + log);
  }

  // Handles traffic until `done()` or the timeout; false on timeout.
  template <class Done>
  bool pump(lcmio::Node& node, Done done, std::chrono::milliseconds timeout = std::chrono::milliseconds(10000)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!done()) {
      if (std::chrono::steady_clock::now() > deadline) return false;
      node.handle(20);
    }
    return true;
  }

  // Elastic encoders (the default config compensates stretch): the unstretched pay-out
  // under the static-hold tensions at p_OM (moment-balanced, so the tilt correction
  // predicts no tilt). With stretched = false, the geometric length (ideal cables).
  cable_state_t cableState(const Eigen::Vector3d& p_OM, std::int64_t utime, bool stretched = true) const {
    Eigen::VectorXd L;
    model_.winchLengths(p_OM, L);
    cable_state_t m{};
    m.utime = utime;
    m.source = cable_state_t::SOURCE_SIMULATOR;
    m.actuator_mode = cable_state_t::ACT_HOLD;
    m.num_winches = 6;
    m.length_m.assign(L.data(), L.data() + 6);
    m.speed_mps.assign(6, 0.0);
    tension::TensionSolver solver(9, config_.limits.t_min_n, config_.limits.t_max_n);
    Eigen::VectorXd t, tw;
    if (!solver.solve(model_.wrenchMatrix(p_OM), model_.requiredWrench(Eigen::Vector3d::Zero()), t).ok()) {
      ADD_FAILURE() << "no static tensions at " << p_OM.transpose();
      t = Eigen::VectorXd::Constant(9, 20.0);
    }
    model_.winchTensions(t, tw);
    m.tension_n.assign(tw.data(), tw.data() + 6);   // compensate_stretch is on: lengths stretch by T L / EA
    for (int w = 0; w < 6 && stretched; ++w) {
      const double cables = static_cast<double>(model_.winchCables()[static_cast<std::size_t>(w)].size());
      m.length_m[static_cast<std::size_t>(w)] /= 1.0 + tw[w] / (cables * config_.robot.cable_axial_stiffness_n);
    }
    m.setpoint_tension_n.assign(6, 0.0);
    m.fault.assign(6, 0);
    m.drive_state.assign(6, cable_state_t::DRIVE_NONE);
    return m;
  }

  config::LcdrConfig config_;
  model::RobotModel model_;
  TempDir dir_;
};

TEST_F(EstimatorProcessTest, AnswersEveryCableStateWithItsSensorTime) {
  const std::string url = testing::privateLcmUrl(kAnswers);
  Recorder rec;
  auto node = listen(url, rec);
  // Elastic readings of a translating platform with the tilt correction off: the
  // correction would rightly read the unequal pair tensions off the centre as a tilt
  // these synthetic lengths do not have (it is tested against the simulator in the
  // library tests).
  const std::string cfg = dir_.path() + "/no_tilt.yaml";
  {
    std::ifstream in(LCDR_DEFAULT_CONFIG);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string key = "compensate_tilt: true";
    ASSERT_NE(text.find(key), std::string::npos);
    text.replace(text.find(key), key.size(), "compensate_tilt: false");
    std::ofstream(cfg) << text;
  }
  auto est = start(url, "estimator.log", {"--config", cfg});
  ASSERT_TRUE(pump(*node, [&] { return !rec.beats.empty(); })) << "no HEARTBEAT; log:\n" << est->log();
  EXPECT_EQ(rec.beats.front().state, heartbeat_t::STATE_STARTING);

  constexpr int kSamples = 20;
  std::vector<Eigen::Vector3d> truth;
  for (int k = 0; k < kSamples; ++k) {
    truth.emplace_back(0.0005 * k, -0.0002 * k, -0.4);
    cable_state_t m = cableState(truth.back(), 5000 + 1000 * k);
    node->publish(channels::CABLE_STATE, m);
    // One at a time, as the lockstep simulator does.
    ASSERT_TRUE(pump(*node, [&] { return static_cast<int>(rec.estimates.size()) > k; })) << est->log();
  }
  ASSERT_EQ(rec.estimates.size(), static_cast<std::size_t>(kSamples));
  for (int k = 0; k < kSamples; ++k) {
    const pose_estimate_t& e = rec.estimates[static_cast<std::size_t>(k)];
    EXPECT_EQ(e.sensor_utime, 5000 + 1000 * k);
    EXPECT_EQ(e.utime, e.sensor_utime);
    EXPECT_EQ(e.seq, k);
    EXPECT_EQ(e.health, pose_estimate_t::HEALTH_OK);
    EXPECT_EQ(e.num_winches, 6);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(e.position_m[i], truth[static_cast<std::size_t>(k)][i], 1e-9);
  }
  // The filter saw the motion: 0.5 mm/ms = 0.5 m/s along x.
  EXPECT_NEAR(rec.estimates.back().velocity_mps[0], 0.5, 0.05);
  ASSERT_TRUE(pump(*node, [&] { return counter(rec.beats.back(), "estimates") == kSamples; })) << est->log();
  EXPECT_EQ(rec.beats.back().state, heartbeat_t::STATE_RUNNING);
  // HEARTBEAT is on the wall clock (lcmio::NodeLoop), not the sensor clock of the samples.
  EXPECT_GT(rec.beats.back().utime, lcmio::wallUtime() - 600'000'000);   // within the test's ten minutes
  EXPECT_LE(rec.beats.back().utime, lcmio::wallUtime());
  EXPECT_EQ(est->stop(), 0) << est->log();
}

TEST_F(EstimatorProcessTest, BadReadingsExcludeTheirWinchMalformedSamplesAreRejected) {
  const std::string url = testing::privateLcmUrl(kBadMessages);
  Recorder rec;
  auto node = listen(url, rec);
  auto est = start(url, "estimator_bad.log");
  ASSERT_TRUE(pump(*node, [&] { return !rec.beats.empty(); })) << "no HEARTBEAT; log:\n" << est->log();

  const cable_state_t good = cableState(Eigen::Vector3d(0.01, 0.02, -0.45), 1000);
  cable_state_t nan_length = good;
  nan_length.utime = 2000;
  nan_length.length_m[2] = std::numeric_limits<double>::quiet_NaN();
  cable_state_t wrong_size = good;
  wrong_size.utime = 3000;
  wrong_size.num_winches = 5;
  wrong_size.length_m.resize(5);
  wrong_size.speed_mps.resize(5);
  wrong_size.tension_n.resize(5);
  wrong_size.fault.resize(5);
  wrong_size.drive_state.resize(5);
  cable_state_t inf_tension = good;
  inf_tension.utime = 4000;
  inf_tension.tension_n[0] = std::numeric_limits<double>::infinity();
  cable_state_t first = good;
  node->publish(channels::CABLE_STATE, first);
  node->publish(channels::CABLE_STATE, nan_length);
  node->publish(channels::CABLE_STATE, wrong_size);
  node->publish(channels::CABLE_STATE, inf_tension);
  // Garbage bytes too (decode error, counted by the node).
  const std::uint8_t garbage[7] = {1, 2, 3, 4, 5, 6, 7};
  node->lcm().publish(channels::CABLE_STATE, garbage, sizeof garbage);
  cable_state_t after = good;
  after.utime = 5000;
  node->publish(channels::CABLE_STATE, after);

  // One policy for a bad reading: its winch is excluded (DEGRADED), the sample answered; only
  // the malformed sample is rejected.
  ASSERT_TRUE(pump(*node, [&] { return rec.estimates.size() >= 4; })) << est->log();
  ASSERT_TRUE(pump(*node, [&] {
    return counter(rec.beats.back(), "rejected_msgs") == 1 && counter(rec.beats.back(), "estimates") == 4;
  })) << "rejected_msgs " << counter(rec.beats.back(), "rejected_msgs") << "; log:\n" << est->log();
  ASSERT_EQ(rec.estimates.size(), 4u);
  EXPECT_EQ(rec.estimates[0].sensor_utime, 1000);
  EXPECT_EQ(rec.estimates[1].sensor_utime, 2000);
  EXPECT_EQ(rec.estimates[1].health, pose_estimate_t::HEALTH_DEGRADED);
  EXPECT_EQ(rec.estimates[1].excluded_winch, 2);
  EXPECT_EQ(rec.estimates[2].sensor_utime, 4000);
  EXPECT_EQ(rec.estimates[2].excluded_winch, 0);
  EXPECT_EQ(rec.estimates[3].sensor_utime, 5000);
  EXPECT_EQ(counter(rec.beats.back(), "bad_readings"), 2);
  EXPECT_EQ(counter(rec.beats.back(), "decode_errors"), 1);
  EXPECT_FALSE(rec.beats.back().last_error.empty());
  EXPECT_TRUE(est->running());
  EXPECT_EQ(est->stop(), 0) << est->log();
}

TEST_F(EstimatorProcessTest, IdealCablesOptionTurnsStretchCompensationOff) {
  // --cable-model ideal (as deploy/sim.yaml passes with the ideal simulator): the
  // encoders read the geometric length although the winches carry tension.
  const std::string url = testing::privateLcmUrl(kIdealCables);
  Recorder rec;
  auto node = listen(url, rec);
  auto est = start(url, "estimator_ideal.log", {"--cable-model", "ideal"});
  ASSERT_TRUE(pump(*node, [&] { return !rec.beats.empty(); })) << "no HEARTBEAT; log:\n" << est->log();
  const Eigen::Vector3d p(-0.05, 0.04, -0.5);
  cable_state_t m = cableState(p, 1000, false);
  node->publish(channels::CABLE_STATE, m);
  ASSERT_TRUE(pump(*node, [&] { return !rec.estimates.empty(); })) << est->log();
  EXPECT_EQ(rec.estimates[0].health, pose_estimate_t::HEALTH_OK);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(rec.estimates[0].position_m[i], p[i], 1e-9);
  EXPECT_NE(est->log().find("stretch compensation off"), std::string::npos) << est->log();
  EXPECT_EQ(est->stop(), 0) << est->log();
}

TEST_F(EstimatorProcessTest, BadArgumentsAndConfigExitWith2) {
  std::string out;
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-estimator"), "--config", "/nonexistent/lcdr.yaml"}, &out), 2);
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-estimator"), "--no-such-option"}, &out), 2);
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-estimator"), "--name", ""}, &out), 2);
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-estimator"), "--cable-model", "rubber"}, &out), 2);
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-estimator"), "--help"}, &out), 0);
  EXPECT_NE(out.find("--lcm-url"), std::string::npos);
}

}  // namespace
}  // namespace lcdr
