// Tests of Planner: each mission kind, the limits and the safety checks, the current reference,
// the clock, the busy rule and STOP.
#include "lcdr/planning/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/model/robot_model.h"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/trajectory/circle.h"
#include "test_helpers.h"

namespace lcdr::planning {
namespace {

using test::atRest;
using test::circle;
using test::contains;
using test::home;
using test::maxDiff;
using test::moveTo;
using test::stop;
using trajectory::PiecewisePolynomial;
using trajectory::Sample;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kT0_us = 10000000;   // the sensor clock when the tests start [us]

class PlannerTest : public ::testing::Test {
 protected:
  PlannerTest() : config_(test::defaultConfig()), planner_(config_) {}

  void at(std::int64_t utime, const Eigen::Vector3d& p = home()) { planner_.observe(utime, p, true); }

  // Max |v| and |a| of `path` on a fine grid (1e-4 of its duration).
  static std::pair<double, double> peaks(const PiecewisePolynomial& path) {
    double v = 0.0, a = 0.0;
    const int n = 10000;
    for (int i = 0; i <= n; ++i) {
      const Sample s = path.evaluate(path.duration_s() * i / n);
      v = std::max(v, s.v_OM.norm());
      a = std::max(a, s.a_OM.norm());
    }
    return {v, a};
  }

