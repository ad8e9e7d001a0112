// Tests of the quintic time scaling (Eq. 23 of the LCDR paper), PointToPoint and
// minimumQuinticDuration.
#include "lcdr/trajectory/quintic.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace lcdr::trajectory {
namespace {

// Central differences with step h on functions of size ~1 with derivatives up to ~360
// (s'''' = -360 + 720 tau): truncation h^2/6 |f'''| <= 6e-11, rounding eps/h ~ 2e-10 for
// h = 1e-6; 1e-8 leaves a margin of ~40.
constexpr double kScalingFdStep = 1e-6;
constexpr double kScalingFdTol = 1e-8;
// Evaluating the quintic sums terms up to 15 in size with a handful of roundings each:
// ~10 eps 15 ~ 3e-14.
constexpr double kPolyRoundingTol = 1e-13;

TEST(QuinticScaling, KnownValues) {
  EXPECT_EQ(quinticScaling(0.0).s, 0.0);
  EXPECT_EQ(quinticScaling(1.0).s, 1.0);
  EXPECT_DOUBLE_EQ(quinticScaling(0.5).s, 0.5);
  EXPECT_DOUBLE_EQ(quinticScaling(0.5).ds_dtau, 15.0 / 8.0);   // peak speed factor
  EXPECT_DOUBLE_EQ(quinticScaling(0.5).d2s_dtau2, 0.0);
  // Peak acceleration factor 10/sqrt(3) at tau = (3 - sqrt(3)) / 6, and minus it at 1 - that.
  const double tau_peak = (3.0 - std::sqrt(3.0)) / 6.0;
  EXPECT_NEAR(quinticScaling(tau_peak).d2s_dtau2, 10.0 / std::sqrt(3.0), kPolyRoundingTol);
  EXPECT_NEAR(quinticScaling(1.0 - tau_peak).d2s_dtau2, -10.0 / std::sqrt(3.0), kPolyRoundingTol);
  EXPECT_NEAR(kQuinticPeakAccelFactor, 10.0 / std::sqrt(3.0), 1e-15);
  EXPECT_EQ(kQuinticPeakSpeedFactor, 15.0 / 8.0);
  // The polynomial form (not the factored one of the implementation) at a few points.
  for (double tau : {0.1, 0.3, 0.77, 0.9}) {
    const double expected = 10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5);
    EXPECT_NEAR(quinticScaling(tau).s, expected, kPolyRoundingTol) << "tau = " << tau;
  }
}

TEST(QuinticScaling, RestAtBothEndsAndSymmetry) {
  for (double tau : {0.0, 1.0}) {
    EXPECT_EQ(quinticScaling(tau).ds_dtau, 0.0);
    EXPECT_EQ(quinticScaling(tau).d2s_dtau2, 0.0);
  }
  std::mt19937 rng(20240601);
  std::uniform_real_distribution<double> tau_dist(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const double tau = tau_dist(rng);
    // s(1 - tau) = 1 - s(tau): the move is symmetric in time.
    EXPECT_NEAR(quinticScaling(1.0 - tau).s, 1.0 - quinticScaling(tau).s, kPolyRoundingTol);
    EXPECT_NEAR(quinticScaling(1.0 - tau).ds_dtau, quinticScaling(tau).ds_dtau, kPolyRoundingTol);
  }
}

TEST(QuinticScaling, ClampedOutsideUnitInterval) {
  for (double tau : {-1e9, -1.0, -1e-12}) {
    const TimeScaling q = quinticScaling(tau);
    EXPECT_EQ(q.s, 0.0);
    EXPECT_EQ(q.ds_dtau, 0.0);
    EXPECT_EQ(q.d2s_dtau2, 0.0);
  }
  for (double tau : {1.0 + 1e-12, 2.0, 1e9, std::numeric_limits<double>::infinity()}) {
    const TimeScaling q = quinticScaling(tau);
    EXPECT_EQ(q.s, 1.0);
    EXPECT_EQ(q.ds_dtau, 0.0);
    EXPECT_EQ(q.d2s_dtau2, 0.0);
  }
  EXPECT_TRUE(std::isnan(quinticScaling(std::nan("")).s));
}

