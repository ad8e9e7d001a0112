// The controller's 1 kHz path must allocate nothing after start-up: Controller::step (tracking,
// and an unusable estimate), and ControllerNode's answer to a sample from its estimate. The
// answer from its own estimate (the ride-through when the estimate is late or LOST) runs the
// estimator's algorithm, whose Ceres solve allocates as it does in the estimator process
// (estimation/estimator.h, "Memory"): its count is printed, and the rest of that path (the
// degraded CONTROLLER_STATUS text, the publications) is covered by the same count staying at
// the solve's. The own estimator's feed after an answer (catchUp) is off the answer path.
// Transitions (entering the ride-through, a fault stop, a new trajectory) may allocate; they
// are done before the count starts. This binary links lcdr::test_allocations (a counting global
// operator new). The time per step is printed, not asserted.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/channels.h"
#include "lcdr/control/controller.h"
#include "lcdr/control/controller_node.h"
#include "lcdr/estimation/estimator.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/testing/allocation_counter.h"
#include "lcdr/testing/messages.h"
#include "lcdr/trajectory/circle.h"
#include "lcdr/trajectory/piecewise_polynomial.h"

namespace lcdr::control {
namespace {

TEST(ControllerStepRealTime, AllocatesNothingTrackingTheCircle) {
  const config::LcdrConfig config = config::loadConfig(LCDR_DEFAULT_CONFIG);
  const trajectory::CircleTrajectory circle = trajectory::paperCircle();
  const trajectory::PiecewisePolynomial traj = trajectory::PiecewisePolynomial::hermiteFit(
      [&](double t) { return circle.evaluate(t); }, circle.duration_s(), 0.01);
  // Estimates 0.2 mm off the path (the PID acts), every 50th one unusable.
  constexpr int kSteps = 4000;
  std::vector<Estimate> estimates(kSteps);
  for (int k = 0; k < kSteps; ++k) {
    const trajectory::Sample s = traj.evaluate(k * 1e-3);
    estimates[k].sensor_utime = k * 1000;
    estimates[k].p_OM = s.p_OM + Eigen::Vector3d(2e-4, -1e-4, 1e-4);
    estimates[k].v_OM = s.v_OM;
    estimates[k].healthy = k % 50 != 49;
  }
  Controller controller(config);
  ASSERT_EQ(controller.setTrajectory(traj, 0, 1), "");
  controller.step(estimates[0]);   // start-up: the output's vectors get their sizes
  int tracked = 0, unusable = 0;
  const std::int64_t before = testing::allocations();
  const auto start = std::chrono::steady_clock::now();
  for (int k = 1; k < kSteps; ++k) {
    const Output& out = controller.step(estimates[k]);
    tracked += out.mode == Mode::kTrack && out.solve_status != SolveStatus::kInfeasible;
    unusable += !estimates[k].healthy;
  }
  const auto stop = std::chrono::steady_clock::now();
  EXPECT_EQ(testing::allocations() - before, 0) << "Controller::step allocated";
  std::printf("Controller::step: %.2f us per step (%d steps)\n",
              std::chrono::duration<double, std::micro>(stop - start).count() / (kSteps - 1), kSteps - 1);
  EXPECT_EQ(tracked, kSteps - 1);   // it really tracked, through the unusable estimates too
  EXPECT_GT(unusable, 0);
  EXPECT_TRUE(testing::counterWorks());
}

class ControllerNodeRealTime : public ::testing::Test {
 protected:
  ControllerNodeRealTime() : config_(quietConfig()), model_(config_.robot), node_("controller", "memq://"),
                             controller_(config_, node_) {}

  // HEARTBEAT (10 Hz, not the 1 kHz path; it reads /proc) is kept out of the count: its period
  // is made far longer than the test, after the one published in SetUp.
  // The samples are geometric lengths: ideal cables (--cable-model ideal).
  static config::LcdrConfig quietConfig() {
    config::LcdrConfig c = config::loadConfig(LCDR_DEFAULT_CONFIG);
    c.rates.heartbeat_rate_hz = 1e-3;
    config::applyCableModel(c, config::CableModel::kIdeal);
    return c;
  }

  // Built before the count (the test's own allocations).
  cable_state_t sample(std::int64_t utime, const Eigen::Vector3d& p_OM) {
    cable_state_t s = testing::cableStateAt(model_, utime, p_OM);
    s.seq = seq_++;
    return s;
  }
  pose_estimate_t estimate(std::int64_t utime, const Eigen::Vector3d& p_OM, std::int8_t health) {
    return testing::poseEstimateAt(utime, p_OM, health);
  }
  void drain() {
    while (node_.handle(0) > 0) {
    }
  }

