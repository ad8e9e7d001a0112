// Tests of slice() and shiftPolynomial(): a window of a trajectory reproduces it.
#include "lcdr/planning/trajectory_slice.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "lcdr/trajectory/circle.h"
#include "test_helpers.h"

namespace lcdr::planning {
namespace {

using test::maxDiff;
using trajectory::PiecewisePolynomial;

// The paper's circle fitted like the planner does, preceded by a move to its start.
PiecewisePolynomial movingPath() {
  const trajectory::CircleTrajectory c = trajectory::paperCircle();
  PiecewisePolynomial path = PiecewisePolynomial::fromQuintic(
      trajectory::PointToPoint(Eigen::Vector3d(-0.1, 0.1, -0.5), Eigen::Vector3d(0, 0, -0.4), 0.7));
  path.append(PiecewisePolynomial::hermiteFit([&c](double t) { return c.evaluate(t); }, 5.0, 0.01));
  return path;
}

TEST(ShiftPolynomial, MatchesTheShiftedPolynomialAtRandomPoints) {
  // Coefficients ~1, tau0 and s in [-1, 1]: values ~10, rounding ~1e-14.
  constexpr double kTol = 1e-12;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    std::array<double, 6> c;
    for (double& x : c) x = d(rng);
    const double tau0 = d(rng), s = d(rng);
    const std::array<double, 6> c2 = shiftPolynomial(c, tau0);
    double direct = 0.0, shifted = 0.0;
    for (int k = 0; k < 6; ++k) {
      direct += c[k] * std::pow(tau0 + s, k);
      shifted += c2[k] * std::pow(s, k);
    }
    EXPECT_NEAR(shifted, direct, kTol);
  }
}

TEST(Slice, ReproducesTheTrajectoryOverRandomWindows) {
  // Positions ~0.5 m, accelerations ~10 m/s^2 on 10 ms segments: the shift rounds at ~1e-13.
  constexpr double kTol = 1e-11;
  const PiecewisePolynomial path = movingPath();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> start(-0.5, path.duration_s() + 0.2);
  std::uniform_real_distribution<double> length(1e-4, 1.0);
  for (int i = 0; i < 300; ++i) {
    const double t0 = start(rng), t1 = t0 + length(rng);
    const PiecewisePolynomial w = slice(path, t0, t1);
    ASSERT_EQ(w.validate(), "") << t0 << " " << t1;
    EXPECT_NEAR(w.duration_s(), t1 - t0, 2.0 * kSliceSliver_s + 1e-12);
    for (int k = 0; k <= 20; ++k) {
      // Up to w's own end exactly: a bit past it (t1 - t0, or duration * 20 / 20 rounded up)
      // would hold the end at rest.
      const double t = k == 20 ? w.duration_s() : w.duration_s() * k / 20.0;
      EXPECT_LE(maxDiff(w.evaluate(t), path.evaluate(t0 + t)), kTol) << t0 << " + " << t;
    }
  }
}

TEST(Slice, LeavesOutSliversAtKnots) {
  const PiecewisePolynomial path = movingPath();
  const double knot = path.startTimes_s()[5];   // a knot of the circle part
  const PiecewisePolynomial w = slice(path, knot - 1e-12, knot + 0.02 + 1e-12);
  EXPECT_EQ(w.validate(), "");
  EXPECT_EQ(w.numSegments(), 2u);
  for (const auto& seg : w.segments()) EXPECT_GT(seg.duration_s, 1e-6);
}

TEST(Slice, RejectsEmptyOrNonFiniteWindows) {
  const PiecewisePolynomial path = movingPath();
  EXPECT_THROW(slice(path, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(slice(path, 1.0, std::nan("")), std::invalid_argument);
  EXPECT_THROW(slice(PiecewisePolynomial(), 0.0, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace lcdr::planning
