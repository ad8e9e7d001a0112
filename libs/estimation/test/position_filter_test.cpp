// PositionFilter against a textbook Kalman filter written out with dynamic matrices
// (F, G, Q, H of position_filter.h; Bar-Shalom et al. 2001, §6.2.3 and §6.3.3; the standard
// covariance update), and statistically against the process it models. Fixed seeds.
#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "lcdr/estimation/position_filter.h"

namespace lcdr::estimation {
namespace {

// Reference: the model built as matrices, x = [p; v; d], an input a of covariance Qa held
// over dt, d a Wiener process of intensity sigma_d^2.
struct Reference {
  Eigen::MatrixXd F, G, Q, H;
  Reference(double dt, double sigma_d, const Eigen::Matrix3d& Qa)
      : F(Eigen::MatrixXd::Identity(9, 9)), G(Eigen::MatrixXd::Zero(9, 3)), Q(9, 9), H(Eigen::MatrixXd::Zero(3, 9)) {
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(3, 3);
    F.block(0, 3, 3, 3) = dt * I;
    F.block(0, 6, 3, 3) = 0.5 * dt * dt * I;
    F.block(3, 6, 3, 3) = dt * I;
    G.topRows(3) = 0.5 * dt * dt * I;
    G.middleRows(3, 3) = dt * I;
    // The Wiener-process block as its defining integral: Q_d = sigma_d^2 int_0^dt f(s) f(s)^T ds,
    // f(s) = [s^2/2, s, 1] (the state's response to a unit impulse of d's noise s before the
    // end), by Simpson's rule on a fine grid (exact for these polynomials up to rounding).
    Eigen::Matrix3d Qd = Eigen::Matrix3d::Zero();
    const int n = 200;
    for (int i = 0; i <= n; ++i) {
      const double s = dt * i / n;
      const Eigen::Vector3d f(0.5 * s * s, s, 1.0);
      const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      Qd += w * f * f.transpose();
    }
    Qd *= sigma_d * sigma_d * dt / (3.0 * n);
    Q = G * Qa * G.transpose();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Q.block(3 * i, 3 * j, 3, 3) += Qd(i, j) * I;
    H.leftCols(3) = I;
  }
};

Eigen::Matrix3d randomSpd(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix3d A;
  for (int i = 0; i < 9; ++i) A(i / 3, i % 3) = n(rng);
  return scale * (A * A.transpose() + 0.1 * Eigen::Matrix3d::Identity());
}

Eigen::Vector3d randomVector(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  return Eigen::Vector3d(n(rng), n(rng), n(rng));
}

Eigen::MatrixXd initialCovariance(const Eigen::Matrix3d& R0, double v_sigma, double d_sigma) {
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(9, 9);
  P.topLeftCorner(3, 3) = R0;
  P.block(3, 3, 3, 3) = v_sigma * v_sigma * Eigen::MatrixXd::Identity(3, 3);
  P.bottomRightCorner(3, 3) = d_sigma * d_sigma * Eigen::MatrixXd::Identity(3, 3);
  return P;
}

constexpr double kRelTol = 1e-12;   // a few hundred flops on O(1)-conditioned matrices

TEST(PositionFilter, PredictAndUpdateMatchTheTextbookFilter) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(seed);
    const double sigma_d = 50.0 * std::uniform_real_distribution<double>(0.01, 1.0)(rng);
    PositionFilter f(sigma_d, 0.5, 10.0);
    const Eigen::Matrix3d R0 = randomSpd(rng, 1e-6);
    const Eigen::Vector3d p0 = randomVector(rng, 0.2);
    f.initialise(0, p0, R0);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(9);
    x.head(3) = p0;
    Eigen::MatrixXd P = initialCovariance(R0, 0.5, 10.0);
    std::int64_t utime = 0;
    for (int k = 0; k < 100; ++k) {
      const std::int64_t dt_us = 500 + 100 * (k % 7);   // uneven steps
      utime += dt_us;
      const Eigen::Vector3d a = randomVector(rng, 5.0);
      const Eigen::Matrix3d Qa = k % 3 == 0 ? Eigen::Matrix3d::Zero().eval() : randomSpd(rng, 0.1);
      const Reference ref(dt_us * 1e-6, sigma_d, Qa);
      f.predict(utime, a, Qa);
      x = ref.F * x + ref.G * a;
      P = ref.F * P * ref.F.transpose() + ref.Q;
      ASSERT_LE((f.covariance() - P).norm(), 1e-10 * P.norm()) << "seed " << seed << " predict " << k;
      ASSERT_LE((f.state() - x).norm(), kRelTol * (1.0 + x.norm())) << "seed " << seed << " predict " << k;

      const Eigen::Matrix3d R = randomSpd(rng, 1e-6);
      const Eigen::Vector3d z = x.head(3) + randomVector(rng, 1e-3);
      ASSERT_TRUE(f.update(z, R));
      const Eigen::MatrixXd S = ref.H * P * ref.H.transpose() + R;
      const Eigen::MatrixXd K = P * ref.H.transpose() * S.inverse();
      x = x + K * (z - ref.H * x);
      P = (Eigen::MatrixXd::Identity(9, 9) - K * ref.H) * P;
      P = 0.5 * (P + P.transpose()).eval();
      ASSERT_LE((f.covariance() - P).norm(), 1e-9 * P.norm()) << "seed " << seed << " update " << k;   // Joseph vs standard
      ASSERT_LE((f.state() - x).norm(), 1e-9 * (1.0 + x.norm())) << "seed " << seed << " update " << k;
    }
  }
}