TEST(QuinticScaling, DerivativesMatchFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> tau_dist(kScalingFdStep, 1.0 - kScalingFdStep);
  for (int i = 0; i < 1000; ++i) {
    const double tau = tau_dist(rng);
    const TimeScaling plus = quinticScaling(tau + kScalingFdStep);
    const TimeScaling minus = quinticScaling(tau - kScalingFdStep);
    const TimeScaling q = quinticScaling(tau);
    EXPECT_NEAR(q.ds_dtau, (plus.s - minus.s) / (2 * kScalingFdStep), kScalingFdTol) << tau;
    EXPECT_NEAR(q.d2s_dtau2, (plus.ds_dtau - minus.ds_dtau) / (2 * kScalingFdStep),
                kScalingFdTol)
        << tau;
  }
}

TEST(PointToPoint, EndpointsAndRest) {
  const Eigen::Vector3d p0(0.1, -0.2, -0.3);
  const Eigen::Vector3d p1(-0.15, 0.05, -0.55);
  const PointToPoint move(p0, p1, 2.5);
  for (double t : {-1.0, 0.0}) {
    const Sample s = move.evaluate(t);
    EXPECT_EQ(s.p_OM, p0);
    EXPECT_EQ(s.v_OM, Eigen::Vector3d::Zero());
    EXPECT_EQ(s.a_OM, Eigen::Vector3d::Zero());
  }
  for (double t : {2.5, 3.0, 1e6}) {
    const Sample s = move.evaluate(t);
    EXPECT_EQ(s.p_OM, p1);
    EXPECT_EQ(s.v_OM, Eigen::Vector3d::Zero());
    EXPECT_EQ(s.a_OM, Eigen::Vector3d::Zero());
  }
  // Midpoint by symmetry, on the straight line.
  EXPECT_TRUE(move.evaluate(1.25).p_OM.isApprox(0.5 * (p0 + p1), 1e-15));
}

TEST(PointToPoint, DerivativesMatchFiniteDifferences) {
  // Move of ~0.4 m over 2.5 s: rounding eps |p| / h ~ 1e-10, truncation negligible.
  constexpr double kStep_s = 1e-6;
  constexpr double kTol = 1e-8;   // [m/s] and [m/s^2]
  const PointToPoint move({0.1, -0.2, -0.3}, {-0.15, 0.05, -0.55}, 2.5);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> t_dist(kStep_s, 2.5 - kStep_s);
  for (int i = 0; i < 500; ++i) {
    const double t = t_dist(rng);
    const Sample plus = move.evaluate(t + kStep_s);
    const Sample minus = move.evaluate(t - kStep_s);
    const Sample s = move.evaluate(t);
    EXPECT_LT((s.v_OM - (plus.p_OM - minus.p_OM) / (2 * kStep_s)).norm(), kTol) << t;
    EXPECT_LT((s.a_OM - (plus.v_OM - minus.v_OM) / (2 * kStep_s)).norm(), kTol) << t;
  }
}

TEST(PointToPoint, RejectsBadArguments) {
  const Eigen::Vector3d p(0, 0, -0.4);
  EXPECT_THROW(PointToPoint(p, p, 0.0), std::invalid_argument);
  EXPECT_THROW(PointToPoint(p, p, -1.0), std::invalid_argument);
  EXPECT_THROW(PointToPoint(p, p, std::nan("")), std::invalid_argument);
  EXPECT_THROW(PointToPoint(p, Eigen::Vector3d(std::nan(""), 0, 0), 1.0), std::invalid_argument);
}