  config::LcdrConfig config_;
  Planner planner_;
};

// ---------------------------------------------------------------- CIRCLE

TEST_F(PlannerTest, PaperCircleIsAcceptedAndIsTheExactCircle) {
  at(kT0_us);
  const Plan plan = planner_.handle(circle(1));   // all zeros: the paper's circle
  ASSERT_TRUE(plan.accepted) << plan.reason;
  ASSERT_NE(planner_.active(), nullptr);
  const ActiveTrajectory& a = *planner_.active();
  EXPECT_EQ(a.start_utime, kT0_us + kStartLead_us);
  EXPECT_EQ(a.request_id, 1);
  EXPECT_EQ(a.path.validate(), "");
  EXPECT_DOUBLE_EQ(a.path.duration_s(), 5.0);
  EXPECT_EQ(a.path.numSegments(), 500u);   // planner.segment_s = 10 ms
  // Hermite interpolation error ~1e-15 m (piecewise_polynomial.h); 1e-9 m is the requirement,
  // and v, a are held to 1e-7 (they are derivatives of the fit: h^-1, h^-2 larger error).
  const trajectory::CircleTrajectory exact = trajectory::paperCircle();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> t_dist(0.0, 5.0);
  double worst_p = 0.0, worst_va = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const double t = t_dist(rng);
    const Sample s = a.path.evaluate(t), e = exact.evaluate(t);
    worst_p = std::max(worst_p, (s.p_OM - e.p_OM).cwiseAbs().maxCoeff());
    worst_va = std::max(worst_va, maxDiff(s, e));
  }
  EXPECT_LE(worst_p, 1e-9);
  EXPECT_LE(worst_va, 1e-7);
  // Starts and ends at rest at (0, 0, -0.4).
  EXPECT_LE(maxDiff(a.path.evaluate(0.0), atRest(home())), 1e-12);
  EXPECT_LE(maxDiff(a.path.evaluate(5.0), atRest(home())), 1e-9);
}

TEST_F(PlannerTest, CircleDefaultsApplyPerParameter) {
  at(kT0_us);
  // Only the radius given: the paper's centre and duration; starts at (-0.1 + 0.05, 0, -0.4),
  // 5 cm from the reference, so a move is prepended.
  const Plan plan = planner_.handle(circle(1, Eigen::Vector3d::Zero(), 0.05));
  ASSERT_TRUE(plan.accepted) << plan.reason;
  const PiecewisePolynomial& path = planner_.active()->path;
  EXPECT_EQ(path.numSegments(), 501u);
  const double T_move = path.segments()[0].duration_s;
  EXPECT_NEAR(path.duration_s(), T_move + 5.0, 1e-12);
  EXPECT_LE((path.evaluate(T_move).p_OM - Eigen::Vector3d(-0.05, 0, -0.4)).norm(), 1e-12);
  EXPECT_TRUE(contains(plan.reason, "move")) << plan.reason;
}

TEST_F(PlannerTest, CircleAwayFromReferenceStartsWithAMoveToItsStart) {
  const Eigen::Vector3d ref(-0.1, 0.05, -0.5);
  at(kT0_us, ref);
  const Eigen::Vector3d C(-0.05, 0.0, -0.4);
  const Plan plan = planner_.handle(circle(1, C, 0.1, 4.0));
  ASSERT_TRUE(plan.accepted) << plan.reason;
  const PiecewisePolynomial& path = planner_.active()->path;
  EXPECT_EQ(path.validate(), "");
  EXPECT_LE(maxDiff(path.evaluate(0.0), atRest(ref)), 1e-15);   // from the reference, at rest
  const double T_move = path.segments()[0].duration_s;
  const trajectory::CircleTrajectory exact(C, 0.1, 4.0);
  for (double t = 0.0; t <= 4.0; t += 0.0137) {
    EXPECT_LE((path.evaluate(T_move + t).p_OM - exact.evaluate(t).p_OM).norm(), 1e-9) << t;
  }
}

TEST_F(PlannerTest, CircleWithinOneMillimetreOfItsStartIsNotPrefixed) {
  at(kT0_us, Eigen::Vector3d(0.0007, 0.0, -0.4));   // 0.7 mm from the paper circle's start
  const Plan plan = planner_.handle(circle(1));
  ASSERT_TRUE(plan.accepted) << plan.reason;
  EXPECT_EQ(planner_.active()->path.numSegments(), 500u);
  EXPECT_LE((planner_.active()->path.evaluate(0.0).p_OM - home()).norm(), 1e-15);
}

TEST_F(PlannerTest, CircleOutsideTheBoxIsRejectedWithTheAxis) {
  at(kT0_us);
  const Plan plan = planner_.plan(circle(1, Eigen::Vector3d(-0.1, 0, -0.4), 0.25));
  EXPECT_FALSE(plan.accepted);
  EXPECT_EQ(plan.reason,
            "the circle (centre (-0.1, 0, -0.4) m, radius 0.25 m) leaves the workspace box: its x spans "
            "[-0.35, 0.15] m, outside x in [-0.3, 0.3] m");
  const Plan z = planner_.plan(circle(2, Eigen::Vector3d(0, 0, -0.1), 0.1));
  EXPECT_FALSE(z.accepted);
  EXPECT_TRUE(contains(z.reason, "its z spans [-0.1, -0.1] m, outside z in [-0.8, -0.15] m")) << z.reason;
}

TEST_F(PlannerTest, CircleTooFastForTheSpeedLimitIsRejected) {
  at(kT0_us);
  const Plan plan = planner_.plan(circle(1, Eigen::Vector3d::Zero(), 0.1, 1.0));
  EXPECT_FALSE(plan.accepted);
  // Peak speed r 2 pi (15/8) / T = 1.178 m/s > 1 m/s.
  EXPECT_TRUE(contains(plan.reason, "peaks at 1.1781 m/s, above the speed limit 1 m/s")) << plan.reason;
  EXPECT_TRUE(contains(plan.reason, "duration >= 1.1781 s")) << plan.reason;
  // The request's own, lower limit counts too.
  MissionRequest slow = circle(2);
  slow.max_speed_mps = 0.2;   // the paper circle peaks at 0.2356 m/s
  EXPECT_FALSE(planner_.plan(slow).accepted);
}

TEST_F(PlannerTest, CircleLongerThanTheMessageOrTheLimitIsRejected) {
  at(kT0_us);
  const Plan too_long = planner_.plan(circle(1, Eigen::Vector3d::Zero(), 0.1, 601.0));
  EXPECT_FALSE(too_long.accepted);
  EXPECT_EQ(too_long.reason, "duration 601 s is above planner.max_duration_s = 600 s");
  const Plan too_many = planner_.plan(circle(2, Eigen::Vector3d::Zero(), 0.1, 400.0));
  EXPECT_FALSE(too_many.accepted);
  EXPECT_TRUE(contains(too_many.reason, "more than a TRAJECTORY carries (32767)")) << too_many.reason;
}

// ---------------------------------------------------------------- MOVE_TO

TEST_F(PlannerTest, MoveToIsTimeOptimalWithinTheSpeedAndAccelerationLimits) {
  // Relative rounding allowance of the peaks (a handful of flops on numbers ~1).
  constexpr double kTol = 1e-9;
  const double a_max = config_.limits.max_accel_mps2;
  struct Case {
    Eigen::Vector3d target;
    double max_speed;
  };
  const std::vector<Case> cases = {
      {{0.1, 0.0, -0.4}, 0.0},      // short: acceleration-limited
      {{-0.25, 0.0, -0.7}, 0.0},    // long: speed-limited (1 m/s)
      {{-0.25, 0.0, -0.7}, 0.3},    // the request's lower speed
      {{0.0, -0.2, -0.3}, 0.05},
      {{-0.2, 0.1, -0.6}, 0.0},
  };
  std::int64_t id = 1;
  std::int64_t now = kT0_us;
  for (const Case& c : cases) {
    Planner planner(config_);
    planner.observe(now, home(), true);
    const Plan plan = planner.handle(moveTo(id++, c.target, c.max_speed));
    ASSERT_TRUE(plan.accepted) << plan.reason;
    const PiecewisePolynomial& path = planner.active()->path;
    EXPECT_EQ(path.validate(), "");
    EXPECT_EQ(path.numSegments(), 1u);
    const double v_lim = c.max_speed > 0.0 ? c.max_speed : config_.limits.max_speed_mps;
    const auto [v_peak, a_peak] = peaks(path);
    EXPECT_LE(v_peak, v_lim * (1.0 + kTol));
    EXPECT_LE(a_peak, a_max * (1.0 + kTol));
    // Time-optimal for a quintic: one of the two limits is reached (to the grid's resolution).
    EXPECT_GE(std::max(v_peak / v_lim, a_peak / a_max), 0.999) << v_peak << " " << a_peak;
    EXPECT_LE(maxDiff(path.evaluate(0.0), atRest(home())), 1e-15);
    EXPECT_LE(maxDiff(path.evaluate(path.duration_s()), atRest(c.target)), 1e-12);
  }
}

TEST_F(PlannerTest, MoveToOutsideTheBoxIsRejectedWithTheBox) {
  at(kT0_us);
  const Plan plan = planner_.handle(moveTo(1, Eigen::Vector3d(0.5, 0, -0.4)));
  EXPECT_FALSE(plan.accepted);
  EXPECT_EQ(plan.reason, "target (0.5, 0, -0.4) m is outside the workspace box x in [-0.3, 0.3] m");
  EXPECT_EQ(planner_.active(), nullptr);
  const Plan z = planner_.plan(moveTo(2, Eigen::Vector3d(0, 0, -0.1)));
  EXPECT_EQ(z.reason, "target (0, 0, -0.1) m is outside the workspace box z in [-0.8, -0.15] m");
}

TEST_F(PlannerTest, MoveToFasterThanTheConfiguredLimitIsRejectedNotClamped) {
  at(kT0_us);
  const Plan plan = planner_.plan(moveTo(1, Eigen::Vector3d(0.1, 0, -0.4), 2.0));
  EXPECT_FALSE(plan.accepted);
  EXPECT_EQ(plan.reason, "max_speed 2 m/s is above the speed limit limits.max_speed_mps = 1 m/s");
}

TEST_F(PlannerTest, MoveToTheReferenceIsAcceptedAndDoesNothing) {
  at(kT0_us);
  const Plan plan = planner_.handle(moveTo(1, home() + Eigen::Vector3d(1e-7, 0, 0)));
  EXPECT_TRUE(plan.accepted);
  EXPECT_FALSE(plan.path.has_value());
  EXPECT_EQ(planner_.active(), nullptr);
  EXPECT_TRUE(contains(plan.reason, "nothing to do")) << plan.reason;
}

TEST_F(PlannerTest, TensionInfeasibleTargetIsRejectedWithTheTimeAndPlace) {
  // At z = -0.4 the statically feasible region ends near x = 0.175 (a triangle, the edge facing
  // vertex 1); x = 0.25 is inside the box but not reachable with all tensions in [21, 1999] N.
  at(kT0_us);
  const Plan plan = planner_.plan(moveTo(1, Eigen::Vector3d(0.25, 0, -0.4)));
  ASSERT_FALSE(plan.accepted);
  EXPECT_TRUE(contains(plan.reason, "the path needs tensions outside [21, 1999] N (infeasible at p = ("))
      << plan.reason;
  // The time named is that of the first infeasible sample: check it independently.
  double t_reported = 0.0;
  ASSERT_EQ(std::sscanf(plan.reason.c_str(), "at t = %lf s", &t_reported), 1) << plan.reason;
  const double T = trajectory::minimumQuinticDuration(0.25, config_.limits.max_speed_mps,
                                                      config_.limits.max_accel_mps2);
  const PiecewisePolynomial path =
      PiecewisePolynomial::fromQuintic(trajectory::PointToPoint(home(), Eigen::Vector3d(0.25, 0, -0.4), T));
  const model::RobotModel model(config_.robot);
  tension::TensionSolver solver(9, 21.0, 1999.0);
  solver.setWarmStartEnabled(false);
  Eigen::VectorXd t;
  const auto feasible = [&](double time) {
    const Sample s = path.evaluate(time);
    return solver.solve(model.wrenchMatrix(s.p_OM), model.requiredWrench(s.a_OM), t).ok();
  };
  const double h = config_.planner.check_step_s;
  const long k = std::lround(t_reported / h);
  EXPECT_NEAR(k * h, t_reported, 1e-3);
  EXPECT_FALSE(feasible(k * h));
  for (long i = 0; i < k; ++i) EXPECT_TRUE(feasible(i * h)) << i * h;
}

TEST_F(PlannerTest, CircleThroughTheInfeasibleRegionIsRejectedWithTheTime) {
  at(kT0_us);
  // The paper's centre with r = 0.2 m stays in the box but crosses the triangle's edge near
  // (-0.05, 0.19, -0.4) (after 0.24 s of move to its start).
  const Plan plan = planner_.plan(circle(1, Eigen::Vector3d::Zero(), 0.2, 5.0));
  ASSERT_FALSE(plan.accepted);
  EXPECT_TRUE(contains(plan.reason, "at t = 1.")) << plan.reason;
  EXPECT_TRUE(contains(plan.reason, "needs tensions outside [21, 1999] N")) << plan.reason;
}

TEST_F(PlannerTest, VeryFastCircleIsTensionInfeasibleEvenWithoutMotionLimits) {
  // With the speed and acceleration limits out of the way, the path's own acceleration is what
  // makes the tensions infeasible: the paper's circle in 0.1 s needs ~900 m/s^2.
  config_.limits.max_speed_mps = 100.0;
  config_.limits.max_accel_mps2 = 1e5;
  Planner planner(config_);
  planner.observe(kT0_us, home(), true);
  EXPECT_TRUE(planner.plan(circle(1, Eigen::Vector3d::Zero(), 0.1, 0.5)).accepted);
  const Plan fast = planner.plan(circle(2, Eigen::Vector3d::Zero(), 0.1, 0.1));
  ASSERT_FALSE(fast.accepted);
  EXPECT_TRUE(contains(fast.reason, "needs tensions outside [21, 1999] N")) << fast.reason;
}

// ---------------------------------------------------------------- WAYPOINTS

TEST_F(PlannerTest, WaypointsStopAtEveryPointWithinTheLimits) {
  at(kT0_us);
  MissionRequest r;
  r.request_id = 1;
  r.kind = MissionKind::kWaypoints;
  r.waypoints_O = {{0.1, 0.0, -0.4}, {0.1, 0.1, -0.5}, {0.1, 0.1, -0.5}, {-0.2, 0.0, -0.3}};
  const Plan plan = planner_.handle(r);
  ASSERT_TRUE(plan.accepted) << plan.reason;
  const PiecewisePolynomial& path = planner_.active()->path;
  EXPECT_EQ(path.validate(), "");
  ASSERT_EQ(path.numSegments(), 3u);   // the repeated point is skipped
  const std::vector<Eigen::Vector3d> expected = {home(), r.waypoints_O[0], r.waypoints_O[1], r.waypoints_O[3]};
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_LE(maxDiff(path.evaluate(path.startTimes_s()[k]), atRest(expected[k])), 1e-12) << k;
  }
  const auto [v_peak, a_peak] = peaks(path);
  EXPECT_LE(v_peak, config_.limits.max_speed_mps * (1 + 1e-9));
  EXPECT_LE(a_peak, config_.limits.max_accel_mps2 * (1 + 1e-9));
}

