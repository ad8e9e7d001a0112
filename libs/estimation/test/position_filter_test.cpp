// PositionFilter against a textbook Kalman filter written out with dynamic matrices
// (F, Q, H of Bar-Shalom et al. 2001, §6.3.3; the standard covariance update), and
// statistically against the process it models. Fixed seeds.
#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "lcdr/estimation/position_filter.h"

namespace lcdr::estimation {
namespace {

// Reference: the DWNA model built as matrices, x = [p; v].
struct Reference {
  Eigen::MatrixXd F, Q, H;
  Reference(double dt, double sigma_a) : F(Eigen::MatrixXd::Identity(6, 6)), Q(6, 6), H(3, 6) {
    F.topRightCorner(3, 3) = dt * Eigen::MatrixXd::Identity(3, 3);
    Eigen::MatrixXd G(6, 3);
    G << 0.5 * dt * dt * Eigen::MatrixXd::Identity(3, 3), dt * Eigen::MatrixXd::Identity(3, 3);
    Q = sigma_a * sigma_a * G * G.transpose();
    H.setZero();
    H.leftCols(3) = Eigen::MatrixXd::Identity(3, 3);
  }
};

Eigen::Matrix3d randomSpd(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix3d A;
  for (int i = 0; i < 9; ++i) A(i / 3, i % 3) = n(rng);
  return scale * (A * A.transpose() + 0.1 * Eigen::Matrix3d::Identity());
}

constexpr double kRelTol = 1e-12;   // a few dozen flops on O(1)-conditioned matrices

TEST(PositionFilter, ChangedAccelNoiseIsUsedFromTheNextPrediction) {
  // The estimator lowers sigma_a for a softer robot (docs/model.md §10): each prediction
  // must use the sigma_a set before it, as the textbook filter with that sigma_a does.
  std::mt19937_64 rng(37);
  PositionFilter f(20.0, 0.5);
  const Eigen::Matrix3d R0 = randomSpd(rng, 1e-6);
  f.initialise(0, Eigen::Vector3d(0.0, 0.0, -0.4), R0);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(6, 6);
  P.topLeftCorner(3, 3) = R0;
  P.bottomRightCorner(3, 3) = 0.25 * Eigen::MatrixXd::Identity(3, 3);
  std::int64_t utime = 0;
  for (int k = 0; k < 50; ++k) {
    const double sigma_a = 20.0 / (1.0 + 0.05 * k);
    f.setAccelNoise(sigma_a);
    EXPECT_EQ(f.accelNoise(), sigma_a);
    utime += 1000;
    const Reference ref(1e-3, sigma_a);
    f.predict(utime);
    P = ref.F * P * ref.F.transpose() + ref.Q;
    ASSERT_LE((f.covariance() - P).norm(), kRelTol * P.norm()) << "predict " << k;
  }
  f.setAccelNoise(0.0);   // refused: the filter keeps its last valid sigma_a
  f.setAccelNoise(std::nan(""));
  EXPECT_EQ(f.accelNoise(), 20.0 / (1.0 + 0.05 * 49));
}

TEST(PositionFilter, PredictAndUpdateMatchTheTextbookFilter) {
  std::mt19937_64 rng(31);
  std::normal_distribution<double> n(0.0, 1.0);
  const double sigma_a = 3.0;
  PositionFilter f(sigma_a, 0.5);
  const Eigen::Matrix3d R0 = randomSpd(rng, 1e-6);
  f.initialise(0, Eigen::Vector3d(0.1, -0.2, -0.4), R0);
  Eigen::VectorXd x(6);
  x << 0.1, -0.2, -0.4, 0, 0, 0;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(6, 6);
  P.topLeftCorner(3, 3) = R0;
  P.bottomRightCorner(3, 3) = 0.25 * Eigen::MatrixXd::Identity(3, 3);
  std::int64_t utime = 0;
  for (int k = 0; k < 200; ++k) {
    const std::int64_t dt_us = 500 + 100 * (k % 7);   // uneven steps
    utime += dt_us;
    const Reference ref(dt_us * 1e-6, sigma_a);
    f.predict(utime);
    x = ref.F * x;
    P = ref.F * P * ref.F.transpose() + ref.Q;
    ASSERT_LE((f.covariance() - P).norm(), kRelTol * P.norm()) << "predict " << k;
    ASSERT_LE((f.state() - x).norm(), kRelTol * (1.0 + x.norm())) << "predict " << k;

    const Eigen::Matrix3d R = randomSpd(rng, 1e-6);
    const Eigen::Vector3d z = x.head(3) + 1e-3 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    ASSERT_TRUE(f.update(z, R));
    const Eigen::MatrixXd S = ref.H * P * ref.H.transpose() + R;
    const Eigen::MatrixXd K = P * ref.H.transpose() * S.inverse();
    x = x + K * (z - ref.H * x);
    P = (Eigen::MatrixXd::Identity(6, 6) - K * ref.H) * P;
    P = 0.5 * (P + P.transpose()).eval();
    ASSERT_LE((f.covariance() - P).norm(), 1e-9 * P.norm()) << "update " << k;   // Joseph vs standard form
    ASSERT_LE((f.state() - x).norm(), 1e-9 * (1.0 + x.norm())) << "update " << k;
  }
}

TEST(PositionFilter, TracksConstantVelocityExactly) {
  PositionFilter f(1.0, 1.0);
  const Eigen::Vector3d v(0.3, -0.1, 0.05);
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 1e-12;
  f.initialise(0, Eigen::Vector3d::Zero(), R);
  for (int k = 1; k <= 2000; ++k) {
    f.predict(k * 1000);
    ASSERT_TRUE(f.update(v * (k * 1e-3), R));
  }
  EXPECT_LE((f.velocity() - v).norm(), 1e-6);
  EXPECT_LE((f.position() - v * 2.0).norm(), 1e-9);
}

TEST(PositionFilter, CovarianceIsConsistentWithTheProcessItModels) {
  // Simulate the DWNA process itself, measure it with noise of covariance R, and check
  // the normalised estimation error squared: E[NEES] = 6 for the 6-state filter.
  std::mt19937_64 rng(37);
  std::normal_distribution<double> n(0.0, 1.0);
  const double sigma_a = 5.0, dt = 1e-3;
  const Eigen::Matrix3d R = Eigen::Vector3d(4e-12, 9e-12, 1e-12).asDiagonal();
  const Eigen::Vector3d r_sd = R.diagonal().cwiseSqrt();
  double nees_sum = 0.0;
  int count = 0;
  for (int run = 0; run < 50; ++run) {
    PositionFilter f(sigma_a, 1.0);
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), v(n(rng), n(rng), n(rng));   // v ~ N(0, 1): the prior
    for (int k = 0; k < 400; ++k) {
      if (k > 0) {
        const Eigen::Vector3d a(sigma_a * n(rng), sigma_a * n(rng), sigma_a * n(rng));
        p += v * dt + 0.5 * a * dt * dt;
        v += a * dt;
      }
      const Eigen::Vector3d z = p + Eigen::Vector3d(r_sd.x() * n(rng), r_sd.y() * n(rng), r_sd.z() * n(rng));
      if (k == 0) {
        f.initialise(0, z, R);
      } else {
        f.predict(k * 1000);
        ASSERT_TRUE(f.update(z, R));
      }
      if (k >= 50) {
        PositionFilter::Vector6d e;
        e << f.position() - p, f.velocity() - v;
        nees_sum += e.dot(f.covariance().ldlt().solve(e));
        ++count;
      }
    }
  }
  const double mean_nees = nees_sum / count;
  EXPECT_GT(mean_nees, 5.4);   // 6 +- 10 %: 17500 correlated samples
  EXPECT_LT(mean_nees, 6.6);
}

TEST(PositionFilter, RefusesBadInputs) {
  EXPECT_THROW(PositionFilter(0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(PositionFilter(1.0, -1.0), std::invalid_argument);
  EXPECT_THROW(PositionFilter(std::nan(""), 1.0), std::invalid_argument);
  PositionFilter f(1.0, 1.0);
  EXPECT_FALSE(f.update(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity()));   // not initialised
  f.initialise(0, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * 1e-6);
  const PositionFilter::Vector6d x = f.state();
  EXPECT_FALSE(f.update(Eigen::Vector3d::Zero(), -Eigen::Matrix3d::Identity()));   // S not positive definite
  EXPECT_FALSE(f.update(Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Matrix3d::Identity() * 1e-6));
  EXPECT_EQ(f.state(), x);   // unchanged
  f.predict(-5);             // earlier than the state: no change
  EXPECT_EQ(f.utime(), 0);
}

}  // namespace
}  // namespace lcdr::estimation