TEST(PositionFilter, ChangedDisturbanceWalkIsUsedFromTheNextPrediction) {
  // The estimator lowers sigma_d for a softer robot (docs/model.md §10): each prediction
  // must use the sigma_d set before it, as the textbook filter with that sigma_d does.
  std::mt19937_64 rng(37);
  PositionFilter f(20.0, 0.5, 10.0);
  const Eigen::Matrix3d R0 = randomSpd(rng, 1e-6);
  f.initialise(0, Eigen::Vector3d(0.0, 0.0, -0.4), R0);
  Eigen::MatrixXd P = initialCovariance(R0, 0.5, 10.0);
  std::int64_t utime = 0;
  for (int k = 0; k < 50; ++k) {
    const double sigma_d = 20.0 / (1.0 + 0.05 * k);
    f.setDisturbanceWalk(sigma_d);
    EXPECT_EQ(f.disturbanceWalk(), sigma_d);
    utime += 1000;
    const Reference ref(1e-3, sigma_d, Eigen::Matrix3d::Zero());
    f.predict(utime);
    P = ref.F * P * ref.F.transpose() + ref.Q;
    ASSERT_LE((f.covariance() - P).norm(), 1e-10 * P.norm()) << "predict " << k;
  }
  f.setDisturbanceWalk(0.0);   // refused: the filter keeps its last valid sigma_d
  f.setDisturbanceWalk(std::nan(""));
  EXPECT_EQ(f.disturbanceWalk(), 20.0 / (1.0 + 0.05 * 49));
}

TEST(PositionFilter, FollowsAnAccelerationGivenAsInputWithoutLag) {
  // A platform on a 2 Hz, 5 m/s^2 oscillation (faster than the fixes alone could follow at
  // this walk) with its acceleration as the input: the velocity is right at once, and d
  // stays near 0. The fixes are nearly exact.
  PositionFilter f(1.0, 1.0, 1.0);
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 1e-12;
  const Eigen::Vector3d amp(5.0, -2.0, 1.0);
  const double w = 2.0 * M_PI * 2.0;
  const auto accel = [&](double t) -> Eigen::Vector3d { return amp * std::sin(w * t); };
  const auto velocity = [&](double t) -> Eigen::Vector3d { return amp * (1.0 - std::cos(w * t)) / w; };
  const auto position = [&](double t) -> Eigen::Vector3d { return amp * (t / w - std::sin(w * t) / (w * w)); };
  f.initialise(0, position(0.0), R);
  double worst_v = 0.0;
  for (int k = 1; k <= 2000; ++k) {
    const double t0 = (k - 1) * 1e-3, t1 = k * 1e-3;
    f.predict(k * 1000, 0.5 * (accel(t0) + accel(t1)), Eigen::Matrix3d::Zero());   // the interval's mean (trapezoid)
    ASSERT_TRUE(f.update(position(t1), R));
    if (k > 100) worst_v = std::max(worst_v, (f.velocity() - velocity(t1)).norm());
  }
  EXPECT_LE(worst_v, 2e-4);   // 0.05 % of the 0.4 m/s peak speed (the trapezoid's error)
  EXPECT_LE(f.disturbance().norm(), 0.05);
}