TEST_F(PlannerTest, WaypointsOutsideTheBoxOrTooManyAreRejected) {
  at(kT0_us);
  MissionRequest r;
  r.request_id = 1;
  r.kind = MissionKind::kWaypoints;
  r.waypoints_O = {{0.1, 0.0, -0.4}, {0.1, 0.4, -0.4}};
  EXPECT_EQ(planner_.plan(r).reason,
            "waypoint 2 of 2 (0.1, 0.4, -0.4) m is outside the workspace box y in [-0.3, 0.3] m");
  r.waypoints_O.assign(101, Eigen::Vector3d(0, 0, -0.5));
  EXPECT_EQ(planner_.plan(r).reason, "too many waypoints: 101, planner.max_waypoints is 100");
}

// ---------------------------------------------------------------- bad parameters

TEST_F(PlannerTest, NonFiniteAndAbsurdParametersAreRejectedWithAReason) {
  at(kT0_us);
  struct Case {
    MissionRequest request;
    std::string reason;   // a part of the expected reason
  };
  MissionRequest unknown = stop(1);
  unknown.kind = static_cast<MissionKind>(9);
  MissionRequest nan_speed = moveTo(1, Eigen::Vector3d(0, 0, -0.5));
  nan_speed.max_speed_mps = kNaN;
  MissionRequest neg_speed = moveTo(1, Eigen::Vector3d(0, 0, -0.5));
  neg_speed.max_speed_mps = -1.0;
  MissionRequest crawl = moveTo(1, Eigen::Vector3d(0, 0, -0.5));
  crawl.max_speed_mps = 1e-9;
  MissionRequest no_points;
  no_points.request_id = 1;
  no_points.kind = MissionKind::kWaypoints;
  MissionRequest inf_point = no_points;
  inf_point.waypoints_O = {{0, 0, -0.5}, {0, kInf, -0.5}};
  const std::vector<Case> cases = {
      {circle(1, Eigen::Vector3d::Zero(), kNaN), "radius must be > 0 and finite, got nan"},
      {circle(1, Eigen::Vector3d::Zero(), -0.1), "radius must be > 0 and finite, got -0.1"},
      {circle(1, Eigen::Vector3d::Zero(), 0.1, kInf), "duration must be > 0 and finite, got inf"},
      {circle(1, Eigen::Vector3d(kNaN, 0, -0.4)), "center must be finite"},
      {circle(1, Eigen::Vector3d::Zero(), 1e300), "leaves the workspace box"},
      {circle(1, Eigen::Vector3d::Zero(), 0.1, 1e-3), "above the speed limit"},
      {circle(1, Eigen::Vector3d::Zero(), 1e-12, 1e-6), "acceleration"},
      {moveTo(0, Eigen::Vector3d(0, 0, -0.5)), "request_id must be > 0, got 0"},
      {moveTo(-3, Eigen::Vector3d(0, 0, -0.5)), "request_id must be > 0, got -3"},
      {moveTo(1, Eigen::Vector3d(0, kNaN, -0.5)), "target must be finite, got (0, nan, -0.5) m"},
      {moveTo(1, Eigen::Vector3d(1e308, 0, -0.5)), "outside the workspace box"},
      {nan_speed, "max_speed must be > 0 and finite (or 0 for the default), got nan"},
      {neg_speed, "max_speed must be > 0 and finite (or 0 for the default), got -1"},
      {crawl, "above planner.max_duration_s = 600 s"},
      {unknown, "unknown mission kind 9"},
      {no_points, "WAYPOINTS needs at least 1 waypoint, got 0"},
      {inf_point, "waypoint 2 of 2 must be finite"},
  };
  for (const Case& c : cases) {
    const Plan plan = planner_.handle(c.request);
    EXPECT_FALSE(plan.accepted) << c.reason;
    EXPECT_TRUE(contains(plan.reason, c.reason)) << "expected \"" << c.reason << "\", got \"" << plan.reason << "\"";
    EXPECT_FALSE(plan.path.has_value());
  }
  EXPECT_EQ(planner_.active(), nullptr);
}

