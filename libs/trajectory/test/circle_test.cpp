// Tests of the paper's circle (Eq. 23-26 of the LCDR paper).
#include "lcdr/trajectory/circle.h"

#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

namespace lcdr::trajectory {
namespace {

std::string formatG(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

constexpr double kPi = 3.141592653589793238463;

// Central differences with step h = 1e-5 s on the paper's circle (r = 0.1 m, T = 5 s,
// beta' <= 2 pi 15/8 / 5 = 2.4 rad/s, beta'' <= 2 pi 5.8 / 25 = 1.5 rad/s^2):
//  - velocity from p: truncation h^2/6 |p'''| with |p'''| < 3 m/s^3 -> 5e-11; rounding
//    eps |p| / h with |p| ~ 0.4 m -> 1e-11;
//  - acceleration from v: truncation h^2/6 |p''''| with |p''''| < 10 m/s^4 -> 2e-10;
//    rounding eps |v| / h -> 5e-12.
// 1e-8 leaves a margin of > 20 on both.
constexpr double kFdStep_s = 1e-5;
constexpr double kFdVelTol_mps = 1e-8;
constexpr double kFdAccTol_mps2 = 1e-8;
// Values computed from cos/sin of beta ~ 2 pi: a few eps of the 0.1 m radius.
constexpr double kRoundingTol_m = 1e-15;

TEST(CircleTrajectory, PaperCircleParameters) {
  const CircleTrajectory circle = paperCircle();
  EXPECT_EQ(circle.centre_O(), Eigen::Vector3d(-0.1, 0.0, -0.4));
  EXPECT_EQ(circle.radius_m(), 0.1);
  EXPECT_EQ(circle.duration_s(), 5.0);
}

TEST(CircleTrajectory, BetaEndsAtExactlyTwoPi) {
  const CircleTrajectory circle = paperCircle();
  EXPECT_EQ(circle.beta_rad(0.0), 0.0);
  EXPECT_EQ(circle.beta_rad(5.0), 2.0 * kPi);
  EXPECT_EQ(circle.beta_rad(7.0), 2.0 * kPi);   // held after the end
  EXPECT_DOUBLE_EQ(circle.beta_rad(2.5), kPi);  // symmetric timing: half way at T/2
}

TEST(CircleTrajectory, StartsAndEndsAtRestAtTheStartPoint) {
  const CircleTrajectory circle = paperCircle();
  const Eigen::Vector3d p_start(0.0, 0.0, -0.4);   // (cx + r, cy, cz), Eq. 24-26 at beta = 0
  for (double t : {-1.0, 0.0, 5.0, 6.0}) {
    const Sample s = circle.evaluate(t);
    EXPECT_LT((s.p_OM - p_start).norm(), kRoundingTol_m) << "t = " << t;
    EXPECT_EQ(s.v_OM, Eigen::Vector3d::Zero()) << "t = " << t;
    EXPECT_EQ(s.a_OM, Eigen::Vector3d::Zero()) << "t = " << t;
  }
  EXPECT_EQ(circle.evaluate(0.0).p_OM, p_start);   // exactly: -0.1 + 0.1 cos 0 = 0
}

TEST(CircleTrajectory, StaysOnTheCircleInTheHorizontalPlane) {
  const CircleTrajectory circle = paperCircle();
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> t_dist(0.0, 5.0);
  for (int i = 0; i < 500; ++i) {
    const double t = t_dist(rng);
    const Sample s = circle.evaluate(t);
    EXPECT_EQ(s.p_OM.z(), -0.4);
    EXPECT_EQ(s.v_OM.z(), 0.0);
    EXPECT_EQ(s.a_OM.z(), 0.0);
    EXPECT_NEAR((s.p_OM - circle.centre_O()).norm(), 0.1, kRoundingTol_m);
    // Velocity is tangent: perpendicular to the radius.
    EXPECT_NEAR((s.p_OM - circle.centre_O()).dot(s.v_OM), 0.0, kRoundingTol_m);
    // Eq. 24-26 written out.
    const double beta = circle.beta_rad(t);
    EXPECT_NEAR(s.p_OM.x(), -0.1 + 0.1 * std::cos(beta), kRoundingTol_m);
    EXPECT_NEAR(s.p_OM.y(), 0.1 * std::sin(beta), kRoundingTol_m);
  }
}

TEST(CircleTrajectory, VelocityAndAccelerationMatchFiniteDifferences) {
  const CircleTrajectory circle = paperCircle();
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> t_dist(kFdStep_s, 5.0 - kFdStep_s);
  double worst_v = 0.0, worst_a = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const double t = t_dist(rng);
    const Sample plus = circle.evaluate(t + kFdStep_s);
    const Sample minus = circle.evaluate(t - kFdStep_s);
    const Sample s = circle.evaluate(t);
    const double err_v = (s.v_OM - (plus.p_OM - minus.p_OM) / (2 * kFdStep_s)).norm();
    const double err_a = (s.a_OM - (plus.v_OM - minus.v_OM) / (2 * kFdStep_s)).norm();
    EXPECT_LT(err_v, kFdVelTol_mps) << "t = " << t;
    EXPECT_LT(err_a, kFdAccTol_mps2) << "t = " << t;
    worst_v = std::max(worst_v, err_v);
    worst_a = std::max(worst_a, err_a);
  }
  RecordProperty("worst_fd_velocity_error_mps", formatG(worst_v));
  RecordProperty("worst_fd_acceleration_error_mps2", formatG(worst_a));
}

TEST(CircleTrajectory, OtherCircleMatchesFiniteDifferences) {
  // A different centre, radius and duration so the test does not depend on the paper's numbers.
  const CircleTrajectory circle({0.2, -0.05, -0.6}, 0.25, 3.0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> t_dist(kFdStep_s, 3.0 - kFdStep_s);
  // Faster circle: beta' <= 3.9 rad/s, |p'''| < 20 m/s^3, |p''''| < 100 m/s^4, so the
  // truncation is 10x larger than above; 1e-7 keeps a margin of > 5.
  constexpr double kTol = 1e-7;
  for (int i = 0; i < 500; ++i) {
    const double t = t_dist(rng);
    const Sample plus = circle.evaluate(t + kFdStep_s);
    const Sample minus = circle.evaluate(t - kFdStep_s);
    const Sample s = circle.evaluate(t);
    EXPECT_LT((s.v_OM - (plus.p_OM - minus.p_OM) / (2 * kFdStep_s)).norm(), kTol) << t;
    EXPECT_LT((s.a_OM - (plus.v_OM - minus.v_OM) / (2 * kFdStep_s)).norm(), kTol) << t;
  }
  EXPECT_LT((circle.evaluate(0.0).p_OM - Eigen::Vector3d(0.45, -0.05, -0.6)).norm(), 1e-15);
}

TEST(CircleTrajectory, RejectsBadArguments) {
  const Eigen::Vector3d c(-0.1, 0.0, -0.4);
  EXPECT_THROW(CircleTrajectory(c, 0.0, 5.0), std::invalid_argument);
  EXPECT_THROW(CircleTrajectory(c, -0.1, 5.0), std::invalid_argument);
  EXPECT_THROW(CircleTrajectory(c, 0.1, 0.0), std::invalid_argument);
  EXPECT_THROW(CircleTrajectory(c, 0.1, std::nan("")), std::invalid_argument);
  EXPECT_THROW(CircleTrajectory(Eigen::Vector3d(0, std::nan(""), 0), 0.1, 5.0),
               std::invalid_argument);
}

}  // namespace
}  // namespace lcdr::trajectory