// Peak speed and acceleration of a move, sampled on a grid of kGrid + 1 times. At the
// acceleration peak s''' = 0, so a grid step of T/kGrid misses the peak by at most
// |s''''| / 2 (1/kGrid)^2 <= 180e-8 of 10/sqrt(3), i.e. 3e-7 relative.
struct Peaks {
  double speed_mps = 0.0;
  double accel_mps2 = 0.0;
};
Peaks samplePeaks(const PointToPoint& move) {
  constexpr int kGrid = 10000;
  Peaks peaks;
  for (int i = 0; i <= kGrid; ++i) {
    const Sample s = move.evaluate(move.duration_s() * i / kGrid);
    peaks.speed_mps = std::max(peaks.speed_mps, s.v_OM.norm());
    peaks.accel_mps2 = std::max(peaks.accel_mps2, s.a_OM.norm());
  }
  return peaks;
}

// A limit is "active" when the sampled peak reaches it to within the grid's 3e-7 (above).
constexpr double kActiveRelTol = 1e-5;
// And never exceeded beyond rounding.
constexpr double kLimitRelTol = 1e-12;

TEST(MinimumQuinticDuration, SpeedLimitActive) {
  const double distance_m = 1.0, v_max = 0.1, a_max = 10.0;
  const double T = minimumQuinticDuration(distance_m, v_max, a_max);
  EXPECT_DOUBLE_EQ(T, 15.0 / 8.0 * distance_m / v_max);
  const Peaks peaks = samplePeaks(PointToPoint({0, 0, 0}, {distance_m, 0, 0}, T));
  EXPECT_NEAR(peaks.speed_mps, v_max, kActiveRelTol * v_max);
  EXPECT_LT(peaks.accel_mps2, a_max);
}

TEST(MinimumQuinticDuration, AccelerationLimitActive) {
  const double distance_m = 1.0, v_max = 10.0, a_max = 0.5;
  const double T = minimumQuinticDuration(distance_m, v_max, a_max);
  EXPECT_DOUBLE_EQ(T, std::sqrt(10.0 / std::sqrt(3.0) * distance_m / a_max));
  const Peaks peaks = samplePeaks(PointToPoint({0, 0, 0}, {0, distance_m, 0}, T));
  EXPECT_NEAR(peaks.accel_mps2, a_max, kActiveRelTol * a_max);
  EXPECT_LT(peaks.speed_mps, v_max);
}

TEST(MinimumQuinticDuration, RandomCasesMeetBothLimitsWithOneActive) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> log_dist(-2.0, 1.0);
  for (int i = 0; i < 50; ++i) {
    const double distance_m = std::pow(10.0, log_dist(rng));
    const double v_max = std::pow(10.0, log_dist(rng));
    const double a_max = std::pow(10.0, log_dist(rng));
    const double T = minimumQuinticDuration(distance_m, v_max, a_max);
    const Eigen::Vector3d dir = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
    const Peaks peaks = samplePeaks(PointToPoint({0, 0, 0}, distance_m * dir, T));
    EXPECT_LE(peaks.speed_mps, v_max * (1 + kLimitRelTol));
    EXPECT_LE(peaks.accel_mps2, a_max * (1 + kLimitRelTol));
    const double usage = std::max(peaks.speed_mps / v_max, peaks.accel_mps2 / a_max);
    EXPECT_NEAR(usage, 1.0, kActiveRelTol)
        << "D " << distance_m << " v " << v_max << " a " << a_max;
  }
}

TEST(MinimumQuinticDuration, ZeroDistanceAndBadArguments) {
  EXPECT_EQ(minimumQuinticDuration(0.0, 1.0, 1.0), 0.0);
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(minimumQuinticDuration(-1.0, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(minimumQuinticDuration(nan, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(minimumQuinticDuration(inf, 1.0, 1.0), std::invalid_argument);
  for (double bad : {0.0, -1.0, nan, inf}) {
    EXPECT_THROW(minimumQuinticDuration(1.0, bad, 1.0), std::invalid_argument) << bad;
    EXPECT_THROW(minimumQuinticDuration(1.0, 1.0, bad), std::invalid_argument) << bad;
  }
  try {
    minimumQuinticDuration(1.0, 1.0, -2.0);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_accel_mps2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lcdr::trajectory