// ---------------------------------------------------------------- reference and clock

TEST_F(PlannerTest, WithoutAnEstimateOrWithALostOneMotionIsRefused) {
  const Plan none = planner_.plan(moveTo(1, Eigen::Vector3d(0, 0, -0.5)));
  EXPECT_FALSE(none.accepted);
  EXPECT_TRUE(contains(none.reason, "no POSE_ESTIMATE received yet")) << none.reason;
  EXPECT_FALSE(planner_.plan(stop(2)).accepted);
  planner_.observe(kT0_us, home(), false);   // LOST
  const Plan lost = planner_.plan(moveTo(3, Eigen::Vector3d(0, 0, -0.5)));
  EXPECT_FALSE(lost.accepted);
  EXPECT_TRUE(contains(lost.reason, "no current position")) << lost.reason;
  at(kT0_us + 1000);
  EXPECT_TRUE(planner_.plan(moveTo(4, Eigen::Vector3d(0, 0, -0.5))).accepted);
}

TEST_F(PlannerTest, ReferenceIsTheEstimateAtRestThenTheActiveTrajectory) {
  const Eigen::Vector3d p(0.01, -0.02, -0.45);
  at(kT0_us, p);
  ASSERT_TRUE(planner_.reference().has_value());
  EXPECT_EQ(planner_.reference()->p_OM, p);
  EXPECT_EQ(planner_.reference()->v_OM, Eigen::Vector3d::Zero());
  ASSERT_TRUE(planner_.handle(moveTo(1, Eigen::Vector3d(0.1, 0, -0.4))).accepted);
  const ActiveTrajectory& a = *planner_.active();
  // Once a trajectory is active, estimates no longer move the reference.
  at(a.start_utime + 100000, Eigen::Vector3d(0.2, 0.2, -0.2));
  EXPECT_LE(maxDiff(*planner_.reference(), a.path.evaluate(0.1)), 1e-12);
  at(a.endUtime() + 5000000, Eigen::Vector3d(0.2, 0.2, -0.2));
  EXPECT_LE((planner_.reference()->p_OM - Eigen::Vector3d(0.1, 0, -0.4)).norm(), 1e-12);
}

