#include "lcdr/model/robot_model.h"
#include "lcdr/testing/workspace.h"

#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace lcdr::model {
namespace {

using lcdr::testing::randomWorkspacePoint;

class ModelTest : public ::testing::Test {
 protected:
  ModelTest() : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)), model_(config_.robot) {}

  config::LcdrConfig config_;
  RobotModel model_;
};

TEST_F(ModelTest, SizesFollowTheConfig) {
  EXPECT_EQ(model_.numCables(), 9);
  EXPECT_EQ(model_.numWinches(), 6);
  EXPECT_EQ(model_.winchCables()[0], (std::vector<int>{0, 1}));
  EXPECT_EQ(model_.winchCables()[5], (std::vector<int>{8}));
}

TEST_F(ModelTest, InverseKinematicsByHandAtTheCircleStart) {
  // p = (0, 0, -0.4): upper pair i has l = p + c e_i - r e_i (Eq. 3), |l|^2 = 0.262^2 + 0.4^2;
  // lower cable j: l = p + c e_j - R e_j + (0, 0, 0.99) (Eq. 7), |l|^2 = 0.602^2 + 0.59^2.
  const InverseKinematics ik = model_.inverseKinematics(Eigen::Vector3d(0, 0, -0.4));
  constexpr double kTol = 1e-12;   // lengths ~0.5 m, a handful of flops
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(ik.cable_lengths_m[k], std::hypot(0.262, 0.4), kTol) << k;
  for (int k = 6; k < 9; ++k) EXPECT_NEAR(ik.cable_lengths_m[k], std::hypot(0.602, 0.59), kTol) << k;
  for (int w = 0; w < 3; ++w) EXPECT_NEAR(ik.winch_lengths_m[w], std::hypot(0.262, 0.4), kTol);
  // E_k points from the base towards the platform: down for upper, up for lower cables.
  for (int k = 0; k < 6; ++k) EXPECT_LT(ik.unit_vectors(2, k), 0.0);
  for (int k = 6; k < 9; ++k) EXPECT_GT(ik.unit_vectors(2, k), 0.0);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(ik.unit_vectors.col(k).norm(), 1.0, kTol);
  // The two cables of a pair are parallel and of equal length (the parallelogram).
  for (int pair = 0; pair < 3; ++pair) {
    EXPECT_NEAR((ik.unit_vectors.col(2 * pair) - ik.unit_vectors.col(2 * pair + 1)).norm(), 0.0, kTol);
  }
}

TEST_F(ModelTest, ForwardOfInverseIsIdentityOverTheWorkspace) {
  std::mt19937_64 rng(20261212);
  constexpr int kCases = 20000;
  constexpr double kTol = 1e-9;   // m; trilateration of ~0.5 m lengths loses a few digits
  Eigen::VectorXd lengths;
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
    model_.winchLengths(p, lengths);
    // Start-up rule: the solution below the plane of the anchors.
    const ForwardKinematics fk = model_.forwardKinematics(lengths);
    ASSERT_EQ(fk.status, FkStatus::kOk) << p.transpose();
    ASSERT_NEAR((fk.p_OM - p).norm(), 0.0, kTol) << p.transpose();
    EXPECT_LT(fk.residual_rms_m, kTol);
    // Tracking rule: the solution nearer the previous estimate.
    const Eigen::Vector3d near = p + Eigen::Vector3d(0.01, -0.02, 0.015);
    const ForwardKinematics fk2 = model_.forwardKinematics(lengths, &near);
    ASSERT_EQ(fk2.status, FkStatus::kOk);
    ASSERT_NEAR((fk2.p_OM - p).norm(), 0.0, kTol);
  }
}

