// Tests of PathChecker: the box, the motion limits and the tension band, and its sampling.
#include "lcdr/planning/path_check.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "lcdr/tension/cable_bounds.h"
#include "lcdr/trajectory/circle.h"
#include "test_helpers.h"

namespace lcdr::planning {
namespace {

using test::contains;
using test::home;
using trajectory::PiecewisePolynomial;

PiecewisePolynomial hold(const Eigen::Vector3d& p, double duration_s) {
  trajectory::Segment seg;
  seg.duration_s = duration_s;
  for (int j = 0; j < 3; ++j) seg.coeffs[j][0] = p[j];
  return PiecewisePolynomial({seg});
}

PiecewisePolynomial quintic(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double T) {
  return PiecewisePolynomial::fromQuintic(trajectory::PointToPoint(a, b, T));
}

class PathCheckTest : public ::testing::Test {
 protected:
  PathCheckTest() : config_(test::defaultConfig()), checker_(config_) {}
  MotionLimits limits() const { return {config_.limits.max_speed_mps, config_.limits.max_accel_mps2}; }
  config::LcdrConfig config_;
  PathChecker checker_;
};

TEST_F(PathCheckTest, TheBandIsTheTensionLimitsLessTheMargin) {
  EXPECT_DOUBLE_EQ(checker_.tensionLow_n(), 21.0);
  EXPECT_DOUBLE_EQ(checker_.tensionHigh_n(), 1999.0);
  config::LcdrConfig bad = config_;
  bad.limits.tension_margin_n = 1000.0;
  EXPECT_THROW(PathChecker{bad}, config::ConfigError);
  bad = config_;
  bad.planner.check_step_s = 0.0;
  EXPECT_THROW(PathChecker{bad}, config::ConfigError);
}

TEST_F(PathCheckTest, AFeasiblePathPassesAndEverySampleIsChecked) {
  const PiecewisePolynomial path = quintic(home(), Eigen::Vector3d(-0.1, 0.05, -0.5), 1.001);
  const PathCheckResult r = checker_.check(path, limits());
  EXPECT_TRUE(r.ok()) << r.reason;
  EXPECT_EQ(r.reason, "");
  EXPECT_EQ(r.samples, 502);   // 0, 2 ms, ..., 1.000 s, and the end 1.001 s
}

TEST_F(PathCheckTest, TheBoxIsCheckedWithTheAxisNamed) {
  EXPECT_EQ(checker_.boxViolation(home()), "");
  EXPECT_EQ(checker_.boxViolation(Eigen::Vector3d(0, 0, -0.9)), "z in [-0.8, -0.15] m");
  EXPECT_EQ(checker_.boxViolation(Eigen::Vector3d(0.3, -0.3, -0.8)), "");   // faces belong to the box
  EXPECT_EQ(checker_.boxDescription(), "x in [-0.3, 0.3] m, y in [-0.3, 0.3] m, z in [-0.8, -0.15] m");
  const PathCheckResult r = checker_.check(quintic(home(), Eigen::Vector3d(0, 0, -0.9), 2.0), limits());
  EXPECT_EQ(r.problem, PathProblem::kOutsideBox);
  EXPECT_TRUE(contains(r.reason, "the path leaves the workspace box")) << r.reason;
  EXPECT_LT(r.p_OM.z(), -0.8);
  EXPECT_GT(r.t_s, 0.0);
}

TEST_F(PathCheckTest, SpeedAndAccelerationAboveTheLimitsAreFound) {
  // 0.2 m in 0.2 s: peak speed 15/8 m/s; in 0.3 s: 1.25 m/s and 12.8 m/s^2.
  const PathCheckResult fast = checker_.check(quintic(home(), Eigen::Vector3d(0, 0.2, -0.4), 0.3),
                                              {10.0, config_.limits.max_accel_mps2});
  EXPECT_EQ(fast.problem, PathProblem::kAccelTooHigh) << fast.reason;
  EXPECT_TRUE(contains(fast.reason, "m/s^2 is above the limit 10 m/s^2")) << fast.reason;
  const PathCheckResult faster =
      checker_.check(quintic(home(), Eigen::Vector3d(0, 0.2, -0.4), 0.3), {1.0, 100.0});
  EXPECT_EQ(faster.problem, PathProblem::kTooFast) << faster.reason;
  EXPECT_TRUE(contains(faster.reason, "m/s is above the limit 1 m/s")) << faster.reason;
}

TEST_F(PathCheckTest, AStaticallyInfeasiblePointFailsAtTheFirstSample) {
  const PathCheckResult r = checker_.check(hold(Eigen::Vector3d(0.25, 0, -0.4), 0.5), limits());
  EXPECT_EQ(r.problem, PathProblem::kTensionInfeasible);
  EXPECT_EQ(r.t_s, 0.0);
  EXPECT_EQ(r.reason,
            "at t = 0.000 s the path needs tensions outside [21, 1999] N (infeasible at p = (0.25, 0, -0.4) m, "
            "a = (0, 0, 0) m/s^2)");
}

TEST_F(PathCheckTest, WarmStartingGivesTheSameVerdictAsColdSolvesAtEverySample) {
  // Moves across the feasible triangle's edge at several speeds: the first failing sample found
  // with the warm-started solver is the first found by independent cold solves.
  const model::RobotModel& model = checker_.model();
  tension::TensionSolver cold(9, 21.0, 1999.0);
  cold.setWarmStartEnabled(false);
  tension::CableBounds bounds(9, model.winchCables(), 21.0, 1999.0, model.massKg() * model.gravity(),
                              config_.robot.com_uncertainty_m);
  Eigen::VectorXd t;
  for (const double T : {0.3, 0.6, 1.5}) {
    const PiecewisePolynomial path = quintic(Eigen::Vector3d(-0.2, -0.1, -0.45), Eigen::Vector3d(0.25, 0.1, -0.35), T);
    const PathCheckResult r = checker_.check(path, {100.0, 100.0});
    double first_bad = -1.0;
    const double h = config_.planner.check_step_s;
    for (int k = 0; k * h <= T; ++k) {
      const trajectory::Sample s = path.evaluate(k * h);
      const model::Matrix6Xd W = model.wrenchMatrix(s.p_OM);
      bounds.apply(W, cold);
      if (!cold.solve(W, model.requiredWrench(s.a_OM), t).ok()) {
        first_bad = k * h;
        break;
      }
    }
    ASSERT_GE(first_bad, 0.0);
    EXPECT_EQ(r.problem, PathProblem::kTensionInfeasible);
    EXPECT_NEAR(r.t_s, first_bad, 1e-12) << T;
  }
}

TEST_F(PathCheckTest, NonFinitePathsAreReportedNotSolved) {
  const PathCheckResult r = checker_.check(hold(Eigen::Vector3d(std::nan(""), 0, -0.4), 0.1), limits());
  EXPECT_EQ(r.problem, PathProblem::kNonFinite);
}

}  // namespace
}  // namespace lcdr::planning