TEST_F(PlannerTest, LateEstimatesAreIgnoredAndAClockRestartDropsTheTrajectory) {
  at(kT0_us);
  ASSERT_TRUE(planner_.handle(circle(1)).accepted);
  EXPECT_EQ(planner_.observe(kT0_us - 500, home(), true), ClockEvent::kLate);
  EXPECT_EQ(planner_.now_utime(), kT0_us);
  EXPECT_NE(planner_.active(), nullptr);
  EXPECT_EQ(planner_.observe(0, Eigen::Vector3d(0, 0, -0.5), true), ClockEvent::kReset);
  EXPECT_EQ(planner_.now_utime(), 0);
  EXPECT_EQ(planner_.active(), nullptr);
  EXPECT_EQ(planner_.reference()->p_OM, Eigen::Vector3d(0, 0, -0.5));
}

TEST_F(PlannerTest, TrajectoryIdsIncreaseFromTheFirstId) {
  Planner planner(config_, 1700000000000000);
  planner.observe(kT0_us, home(), true);
  ASSERT_TRUE(planner.handle(moveTo(1, Eigen::Vector3d(0.05, 0, -0.4))).accepted);
  EXPECT_EQ(planner.active()->trajectory_id, 1700000000000000);
  planner.observe(planner.active()->endUtime(), home(), true);
  ASSERT_TRUE(planner.handle(moveTo(2, home())).accepted);
  EXPECT_EQ(planner.active()->trajectory_id, 1700000000000001);
  EXPECT_THROW(Planner(config_, 0), std::invalid_argument);
}