TEST_F(ModelTest, ForwardKinematicsPicksTheMirrorNearestThePreviousEstimate) {
  const Eigen::Vector3d p(0.05, -0.03, -0.4);
  Eigen::VectorXd lengths;
  model_.winchLengths(p, lengths);
  const Eigen::Vector3d mirror_near(0.05, -0.03, 0.4);   // above the top plate
  const ForwardKinematics fk = model_.forwardKinematics(lengths, &mirror_near);
  ASSERT_EQ(fk.status, FkStatus::kOk);
  EXPECT_NEAR((fk.p_OM - Eigen::Vector3d(0.05, -0.03, 0.4)).norm(), 0.0, 1e-9);
  // The mirror does not explain the lower cables: the residual shows it.
  EXPECT_GT(fk.residual_rms_m, 0.1);
}

TEST_F(ModelTest, ForwardKinematicsFailsClearlyOnBadLengths) {
  Eigen::VectorXd lengths;
  model_.winchLengths(Eigen::Vector3d(0, 0, -0.4), lengths);
  Eigen::VectorXd inconsistent = lengths;
  inconsistent[0] = 0.05;   // shorter than the distance to the plane's sphere intersection
  inconsistent[1] = 1.5;
  const ForwardKinematics bad = model_.forwardKinematics(inconsistent);
  EXPECT_EQ(bad.status, FkStatus::kInconsistent);
  EXPECT_GT(bad.inconsistency_m2, 0.0);

  Eigen::VectorXd nan = lengths;
  nan[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(model_.forwardKinematics(nan).status, FkStatus::kInvalidInput);
  Eigen::VectorXd negative = lengths;
  negative[1] = -0.3;
  EXPECT_EQ(model_.forwardKinematics(negative).status, FkStatus::kInvalidInput);
  EXPECT_EQ(model_.forwardKinematics(Eigen::VectorXd::Ones(5)).status, FkStatus::kInvalidInput);
  EXPECT_STREQ(toString(FkStatus::kInconsistent), "inconsistent");
}

TEST_F(ModelTest, WrenchMatrixMatchesANumericalForceAndMomentBalance) {
  // Independent check: sum the cable forces f_k = t_k (a_k - q_k)/|a_k - q_k| applied at
  // the attachment points q_k = p + b_k and their moments about O, then move the
  // moment to M. W t must give the same wrench.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> tension(0.0, 500.0);
  constexpr double kTol = 1e-10;   // N, N m; forces ~1e3 N
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
    Eigen::VectorXd t(9);
    for (int k = 0; k < 9; ++k) t[k] = tension(rng);
    Eigen::Vector3d force = Eigen::Vector3d::Zero(), moment_O = Eigen::Vector3d::Zero();
    for (int k = 0; k < 9; ++k) {
      const Eigen::Vector3d q = p + config_.robot.cables[k].p_MB;
      const Eigen::Vector3d towards_anchor = config_.robot.cables[k].p_OA - q;
      const Eigen::Vector3d f = t[k] * towards_anchor / towards_anchor.norm();
      force += f;
      moment_O += q.cross(f);
    }
    const Eigen::Vector3d moment_M = moment_O - p.cross(force);
    const Vector6d wrench = model_.wrenchMatrix(p) * t;
    EXPECT_NEAR((wrench.head<3>() - force).norm(), 0.0, kTol);
    EXPECT_NEAR((wrench.tail<3>() - moment_M).norm(), 0.0, kTol);
    EXPECT_NEAR((model_.cableWrench(p, Eigen::Matrix3d::Identity(), t) - wrench).norm(), 0.0, kTol);
  }
}

TEST_F(ModelTest, RequiredWrenchAtRestCarriesTheWeight) {
  // Eq. 16 at rest: the cables carry m g upwards, no moment (r_g = 0).
  const Vector6d w = model_.requiredWrench(Eigen::Vector3d::Zero());
  EXPECT_NEAR((w - (Vector6d() << 0, 0, 19.62, 0, 0, 0).finished()).norm(), 0.0, 1e-12);
  // An external force along +x must be balanced by the cables pulling along -x.
  const Vector6d wf = model_.requiredWrench(Eigen::Vector3d::Zero(), Eigen::Vector3d(5, 0, 0));
  EXPECT_DOUBLE_EQ(wf[0], -5.0);
  // Acceleration: m a more.
  const Vector6d wa = model_.requiredWrench(Eigen::Vector3d(1, 2, 3));
  EXPECT_DOUBLE_EQ(wa[1], 4.0);
  EXPECT_DOUBLE_EQ(wa[2], 2.0 * (3.0 + 9.81));
}