  const Eigen::Vector3d home_{0.0, 0.0, -0.4};
  std::int64_t seq_ = 0;
  config::LcdrConfig config_;
  model::RobotModel model_;
  lcmio::Node node_;
  ControllerNode controller_;
};

TEST_F(ControllerNodeRealTime, AllocatesNothingOnItsEstimateAndOnlyTheSolveOnItsOwn) {
  // Inputs first: samples with a slow drift (the kinematics change), estimates in time, then
  // LOST ones (the ride-through), fewer than control.fallback_max_s of them (no fault stop).
  constexpr int kEstimated = 3000;
  const int own = std::min(1500, static_cast<int>(config_.control.fallback_max_s * 1000.0) - 100);
  ASSERT_GT(own, 100);
  const int total = 20 + kEstimated + 20 + own;
  std::vector<cable_state_t> samples;
  std::vector<pose_estimate_t> estimates;
  samples.reserve(static_cast<std::size_t>(total));
  estimates.reserve(static_cast<std::size_t>(total));
  for (int k = 0; k < total; ++k) {
    const Eigen::Vector3d p = home_ + Eigen::Vector3d(1e-6 * k, -0.5e-6 * k, 0.0);
    samples.push_back(sample(k * 1000, p));
    estimates.push_back(estimate(k * 1000, p, k < 20 + kEstimated ? pose_estimate_t::HEALTH_OK
                                                                  : pose_estimate_t::HEALTH_LOST));
  }
  node_.publishHeartbeat();
  // Start-up: messages and buffers get their sizes.
  int k = 0;
  for (; k < 20; ++k) {
    controller_.onCableState(samples[k]);
    controller_.onEstimate(estimates[k]);
    drain();
    controller_.catchUp();
  }
  // Counts the answer path only: CABLE_STATE and POSE_ESTIMATE handled, the command and status
  // published; the own estimator's feed (catchUp) runs outside the count, as run() does it.
  const auto measure = [&](int count, const char* what) {
    std::int64_t counted = 0;
    double us = 0.0;
    for (int i = 0; i < count; ++i, ++k) {
      const std::int64_t before = testing::allocations();
      const auto start = std::chrono::steady_clock::now();
      controller_.onCableState(samples[k]);
      controller_.onEstimate(estimates[k]);
      drain();
      us += std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
      counted += testing::allocations() - before;
      controller_.catchUp();
    }
    std::printf("ControllerNode, %s: %.2f us per sample, %.1f allocations per sample (%d samples)\n", what, us / count,
                static_cast<double>(counted) / count, count);
    return counted;
  };
  EXPECT_EQ(measure(kEstimated, "on its estimate"), 0) << "answering from the estimate allocated";
  EXPECT_EQ(controller_.fallbackSteps(), 0);
  // The first LOST estimate: the ride-through starts (a transition; it may allocate).
  for (int i = 0; i < 20; ++i, ++k) {
    controller_.onCableState(samples[k]);
    controller_.onEstimate(estimates[k]);
    drain();
    controller_.catchUp();
  }
  ASSERT_GT(controller_.fallbackSteps(), 0);
  const std::int64_t fallback_before = controller_.fallbackSteps();
  // The ride-through's allocations are the own estimator's Ceres solve: as many per sample as
  // the same estimator allocates alone on the same samples.
  const std::int64_t on_own = measure(own, "on its own estimate");
  estimation::Estimator alone(config_);
  for (int i = 0; i < k - own; ++i) alone.update(samples[i].utime, Eigen::Map<const Eigen::VectorXd>(samples[i].length_m.data(), 6),
                                               Eigen::Map<const Eigen::VectorXd>(samples[i].tension_n.data(), 6));
  const std::int64_t before = testing::allocations();
  for (int i = k - own; i < k; ++i) alone.update(samples[i].utime, Eigen::Map<const Eigen::VectorXd>(samples[i].length_m.data(), 6),
                                               Eigen::Map<const Eigen::VectorXd>(samples[i].tension_n.data(), 6));
  const std::int64_t solve_only = testing::allocations() - before;
  std::printf("the estimator alone on the same samples: %.1f allocations per sample\n", static_cast<double>(solve_only) / own);
  EXPECT_LE(on_own, solve_only + own / 100) << "the ride-through allocates beyond the estimator's solve";
  // Every sample of it was answered from the kinematics, and the loop never stopped.
  EXPECT_EQ(controller_.fallbackSteps() - fallback_before, own);
  EXPECT_FALSE(controller_.controller().faultLatched());
  EXPECT_EQ(controller_.controller().output().feedback, Feedback::kKinematics);
  EXPECT_TRUE(testing::counterWorks());
}

}  // namespace
}  // namespace lcdr::control