TEST_F(PlannerTest, AFloatingStartCountsTheLeadFromTheClockAtCommit) {
  at(kT0_us);
  const Plan plan = planner_.plan(circle(1));
  ASSERT_TRUE(plan.accepted);
  EXPECT_TRUE(plan.floating_start);
  at(kT0_us + 37000);   // time passes between plan and commit
  const ActiveTrajectory* a = planner_.commit(plan);
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->start_utime, kT0_us + 37000 + kStartLead_us);
}

// ---------------------------------------------------------------- busy rule and STOP

TEST_F(PlannerTest, MotionWhileATrajectoryRunsIsRefusedUntilItEnds) {
  at(kT0_us);
  ASSERT_TRUE(planner_.handle(circle(1)).accepted);
  const ActiveTrajectory first = *planner_.active();
  // Before its start (within the lead) and during it: busy.
  for (const std::int64_t t : {kT0_us + 1000, first.start_utime + 2500000, first.endUtime() - 1}) {
    at(t);
    const Plan plan = planner_.plan(moveTo(2, Eigen::Vector3d(0, 0, -0.5)));
    EXPECT_FALSE(plan.accepted);
    EXPECT_TRUE(contains(plan.reason, "busy: send STOP first")) << plan.reason;
  }
  // Once it has ended: accepted, from its end point at rest.
  at(first.endUtime());
  EXPECT_FALSE(planner_.running());
  ASSERT_TRUE(planner_.handle(moveTo(3, Eigen::Vector3d(0, 0, -0.5))).accepted);
  EXPECT_LE(maxDiff(planner_.active()->path.evaluate(0.0), first.path.evaluate(first.path.duration_s())), 1e-15);
}