TEST_F(ModelTest, WinchLengthJacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(11);
  constexpr double kStep = 1e-6;   // m; central differences, error ~ h^2 |L'''| ~ 1e-12
  constexpr double kTol = 1e-8;    // rounding ~ 1e-16 / 1e-6 = 1e-10, with margin
  Eigen::MatrixX3d J;
  Eigen::VectorXd lp, lm;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
    model_.winchLengthJacobian(p, J);
    for (int a = 0; a < 3; ++a) {
      model_.winchLengths(p + kStep * Eigen::Vector3d::Unit(a), lp);
      model_.winchLengths(p - kStep * Eigen::Vector3d::Unit(a), lm);
      const Eigen::VectorXd fd = (lp - lm) / (2 * kStep);
      EXPECT_NEAR((J.col(a) - fd).cwiseAbs().maxCoeff(), 0.0, kTol);
    }
  }
}

TEST_F(ModelTest, CableWrenchDerivativeMatchesFiniteDifferences) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> tension(20.0, 300.0);
  constexpr double kStep = 1e-6;   // m and rad
  constexpr double kTol = 2e-5;    // N/m; entries ~1e3, rounding ~1e-13 / 1e-6 * 1e3
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
    Eigen::VectorXd t(9);
    for (int k = 0; k < 9; ++k) t[k] = tension(rng);
    const Matrix6d D = model_.cableWrenchDerivative(p, t);
    for (int a = 0; a < 6; ++a) {
      Eigen::Vector3d dp = Eigen::Vector3d::Zero(), dphi = Eigen::Vector3d::Zero();
      (a < 3 ? dp : dphi)[a % 3] = kStep;
      const Vector6d plus = model_.cableWrench(p + dp, rotationOf(dphi), t);
      const Vector6d minus = model_.cableWrench(p - dp, rotationOf(-dphi), t);
      const Vector6d fd = (plus - minus) / (2 * kStep);
      EXPECT_NEAR((D.col(a) - fd).cwiseAbs().maxCoeff(), 0.0, kTol) << "column " << a;
    }
  }
}

TEST_F(ModelTest, GeometricStiffnessAtTheStaticHoldMatchesTheModelDocument) {
  // docs/model.md §5: at (0, 0, -0.4) with 20 N in the upper and 38.461 N in the lower
  // cables, the stiffness -d(wrench)/d(pose) is about 315, 315, 145 N/m and
  // 8.4, 8.4, 19.5 N m/rad, and positive definite.
  Eigen::VectorXd t(9);
  t << 20, 20, 20, 20, 20, 20, 38.461, 38.461, 38.461;
  const Matrix6d K = -model_.cableWrenchDerivative(Eigen::Vector3d(0, 0, -0.4), t);
  const double expected[6] = {315, 315, 145, 8.4, 8.4, 19.5};
  const double tolerance[6] = {1, 1, 1, 0.05, 0.05, 0.05};   // the document rounds
  for (int a = 0; a < 6; ++a) EXPECT_NEAR(K(a, a), expected[a], tolerance[a]) << a;
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(0.5 * (K + K.transpose()));
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
}

TEST_F(ModelTest, WinchTensionsSumEachPair) {
  Eigen::VectorXd t(9), tw;
  t << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  model_.winchTensions(t, tw);
  ASSERT_EQ(tw.size(), 6);
  EXPECT_EQ(tw, (Eigen::VectorXd(6) << 3, 7, 11, 7, 8, 9).finished());
}

}  // namespace
}  // namespace lcdr::model
