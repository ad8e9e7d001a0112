// Tests of PiecewisePolynomial: evaluation, validate() and the builders.
#include "lcdr/trajectory/piecewise_polynomial.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/trajectory/circle.h"
#include "lcdr/trajectory/quintic.h"

namespace lcdr::trajectory {
namespace {

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

Eigen::Vector3d randomVector(std::mt19937& rng, double half_range) {
  std::uniform_real_distribution<double> d(-half_range, half_range);
  return {d(rng), d(rng), d(rng)};
}

Sample randomSample(std::mt19937& rng) {
  Sample s;
  s.p_OM = randomVector(rng, 0.5);
  s.v_OM = randomVector(rng, 0.5);
  s.a_OM = randomVector(rng, 2.0);
  return s;
}

// p, v, a of segment `seg` at local time tau (independent of the class: plain powers).
Sample evaluateSegmentDirectly(const Segment& seg, double tau) {
  Sample s;
  for (int j = 0; j < 3; ++j) {
    const auto& c = seg.coeffs[j];
    for (int i = 0; i < 6; ++i) {
      s.p_OM[j] += c[i] * std::pow(tau, i);
      if (i >= 1) s.v_OM[j] += i * c[i] * std::pow(tau, i - 1);
      if (i >= 2) s.a_OM[j] += i * (i - 1) * c[i] * std::pow(tau, i - 2);
    }
  }
  return s;
}

// ---------------------------------------------------------------- quinticHermiteSegment

TEST(QuinticHermiteSegment, MatchesBothEndStates) {
  // States ~1 (m, m/s, m/s^2), h in [0.1, 2] s: the end values are sums of terms up to
  // ~20 |D| / h^2 ~ 2e3, so rounding is ~1e-12; 1e-10 leaves a margin of 100.
  constexpr double kTol = 1e-10;
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> h_dist(0.1, 2.0);
  for (int i = 0; i < 200; ++i) {
    const Sample a = randomSample(rng);
    const Sample b = randomSample(rng);
    const double h = h_dist(rng);
    const Segment seg = quinticHermiteSegment(a, b, h);
    EXPECT_EQ(seg.duration_s, h);
    const Sample s0 = evaluateSegmentDirectly(seg, 0.0);
    EXPECT_EQ(s0.p_OM, a.p_OM);   // the start state is reproduced exactly
    EXPECT_EQ(s0.v_OM, a.v_OM);
    EXPECT_EQ(s0.a_OM, a.a_OM);
    const Sample s1 = evaluateSegmentDirectly(seg, h);
    EXPECT_LT((s1.p_OM - b.p_OM).norm(), kTol);
    EXPECT_LT((s1.v_OM - b.v_OM).norm(), kTol);
    EXPECT_LT((s1.a_OM - b.a_OM).norm(), kTol);
  }
}

// ---------------------------------------------------------------- evaluate()

TEST(PiecewisePolynomial, EmptyTrajectory) {
  const PiecewisePolynomial empty;
  EXPECT_TRUE(empty.empty());
  EXPECT_EQ(empty.duration_s(), 0.0);
  EXPECT_EQ(empty.evaluate(0.3).p_OM, Eigen::Vector3d::Zero());
  EXPECT_TRUE(contains(empty.validate(), "no segments"));
}

TEST(PiecewisePolynomial, EvaluateHoldsBeforeStartAndAfterEnd) {
  // A stop from a moving state: the first segment starts with v, a != 0, so the hold before
  // the start is visibly "the start point at rest", not a continuation.
  Sample current;
  current.p_OM = {0.05, -0.02, -0.4};
  current.v_OM = {0.2, 0.1, 0.0};
  current.a_OM = {0.5, 0.0, -0.3};
  const PiecewisePolynomial stop = PiecewisePolynomial::stopFrom(current, 2.0);
  const Sample end = stop.evaluate(stop.duration_s());
  for (double t : {-1e9, -1.0, -1e-9}) {
    const Sample s = stop.evaluate(t);
    EXPECT_EQ(s.p_OM, current.p_OM);
    EXPECT_EQ(s.v_OM, Eigen::Vector3d::Zero());
    EXPECT_EQ(s.a_OM, Eigen::Vector3d::Zero());
  }
  for (double t : {stop.duration_s() + 1e-9, stop.duration_s() + 1.0, 1e9}) {
    const Sample s = stop.evaluate(t);
    EXPECT_EQ(s.p_OM, end.p_OM);
    EXPECT_EQ(s.v_OM, Eigen::Vector3d::Zero());
    EXPECT_EQ(s.a_OM, Eigen::Vector3d::Zero());
  }
  const Sample at_start = stop.evaluate(0.0);   // t = 0 is on the trajectory
  EXPECT_EQ(at_start.v_OM, current.v_OM);
  EXPECT_TRUE(std::isnan(stop.evaluate(std::nan("")).p_OM.x()));
}

TEST(PiecewisePolynomial, EvaluateFindsTheRightSegment) {
  // Segments of unequal lengths, each a different constant-acceleration parabola whose c0
  // marks the segment, compared with a linear search.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> h_dist(0.001, 0.5);
  std::vector<Segment> segments(37);
  for (std::size_t k = 0; k < segments.size(); ++k) {
    segments[k].duration_s = h_dist(rng);
    segments[k].coeffs[0] = {static_cast<double>(k), 1.0, 0.5, 0.0, 0.0, 0.0};
  }
  const PiecewisePolynomial pp(segments);
  EXPECT_EQ(pp.numSegments(), segments.size());
  std::uniform_real_distribution<double> t_dist(0.0, pp.duration_s());
  for (int i = 0; i < 2000; ++i) {
    const double t = t_dist(rng);
    std::size_t k = 0;
    while (k + 1 < segments.size() && pp.startTimes_s()[k + 1] <= t) ++k;
    const double tau = t - pp.startTimes_s()[k];
    const Sample s = pp.evaluate(t);
    EXPECT_DOUBLE_EQ(s.p_OM.x(), k + tau + 0.5 * tau * tau) << "t = " << t;
    EXPECT_DOUBLE_EQ(s.v_OM.x(), 1.0 + tau);
    EXPECT_EQ(s.a_OM.x(), 1.0);
  }
  // Exactly at each start time: that segment at tau = 0.
  for (std::size_t k = 0; k < segments.size(); ++k) {
    EXPECT_EQ(pp.evaluate(pp.startTimes_s()[k]).p_OM.x(), static_cast<double>(k));
  }
}

// ---------------------------------------------------------------- validate()

PiecewisePolynomial twoMoveTrajectory() {
  return PiecewisePolynomial::waypoints({{0, 0, -0.4}, {0.1, 0.05, -0.45}, {-0.1, 0, -0.3}}, 0.5,
                                        2.0);
}

TEST(Validate, AcceptsAGoodTrajectory) { EXPECT_EQ(twoMoveTrajectory().validate(), ""); }

TEST(Validate, CatchesNonFiniteCoefficient) {
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    std::vector<Segment> segments = twoMoveTrajectory().segments();
    segments[1].coeffs[2][4] = bad;
    const std::string error = PiecewisePolynomial(segments).validate();
    EXPECT_TRUE(contains(error, "segment 1")) << error;
    EXPECT_TRUE(contains(error, "c4 of axis z is not finite")) << error;
  }
}

TEST(Validate, CatchesOverflowAtSegmentEnd) {
  std::vector<Segment> segments = twoMoveTrajectory().segments();
  segments[1].coeffs[0][5] = 1e300;   // finite, but p(h) = 1e300 h^5 overflows for h > 1e2 s
  segments[1].duration_s = 1e3;
  const std::string error = PiecewisePolynomial(segments).validate();
  EXPECT_TRUE(contains(error, "segment 1 of 2")) << error;
  EXPECT_TRUE(contains(error, "overflows")) << error;
}

TEST(Validate, CatchesBadDurations) {
  for (double bad : {0.0, -0.5, std::nan(""), std::numeric_limits<double>::infinity()}) {
    std::vector<Segment> segments = twoMoveTrajectory().segments();
    segments[0].duration_s = bad;
    const std::string error = PiecewisePolynomial(segments).validate();
    EXPECT_TRUE(contains(error, "segment 0 of 2: duration_s must be finite and > 0")) << error;
  }
  // Two huge durations whose sum overflows.
  std::vector<Segment> segments = twoMoveTrajectory().segments();
  segments[0].duration_s = 1e308;
  segments[1].duration_s = 1e308;
  segments[1].coeffs = segments[0].coeffs;   // (continuity is not what fails here)
  EXPECT_TRUE(contains(PiecewisePolynomial(segments).validate(), "overflows"));
}

TEST(Validate, CatchesJumps) {
  const std::vector<Segment> good = twoMoveTrajectory().segments();
  struct Case {
    int power;              // which coefficient of segment 1 to perturb
    double delta;           // by how much
    const char* expected;   // what the message must name
  };
  // c0 moves the position, c1 the velocity, c2 half the acceleration.
  for (const Case& c : {Case{0, 1e-3, "position jump"}, Case{0, 1e-8, "position jump"},
                        Case{1, 1e-6, "velocity jump"}, Case{2, 1e-6, "acceleration jump"}}) {
    std::vector<Segment> segments = good;
    segments[1].coeffs[1][c.power] += c.delta;
    const std::string error = PiecewisePolynomial(segments).validate();
    EXPECT_TRUE(contains(error, c.expected)) << error;
    EXPECT_TRUE(contains(error, "axis y")) << error;
    EXPECT_TRUE(contains(error, "between segment 0")) << error;
  }
  // Below the tolerance (1e-9 of max(1, |p|) with |p| < 1 m): accepted.
  std::vector<Segment> segments = good;
  segments[1].coeffs[0][0] += 1e-11;
  EXPECT_EQ(PiecewisePolynomial(segments).validate(), "");
  // A tighter tolerance catches it, a bad tolerance is reported.
  EXPECT_TRUE(contains(PiecewisePolynomial(segments).validate(1e-12), "position jump"));
  EXPECT_TRUE(contains(PiecewisePolynomial(segments).validate(-1.0), "rel_tol"));
}

// ---------------------------------------------------------------- fromQuintic

TEST(FromQuintic, MatchesPointToPoint) {
  // ~1 m moves over >= 0.5 s; the monomial form rounds differently from p0 + D s(tau):
  // terms up to 10 |D| and 10 |D| / T^2 ~ 40 m/s^2 -> rounding ~1e-14; 1e-12 margin 100.
  constexpr double kTol = 1e-12;
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> T_dist(0.5, 5.0);
  for (int i = 0; i < 20; ++i) {
    const PointToPoint move(randomVector(rng, 0.5), randomVector(rng, 0.5), T_dist(rng));
    const PiecewisePolynomial pp = PiecewisePolynomial::fromQuintic(move);
    EXPECT_EQ(pp.numSegments(), 1u);
    EXPECT_EQ(pp.duration_s(), move.duration_s());
    EXPECT_EQ(pp.validate(), "");
    for (int k = 0; k <= 100; ++k) {
      const double t = move.duration_s() * k / 100.0;
      const Sample a = pp.evaluate(t);
      const Sample b = move.evaluate(t);
      EXPECT_LT((a.p_OM - b.p_OM).norm(), kTol);
      EXPECT_LT((a.v_OM - b.v_OM).norm(), kTol);
      EXPECT_LT((a.a_OM - b.a_OM).norm(), kTol);
    }
    EXPECT_EQ(pp.evaluate(0.0).p_OM, move.start_O());
  }
}

// ---------------------------------------------------------------- hermiteFit

TEST(HermiteFit, PaperCircleWithTenMillisecondSegments) {
  const CircleTrajectory circle = paperCircle();
  const PiecewisePolynomial pp = PiecewisePolynomial::hermiteFit(
      [&](double t) { return circle.evaluate(t); }, circle.duration_s(), 0.01);
  EXPECT_EQ(pp.numSegments(), 500u);
  EXPECT_EQ(pp.duration_s(), 5.0);   // exactly
  EXPECT_EQ(pp.validate(), "");

  // Interpolation error e(tau) = f^(6) / 720 tau^3 (tau - h)^3 per axis, with |f^(6)| ~ 60 m/s^6
  // for the paper's circle and h = 10 ms: |e| <= |f^(6)| h^6 / (720 * 64) ~ 1.3e-15 m (the
  // brief's bound is 1e-9 m), |e'| <= 0.053 |f^(6)| h^5 / 720 ~ 4e-13 m/s,
  // |e''| <= 0.375 |f^(6)| h^4 / 720 ~ 3e-10 m/s^2; tolerances 20-30x above the latter two.
  constexpr double kPosTol_m = 1e-9;
  constexpr double kVelTol_mps = 1e-11;
  constexpr double kAccTol_mps2 = 1e-8;
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> t_dist(0.0, 5.0);
  for (int i = 0; i < 5000; ++i) {
    const double t = t_dist(rng);
    const Sample fit = pp.evaluate(t);
    const Sample exact = circle.evaluate(t);
    EXPECT_LE((fit.p_OM - exact.p_OM).norm(), kPosTol_m) << "t = " << t;
    EXPECT_LE((fit.v_OM - exact.v_OM).norm(), kVelTol_mps) << "t = " << t;
    EXPECT_LE((fit.a_OM - exact.a_OM).norm(), kAccTol_mps2) << "t = " << t;
  }
  // Ends where the circle ends, at rest, and holds.
  const Sample end = pp.evaluate(5.0);
  EXPECT_LT((end.p_OM - Eigen::Vector3d(0, 0, -0.4)).norm(), 1e-15);
  EXPECT_LT(end.v_OM.norm(), 1e-15);
  EXPECT_LT(end.a_OM.norm(), 1e-12);
  EXPECT_EQ(pp.evaluate(0.0).p_OM, Eigen::Vector3d(0, 0, -0.4));
}

TEST(HermiteFit, ContinuousAcrossKnots) {
  const CircleTrajectory circle = paperCircle();
  const PiecewisePolynomial pp = PiecewisePolynomial::hermiteFit(
      [&](double t) { return circle.evaluate(t); }, circle.duration_s(), 0.01);
  // Compare the end of segment k with the start of segment k+1 directly (independent of
  // validate()), and evaluate() just left of a knot (previous segment) with at the knot.
  // Rounding of the end values: the acceleration terms are ~60 |v| / h ~ 1.4e3 m/s^2
  // (|v| = 0.24 m/s, h = 10 ms), so a few eps of that, ~1e-12 m/s^2; velocity terms ~10 |v|,
  // position terms ~|p|. Left of the knot adds |v| ulp(t) ~ 2e-16 m. Tolerances 30-100x above.
  constexpr double kPosTol_m = 1e-14;
  constexpr double kVelTol_mps = 1e-13;
  constexpr double kAccTol_mps2 = 3e-11;
  const auto& segments = pp.segments();
  for (std::size_t k = 0; k + 1 < segments.size(); ++k) {
    const Sample end = evaluateSegmentDirectly(segments[k], segments[k].duration_s);
    const Sample start = evaluateSegmentDirectly(segments[k + 1], 0.0);
    EXPECT_LT((end.p_OM - start.p_OM).norm(), kPosTol_m) << "knot " << k + 1;
    EXPECT_LT((end.v_OM - start.v_OM).norm(), kVelTol_mps) << "knot " << k + 1;
    EXPECT_LT((end.a_OM - start.a_OM).norm(), kAccTol_mps2) << "knot " << k + 1;

    const double t_knot = pp.startTimes_s()[k + 1];
    const Sample left = pp.evaluate(std::nextafter(t_knot, 0.0));
    const Sample right = pp.evaluate(t_knot);
    EXPECT_LT((left.p_OM - right.p_OM).norm(), kPosTol_m) << "knot " << k + 1;
    EXPECT_LT((left.v_OM - right.v_OM).norm(), kVelTol_mps) << "knot " << k + 1;
    EXPECT_LT((left.a_OM - right.a_OM).norm(), kAccTol_mps2) << "knot " << k + 1;
  }
}

TEST(HermiteFit, LastSegmentShortenedAndDurationExact) {
  const CircleTrajectory circle({0, 0, -0.5}, 0.05, 1.0);
  const auto f = [&](double t) { return circle.evaluate(t); };
  {
    const PiecewisePolynomial pp = PiecewisePolynomial::hermiteFit(f, 1.0, 0.3);
    ASSERT_EQ(pp.numSegments(), 4u);
    EXPECT_EQ(pp.duration_s(), 1.0);
    EXPECT_NEAR(pp.segments().back().duration_s, 0.1, 1e-15);
    EXPECT_EQ(pp.validate(), "");
  }
  {
    // Segment longer than the duration: one segment.
    const PiecewisePolynomial pp = PiecewisePolynomial::hermiteFit(f, 1.0, 2.0);
    EXPECT_EQ(pp.numSegments(), 1u);
    EXPECT_EQ(pp.duration_s(), 1.0);
  }
  // Random durations and segment lengths: ends exactly at duration_s, no segment longer
  // than segment_s beyond the documented 1e-9 merge, none empty, knots at k segment_s.
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> d_dist(0.05, 10.0);
  std::uniform_real_distribution<double> h_dist(0.001, 0.7);
  for (int i = 0; i < 100; ++i) {
    const double duration = d_dist(rng);
    const double h = h_dist(rng);
    const CircleTrajectory c({0, 0, -0.5}, 0.05, duration);
    const PiecewisePolynomial pp =
        PiecewisePolynomial::hermiteFit([&](double t) { return c.evaluate(t); }, duration, h);
    EXPECT_EQ(pp.duration_s(), duration) << duration << " / " << h;
    for (std::size_t k = 0; k < pp.numSegments(); ++k) {
      EXPECT_GT(pp.segments()[k].duration_s, 1e-9 * h);
      EXPECT_LE(pp.segments()[k].duration_s, h * (1 + 1e-9));
      if (k + 1 < pp.numSegments()) {
        EXPECT_EQ(pp.startTimes_s()[k], static_cast<double>(k) * h);
      }
    }
    EXPECT_EQ(pp.validate(), "");
  }
}

TEST(HermiteFit, ControlRateSegmentsPassValidate) {
  // 1 ms segments (one per control step) and a faster circle (0.3 m radius in 1 s, up to
  // 3.5 m/s): knot rounding ~60 eps |v| / h ~ 5e-11 m/s^2 stays under the default tolerance.
  for (const CircleTrajectory& circle : {paperCircle(), CircleTrajectory({0, 0, -0.4}, 0.3, 1.0)}) {
    const PiecewisePolynomial pp = PiecewisePolynomial::hermiteFit(
        [&](double t) { return circle.evaluate(t); }, circle.duration_s(), 0.001);
    EXPECT_EQ(pp.validate(), "");
  }
}

TEST(HermiteFit, ReproducesAQuinticExactly) {
  // A quintic is its own quintic Hermite interpolant: hermiteFit of a PointToPoint equals it
  // to rounding, whatever the segment length.
  const PointToPoint move({0.1, 0.0, -0.3}, {-0.2, 0.1, -0.5}, 2.0);
  const PiecewisePolynomial pp = PiecewisePolynomial::hermiteFit(
      [&](double t) { return move.evaluate(t); }, 2.0, 0.37);
  for (int k = 0; k <= 200; ++k) {
    const double t = 2.0 * k / 200.0;
    EXPECT_LT((pp.evaluate(t).p_OM - move.evaluate(t).p_OM).norm(), 1e-14);
    EXPECT_LT((pp.evaluate(t).a_OM - move.evaluate(t).a_OM).norm(), 1e-12);
  }
}

TEST(HermiteFit, RejectsBadArguments) {
  const auto f = [](double) { return Sample{}; };
  const double nan = std::nan("");
  EXPECT_THROW(PiecewisePolynomial::hermiteFit(f, 0.0, 0.01), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial::hermiteFit(f, nan, 0.01), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial::hermiteFit(f, 1.0, -0.01), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial::hermiteFit(f, 1.0, 1e-300), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial::hermiteFit({}, 1.0, 0.01), std::invalid_argument);
  const auto bad = [](double t) {
    Sample s;
    if (t > 0.5) s.v_OM.x() = std::nan("");
    return s;
  };
  EXPECT_THROW(PiecewisePolynomial::hermiteFit(bad, 1.0, 0.1), std::invalid_argument);
}

// ---------------------------------------------------------------- waypoints

TEST(Waypoints, PassesThroughEveryPointAtRest) {
  const std::vector<Eigen::Vector3d> points = {
      {0, 0, -0.4}, {0.1, 0.05, -0.45}, {0.1, 0.05, -0.45}, {-0.1, 0, -0.3}, {0, -0.1, -0.5}};
  const double v_max = 0.3, a_max = 1.5;
  const PiecewisePolynomial pp = PiecewisePolynomial::waypoints(points, v_max, a_max);
  ASSERT_EQ(pp.numSegments(), 3u);   // the repeated point is skipped
  EXPECT_EQ(pp.validate(), "");
  const std::vector<Eigen::Vector3d> distinct = {points[0], points[1], points[3], points[4]};
  for (std::size_t k = 0; k < 3; ++k) {
    // Exactly at the point, exactly at rest, at the start of each move (c0, c1 = c2 = 0).
    const Sample s = pp.evaluate(pp.startTimes_s()[k]);
    EXPECT_EQ(s.p_OM, distinct[k]);
    EXPECT_EQ(s.v_OM, Eigen::Vector3d::Zero());
    EXPECT_EQ(s.a_OM, Eigen::Vector3d::Zero());
    const double T = minimumQuinticDuration((distinct[k + 1] - distinct[k]).norm(), v_max, a_max);
    EXPECT_EQ(pp.segments()[k].duration_s, T);
  }
  // And at the end of each move (rounding of the monomial sum only).
  for (std::size_t k = 1; k <= 3; ++k) {
    const Sample s = pp.evaluate(std::nextafter(pp.startTimes_s()[k], 0.0));
    EXPECT_LT((s.p_OM - distinct[k]).norm(), 1e-14);
    EXPECT_LT(s.v_OM.norm(), 1e-13);
    EXPECT_LT(s.a_OM.norm(), 1e-12);
  }
  EXPECT_LT((pp.evaluate(1e3).p_OM - points.back()).norm(), 1e-14);
  // Limits respected along the path (sampled).
  for (int i = 0; i <= 20000; ++i) {
    const Sample s = pp.evaluate(pp.duration_s() * i / 20000.0);
    EXPECT_LE(s.v_OM.norm(), v_max * (1 + 1e-12));
    EXPECT_LE(s.a_OM.norm(), a_max * (1 + 1e-12));
  }
}

TEST(Waypoints, RejectsBadInput) {
  const Eigen::Vector3d p(0, 0, -0.4);
  EXPECT_THROW(PiecewisePolynomial::waypoints({p}, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial::waypoints({p, p, p}, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial::waypoints({p, Eigen::Vector3d(std::nan(""), 0, 0)}, 1, 1),
               std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial::waypoints({p, p + Eigen::Vector3d::UnitX()}, 0.0, 1.0),
               std::invalid_argument);
}

// ---------------------------------------------------------------- stopFrom

// Peak |a| of a trajectory on a grid of 20001 samples.
double sampledPeakAccel(const PiecewisePolynomial& pp) {
  double peak = 0.0;
  for (int i = 0; i <= 20000; ++i) {
    peak = std::max(peak, pp.evaluate(pp.duration_s() * i / 20000.0).a_OM.norm());
  }
  return peak;
}

TEST(StopFrom, ContinuesTheStateAndEndsAtRest) {
  // Rounding of the end state: terms up to ~6 |v0| / T + 4 |a0| ~ 10 m/s^2 -> ~1e-15;
  // the tolerances leave a margin of ~100 or more.
  constexpr double kEndVelTol_mps = 1e-13;
  constexpr double kEndAccTol_mps2 = 1e-13;
  // The sampled peak of a(u) in stopFrom and here are both within ~1e-5 of the true peak.
  constexpr double kPeakRelTol = 1e-4;
  const double a_max = 2.0;
  std::mt19937 rng(555);
  for (int i = 0; i < 100; ++i) {
    Sample current;
    current.p_OM = randomVector(rng, 0.3) + Eigen::Vector3d(0, 0, -0.4);
    current.v_OM = randomVector(rng, 0.5);
    current.a_OM = randomVector(rng, a_max / std::sqrt(3.0));   // |a0| <= a_max
    const PiecewisePolynomial stop = PiecewisePolynomial::stopFrom(current, a_max);
    ASSERT_EQ(stop.numSegments(), 1u);
    EXPECT_EQ(stop.validate(), "");
    const double T = stop.duration_s();
    EXPECT_GE(T, PiecewisePolynomial::kDefaultMinStopDuration_s);

    // Continues the current state exactly (c0 = p, c1 = v, 2 c2 = a).
    const Sample s0 = stop.evaluate(0.0);
    EXPECT_EQ(s0.p_OM, current.p_OM);
    EXPECT_EQ(s0.v_OM, current.v_OM);
    EXPECT_EQ(s0.a_OM, current.a_OM);

    // Ends at rest at p + v T / 2 + a T^2 / 12.
    const Sample end = stop.evaluate(T);
    const Eigen::Vector3d p_end =
        current.p_OM + 0.5 * T * current.v_OM + T * T / 12.0 * current.a_OM;
    EXPECT_LT((end.p_OM - p_end).norm(), 1e-14);
    EXPECT_LT(end.v_OM.norm(), kEndVelTol_mps);
    EXPECT_LT(end.a_OM.norm(), kEndAccTol_mps2);
    EXPECT_EQ(stop.evaluate(T + 1.0).v_OM, Eigen::Vector3d::Zero());

    // The peak acceleration is max(a_max, |a0|) = a_max here, reached (T is the shortest).
    const double peak = sampledPeakAccel(stop);
    EXPECT_LE(peak, a_max * (1 + kPeakRelTol));
    if (T > PiecewisePolynomial::kDefaultMinStopDuration_s) {
      EXPECT_GE(peak, a_max * (1 - kPeakRelTol));
      // T <= 3 |v0| / a_max, so the velocity never turns against v0 (header).
      EXPECT_LE(T, 3.0 * current.v_OM.norm() / a_max * (1 + 1e-9));
      for (int k = 0; k <= 1000; ++k) {
        // (near the end v is ~0 and only rounding, like the end velocity, is left)
        EXPECT_GE(stop.evaluate(T * k / 1000.0).v_OM.dot(current.v_OM),
                  -kEndVelTol_mps * current.v_OM.norm());
      }
    }
  }
}

TEST(StopFrom, FromConstantVelocity) {
  // a0 = 0: T = 1.5 |v0| / a_max, peak deceleration a_max at T / 2, and the velocity keeps
  // its direction and shrinks monotonically (no reversal).
  Sample current;
  current.p_OM = {0.0, 0.0, -0.4};
  current.v_OM = {0.3, -0.4, 0.0};   // 0.5 m/s
  const double a_max = 1.0;
  const PiecewisePolynomial stop = PiecewisePolynomial::stopFrom(current, a_max);
  EXPECT_NEAR(stop.duration_s(), 1.5 * 0.5 / a_max, 1e-9);
  EXPECT_NEAR(stop.evaluate(stop.duration_s() / 2).a_OM.norm(), a_max, 1e-9);
  EXPECT_LT((stop.evaluate(stop.duration_s()).p_OM -
             (current.p_OM + 0.5 * stop.duration_s() * current.v_OM))
                .norm(),
            1e-15);
  double previous_speed = 0.5;
  for (int i = 1; i <= 1000; ++i) {
    const Sample s = stop.evaluate(stop.duration_s() * i / 1000.0);
    EXPECT_GE(s.v_OM.dot(current.v_OM), -1e-15);
    EXPECT_LE(s.v_OM.norm(), previous_speed + 1e-15);
    previous_speed = s.v_OM.norm();
  }
}

TEST(StopFrom, AtRestAndLargeInitialAcceleration) {
  Sample rest;
  rest.p_OM = {0.02, 0.03, -0.4};
  const PiecewisePolynomial hold = PiecewisePolynomial::stopFrom(rest, 2.0);
  EXPECT_EQ(hold.duration_s(), PiecewisePolynomial::kDefaultMinStopDuration_s);
  EXPECT_EQ(hold.evaluate(0.05).p_OM, rest.p_OM);
  EXPECT_EQ(PiecewisePolynomial::stopFrom(rest, 2.0, 0.5).duration_s(), 0.5);

  // |a0| > a_max: the segment cannot peak below |a0|, and does not peak above it.
  Sample braking;
  braking.p_OM = {0, 0, -0.4};
  braking.v_OM = {0.4, 0, 0};
  braking.a_OM = {-3.0, 0.5, 0};
  const PiecewisePolynomial stop = PiecewisePolynomial::stopFrom(braking, 1.0);
  EXPECT_EQ(stop.validate(), "");
  EXPECT_LE(sampledPeakAccel(stop), braking.a_OM.norm() * (1 + 1e-4));
  EXPECT_LT(stop.evaluate(stop.duration_s()).v_OM.norm(), 1e-13);
}

TEST(StopFrom, RejectsBadArguments) {
  Sample s;
  EXPECT_THROW(PiecewisePolynomial::stopFrom(s, 0.0), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial::stopFrom(s, std::nan("")), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial::stopFrom(s, 1.0, 0.0), std::invalid_argument);
  s.v_OM.y() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(PiecewisePolynomial::stopFrom(s, 1.0), std::invalid_argument);
}

// ---------------------------------------------------------------- concatenate / append

TEST(Concatenate, CircleThenStop) {
  // A circle cut at 2 s followed by a stop from the state there: continuous, and the second
  // part is the stop shifted by the first part's duration.
  const CircleTrajectory circle = paperCircle();
  const PiecewisePolynomial first = PiecewisePolynomial::hermiteFit(
      [&](double t) { return circle.evaluate(t); }, 2.0, 0.01);
  const PiecewisePolynomial stop =
      PiecewisePolynomial::stopFrom(first.evaluate(first.duration_s()), 2.0);
  const PiecewisePolynomial both = PiecewisePolynomial::concatenate(first, stop);
  EXPECT_EQ(both.numSegments(), first.numSegments() + 1);
  EXPECT_DOUBLE_EQ(both.duration_s(), first.duration_s() + stop.duration_s());
  EXPECT_EQ(both.validate(), "");
  for (int i = 0; i <= 50; ++i) {
    const double t = stop.duration_s() * i / 50.0;
    EXPECT_LT((both.evaluate(2.0 + t).p_OM - stop.evaluate(t).p_OM).norm(), 1e-14);
  }
  // append(*this) and append(segment) build the same thing as the constructor.
  PiecewisePolynomial twice = stop;
  twice.append(twice);
  EXPECT_EQ(twice.numSegments(), 2u);
  PiecewisePolynomial built;
  for (const Segment& seg : both.segments()) built.append(seg);
  EXPECT_EQ(built.startTimes_s(), both.startTimes_s());
  EXPECT_EQ(built.evaluate(3.0).p_OM, both.evaluate(3.0).p_OM);
  EXPECT_EQ(PiecewisePolynomial(both.segments()).startTimes_s(), both.startTimes_s());
}

}  // namespace
}  // namespace lcdr::trajectory