TEST(PositionFilter, LearnsAConstantAccelerationTheInputMisses) {
  // An external force the tensions do not see: d converges to it, and the velocity is
  // unbiased (the filter without d would lag it by a constant).
  PositionFilter f(20.0, 1.0, 10.0);
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 1e-10;
  const Eigen::Vector3d d(10.0, 0.0, -3.0);
  f.initialise(0, Eigen::Vector3d::Zero(), R);
  for (int k = 1; k <= 1000; ++k) {
    const double t = k * 1e-3;
    f.predict(k * 1000, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero());
    ASSERT_TRUE(f.update(0.5 * d * t * t, R));
  }
  EXPECT_LE((f.disturbance() - d).norm(), 1e-3 * d.norm());
  EXPECT_LE((f.velocity() - d * 1.0).norm(), 1e-4 * d.norm());
}

TEST(PositionFilter, TracksConstantVelocityExactly) {
  PositionFilter f(1.0, 1.0, 1.0);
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
  // Simulate the modelled process itself (the discrete noise drawn from Q, the input measured
  // with noise of covariance Qa), measure it with noise of covariance R, and check the
  // normalised estimation error squared: E[NEES] = 9 for the 9-state filter.
  std::mt19937_64 rng(37);
  std::normal_distribution<double> n(0.0, 1.0);
  const double sigma_d = 20.0, dt = 1e-3;
  const Eigen::Matrix3d Qa = Eigen::Vector3d(0.04, 0.09, 0.01).asDiagonal();
  const Eigen::Matrix3d R = Eigen::Vector3d(4e-12, 9e-12, 1e-12).asDiagonal();
  const Reference ref(dt, sigma_d, Qa);
  // The input noise enters as G times the noise of the measured input: Q holds it already.
  const Eigen::MatrixXd L = ref.Q.llt().matrixL();
  const Eigen::Vector3d r_sd = R.diagonal().cwiseSqrt();
  double nees_sum = 0.0;
  int count = 0;
  for (int run = 0; run < 40; ++run) {
    PositionFilter f(sigma_d, 1.0, 1.0);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(9);
    for (int i = 3; i < 9; ++i) x[i] = n(rng);   // v, d ~ N(0, 1): the prior
    for (int k = 0; k < 400; ++k) {
      const Eigen::Vector3d a_true = 3.0 * Eigen::Vector3d(std::sin(0.01 * k), std::cos(0.02 * k), 1.0);
      if (k > 0) {
        Eigen::VectorXd w(9);
        for (int i = 0; i < 9; ++i) w[i] = n(rng);
        x = ref.F * x + ref.G * a_true + L * w;
      }
      const Eigen::Vector3d z = x.head(3) + Eigen::Vector3d(r_sd.x() * n(rng), r_sd.y() * n(rng), r_sd.z() * n(rng));
      if (k == 0) {
        f.initialise(0, z, R);
      } else {
        f.predict(k * 1000, a_true, Qa);
        ASSERT_TRUE(f.update(z, R));
      }
      if (k >= 50) {
        const PositionFilter::Vector9d e = f.state() - PositionFilter::Vector9d(x);
        nees_sum += e.dot(f.covariance().ldlt().solve(e));
        ++count;
      }
    }
  }
  const double mean_nees = nees_sum / count;
  EXPECT_GT(mean_nees, 8.1);   // 9 +- 10 %: 14000 correlated samples
  EXPECT_LT(mean_nees, 9.9);
}

TEST(PositionFilter, RefusesBadInputs) {
  EXPECT_THROW(PositionFilter(0.0, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(PositionFilter(1.0, -1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(PositionFilter(1.0, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(PositionFilter(std::nan(""), 1.0, 1.0), std::invalid_argument);
  PositionFilter f(1.0, 1.0, 1.0);
  EXPECT_FALSE(f.update(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity()));   // not initialised
  f.initialise(0, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * 1e-6);
  const PositionFilter::Vector9d x = f.state();
  EXPECT_FALSE(f.update(Eigen::Vector3d::Zero(), -Eigen::Matrix3d::Identity()));   // S not positive definite
  EXPECT_FALSE(f.update(Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Matrix3d::Identity() * 1e-6));
  EXPECT_EQ(f.state(), x);   // unchanged
  f.predict(-5);             // earlier than the state: no change
  EXPECT_EQ(f.utime(), 0);
}

}  // namespace
}  // namespace lcdr::estimation