TEST_F(PlannerTest, StopOfARunningCircleIsContinuousWithItAndEndsAtRest) {
  at(kT0_us);
  ASSERT_TRUE(planner_.handle(circle(1)).accepted);
  const ActiveTrajectory circle_traj = *planner_.active();
  const std::int64_t now = circle_traj.start_utime + 2000000;   // 2 s into the circle: moving
  at(now);
  const Plan plan = planner_.handle(stop(2));
  ASSERT_TRUE(plan.accepted) << plan.reason;
  EXPECT_FALSE(plan.floating_start);
  const ActiveTrajectory& s = *planner_.active();
  EXPECT_EQ(s.start_utime, now);   // starts now: the first lead copies the circle
  EXPECT_EQ(s.path.validate(), "");
  EXPECT_GT(s.trajectory_id, circle_traj.trajectory_id);
  // Continuous with the circle over the lead, wherever in it the controller switches; the
  // Taylor shift rounds at ~1e-15 relative to c_i tau^i ~ 1e2 (accelerations).
  const double lead_s = kStopLead_us * 1e-6;
  for (double t = 0.0; t <= lead_s; t += lead_s / 97) {
    EXPECT_LE(maxDiff(s.path.evaluate(t), circle_traj.path.evaluate(2.0 + t)), 1e-11) << t;
  }
  EXPECT_GT(circle_traj.path.evaluate(2.0 + lead_s).v_OM.norm(), 0.1);   // it was moving
  // Ends at rest, within the acceleration limit, and holds.
  const Sample end = s.path.evaluate(s.path.duration_s());
  EXPECT_LE(end.v_OM.norm(), 1e-12);
  EXPECT_LE(end.a_OM.norm(), 1e-9);
  for (double t = lead_s; t <= s.path.duration_s(); t += 1e-3) {
    EXPECT_LE(s.path.evaluate(t).a_OM.norm(), config_.limits.max_accel_mps2 * (1 + kLimitRelTol)) << t;
  }
  // After it, a new motion starts from where it stopped.
  at(s.endUtime());
  EXPECT_FALSE(planner_.running());
  ASSERT_TRUE(planner_.handle(moveTo(3, home())).accepted);
  EXPECT_LE((planner_.active()->path.evaluate(0.0).p_OM - end.p_OM).norm(), 1e-15);
}

TEST_F(PlannerTest, StopBeforeTheTrajectoryStartsHoldsItsStart) {
  at(kT0_us);
  ASSERT_TRUE(planner_.handle(moveTo(1, Eigen::Vector3d(0.1, 0, -0.4))).accepted);
  at(kT0_us + 5000);   // 15 ms before its start
  ASSERT_TRUE(planner_.handle(stop(2)).accepted);
  const ActiveTrajectory& s = *planner_.active();
  EXPECT_EQ(s.path.validate(), "");
  // The first 15 ms hold the start, the next 5 ms follow the move, then it stops. The move is
  // accelerating at ~2 m/s^2 by then, so the stop (which starts from that acceleration) ends
  // ~a0 T^2 / 12 = 2 mm further on (PiecewisePolynomial::stopFrom).
  EXPECT_LE(maxDiff(s.path.evaluate(0.010), atRest(home())), 1e-15);
  const Sample end = s.path.evaluate(s.path.duration_s());
  EXPECT_LE(end.v_OM.norm(), 1e-12);
  EXPECT_LT((end.p_OM - home()).norm(), 5e-3);
}

TEST_F(PlannerTest, StopWithNothingRunningIsAcceptedAndDoesNothing) {
  at(kT0_us);
  const Plan plan = planner_.handle(stop(1));
  EXPECT_TRUE(plan.accepted);
  EXPECT_FALSE(plan.path.has_value());
  EXPECT_EQ(plan.reason, "nothing to stop: no trajectory is running");
  EXPECT_EQ(planner_.active(), nullptr);
}

TEST_F(PlannerTest, StopOfAStopReplacesIt) {
  at(kT0_us);
  ASSERT_TRUE(planner_.handle(circle(1)).accepted);
  at(planner_.active()->start_utime + 1500000);
  ASSERT_TRUE(planner_.handle(stop(2)).accepted);
  const ActiveTrajectory first_stop = *planner_.active();
  at(first_stop.start_utime + 30000);
  ASSERT_TRUE(planner_.handle(stop(3)).accepted);
  const ActiveTrajectory& second = *planner_.active();
  EXPECT_EQ(second.path.validate(), "");
  EXPECT_LE(maxDiff(second.path.evaluate(0.0), first_stop.path.evaluate(0.030)), 1e-11);
}

}  // namespace
}  // namespace lcdr::planning
