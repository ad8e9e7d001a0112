// The general pair model (docs/model.md §15): a drum's cables off an exact parallelogram,
// as a survey measures them. Every check is against an independent computation from the
// cable vectors, over seeded random geometries (anchors perturbed by up to 1 mm and
// attachment points by up to 0.33 mm per coordinate) and random positions in the workspace box.
#include <random>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>
#include <gtest/gtest.h>

#include "lcdr/model/robot_model.h"
#include "lcdr/testing/workspace.h"

namespace lcdr::model {
namespace {

using lcdr::testing::randomWorkspacePoint;

constexpr int kGeometries = 20;
constexpr int kPointsPerGeometry = 25;
constexpr double kPerturbationM = 0.001;

class SurveyedTest : public ::testing::Test {
 protected:
  SurveyedTest() : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)) {}

  // A random surveyed geometry: every anchor moved by up to 1 mm and every attachment point
  // by up to 0.33 mm per coordinate (a pair up to ~4 mm off a parallelogram), drawn again
  // until it turns the platform by at most what validation accepts (0.15 rad) at the box's
  // corners, as libs/config checks it.
  config::RobotConfig surveyed(std::mt19937_64& rng) const {
    std::uniform_real_distribution<double> d(-kPerturbationM, kPerturbationM);
    for (;;) {
      config::RobotConfig robot = config_.robot;
      for (auto& c : robot.cables) {
        for (int i = 0; i < 3; ++i) {
          c.p_OA[i] += d(rng);
          c.p_MB[i] += d(rng) / 3.0;
        }
      }
      const RobotModel model(robot);
      double worst = 0.0;
      for (int corner = 0; corner < 8; ++corner) {
        Eigen::Vector3d p;
        for (int j = 0; j < 3; ++j) {
          p[j] = ((corner >> j) & 1) ? config_.limits.workspace_max_m[j] : config_.limits.workspace_min_m[j];
        }
        worst = std::max(worst, Eigen::AngleAxisd(model.platformRotation(p)).angle());
      }
      if (worst <= 0.15) return robot;
    }
  }

  config::LcdrConfig config_;
};

// Cable vector l_k at an explicit pose, from the geometry alone.
Eigen::Vector3d cableVector(const config::RobotConfig& robot, int k, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  const auto& c = robot.cables[static_cast<std::size_t>(k)];
  return p + R * c.p_MB - c.p_OA;
}

// An independent solve of the whole rigid-body problem: given the winch lengths s_w, find
// (p, phi) such that every cable's length is s_w + delta_k (9 equations, 6 unknowns), by
// Gauss-Newton with a numerical Jacobian from the level pose at the box centre.
void referencePose(const config::RobotConfig& robot, const Eigen::VectorXd& delta, const Eigen::VectorXd& s,
                   const Eigen::Vector3d& p_start, Eigen::Vector3d& p, Eigen::Matrix3d& R) {
  const int m = static_cast<int>(robot.cables.size());
  Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
  x.head<3>() = p_start;
  const auto residual = [&](const Eigen::Matrix<double, 6, 1>& q) {
    Eigen::VectorXd r(m);
    const Eigen::Matrix3d Rq = rotationOf(q.tail<3>());
    for (int k = 0; k < m; ++k) {
      r[k] = cableVector(robot, k, q.head<3>(), Rq).norm() -
             (s[robot.cables[static_cast<std::size_t>(k)].winch] + delta[k]);
    }
    return r;
  };
  for (int it = 0; it < 30; ++it) {
    const Eigen::VectorXd r = residual(x);
    Eigen::MatrixXd J(m, 6);
    for (int j = 0; j < 6; ++j) {
      constexpr double h = 1e-7;
      Eigen::Matrix<double, 6, 1> xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      J.col(j) = (residual(xp) - residual(xm)) / (2.0 * h);
    }
    const Eigen::Matrix<double, 6, 1> step = J.colPivHouseholderQr().solve(r);
    x -= step;
    if (step.norm() < 1e-14) break;
  }
  p = x.head<3>();
  R = rotationOf(x.tail<3>());
}

TEST_F(SurveyedTest, TheShippedGeometryIsTheExactParallelogram) {
  const RobotModel model(config_.robot);
  EXPECT_TRUE(model.isParallelogram());
  EXPECT_EQ(model.cableLengthOffsets().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(model.platformRotation(Eigen::Vector3d(0.1, -0.1, -0.5)), Eigen::Matrix3d::Identity());
}

TEST_F(SurveyedTest, ParallelogramKeepsTheClosedFormsBitForBit) {
  // The fast path: today's formulas, evaluated here from the geometry.
  const RobotModel model(config_.robot);
  std::mt19937_64 rng(11);
  InverseKinematics ik;
  Matrix6Xd W;
  Eigen::MatrixX3d J;
  for (int n = 0; n < 200; ++n) {
    const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
    model.inverseKinematics(p, ik);
    model.wrenchMatrix(p, W);
    model.winchLengthJacobian(p, J);
    EXPECT_EQ(ik.R_OM, Eigen::Matrix3d::Identity());
    for (int w = 0; w < model.numWinches(); ++w) {
      const auto& cables = model.winchCables()[static_cast<std::size_t>(w)];
      double sum = 0.0;
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      for (int k : cables) {
        const Eigen::Vector3d l = p + model.attachments().col(k) - model.anchors().col(k);
        sum += l.norm();
        e += l.normalized();
        EXPECT_EQ(ik.cable_lengths_m[k], l.norm());
        const Eigen::Vector3d u = -l.normalized();
        EXPECT_EQ(W.col(k).head<3>(), u);
        EXPECT_EQ(W.col(k).tail<3>(), Eigen::Vector3d(model.attachments().col(k)).cross(u));
      }
      const double n_c = static_cast<double>(cables.size());
      EXPECT_EQ(ik.winch_lengths_m[w], sum / n_c);
      EXPECT_EQ(J.row(w), (e / n_c).transpose());
    }
  }
}

TEST_F(SurveyedTest, LevelAtTheLevelPositionAndDeltaGauge) {
  std::mt19937_64 rng(1);
  for (int g = 0; g < kGeometries; ++g) {
    const config::RobotConfig robot = surveyed(rng);
    const RobotModel model(robot);
    ASSERT_FALSE(model.isParallelogram());
    // Gauge: a winch's first cable has delta = 0; the others are a few mm at most.
    for (const auto& cables : model.winchCables()) EXPECT_EQ(model.cableLengthOffsets()[cables.front()], 0.0);
    EXPECT_LT(model.cableLengthOffsets().cwiseAbs().maxCoeff(), 0.02);
    EXPECT_LT((model.platformRotation(robot.p_level) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  }
}

TEST_F(SurveyedTest, InverseKinematicsMeetsEveryCableWithOnePayOutPerWinch) {
  std::mt19937_64 rng(2);
  double max_angle = 0.0;
  for (int g = 0; g < kGeometries; ++g) {
    const config::RobotConfig robot = surveyed(rng);
    const RobotModel model(robot);
    const Eigen::VectorXd& delta = model.cableLengthOffsets();
    for (int n = 0; n < kPointsPerGeometry; ++n) {
      const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
      const InverseKinematics ik = model.inverseKinematics(p);
      // A proper rotation, and small.
      EXPECT_LT((ik.R_OM.transpose() * ik.R_OM - Eigen::Matrix3d::Identity()).norm(), 1e-14);
      EXPECT_NEAR(ik.R_OM.determinant(), 1.0, 1e-14);
      max_angle = std::max(max_angle, Eigen::AngleAxisd(ik.R_OM).angle());
      for (int k = 0; k < model.numCables(); ++k) {
        const Eigen::Vector3d l = cableVector(robot, k, p, ik.R_OM);
        const int w = robot.cables[static_cast<std::size_t>(k)].winch;
        // Every cable is its winch's one pay-out plus its own offset.
        EXPECT_NEAR(l.norm(), ik.winch_lengths_m[w] + delta[k], 1e-12) << "cable " << k;
        EXPECT_NEAR(ik.cable_lengths_m[k], l.norm(), 1e-15);
        EXPECT_LT((ik.unit_vectors.col(k) - l.normalized()).norm(), 1e-15);
      }
      Eigen::VectorXd s;
      model.winchLengths(p, s);
      EXPECT_LT((s - ik.winch_lengths_m).cwiseAbs().maxCoeff(), 1e-15);
    }
  }
  std::printf("largest platform rotation over the random surveyed geometries: %.3g mrad\n", 1e3 * max_angle);
  EXPECT_GT(max_angle, 1e-4);   // the perturbations do turn the platform
}

TEST_F(SurveyedTest, ForwardOfInverseAgreesWithAnIndependentRigidBodySolve) {
  std::mt19937_64 rng(3);
  for (int g = 0; g < kGeometries; ++g) {
    const config::RobotConfig robot = surveyed(rng);
    const RobotModel model(robot);
    for (int n = 0; n < kPointsPerGeometry; ++n) {
      const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
      const InverseKinematics ik = model.inverseKinematics(p);
      const ForwardKinematics fk = model.forwardKinematics(ik.winch_lengths_m);
      ASSERT_EQ(fk.status, FkStatus::kOk);
      EXPECT_LT((fk.p_OM - p).norm(), 1e-10) << "geometry " << g << " point " << n;
      EXPECT_LT(fk.residual_rms_m, 1e-12);
      // The reference: all 9 cable equations over (p, phi), from the box centre, level.
      Eigen::Vector3d p_ref;
      Eigen::Matrix3d R_ref;
      referencePose(robot, model.cableLengthOffsets(), ik.winch_lengths_m,
                    0.5 * (config_.limits.workspace_min_m + config_.limits.workspace_max_m), p_ref, R_ref);
      EXPECT_LT((p_ref - p).norm(), 1e-9);
      EXPECT_LT((R_ref - ik.R_OM).norm(), 1e-8);
    }
  }
}

TEST_F(SurveyedTest, WinchLengthJacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(5);
  double rotation_part = 0.0;
  for (int g = 0; g < kGeometries; ++g) {
    const RobotModel model(surveyed(rng));
    for (int n = 0; n < kPointsPerGeometry; ++n) {
      const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
      Eigen::MatrixX3d J;
      model.winchLengthJacobian(p, J);
      Eigen::MatrixX3d J_fd(model.numWinches(), 3);
      for (int j = 0; j < 3; ++j) {
        constexpr double h = 1e-5;
        Eigen::VectorXd sp, sm;
        model.winchLengths(p + h * Eigen::Vector3d::Unit(j), sp);
        model.winchLengths(p - h * Eigen::Vector3d::Unit(j), sm);
        J_fd.col(j) = (sp - sm) / (2.0 * h);
      }
      // The rotation is solved to 1e-13 m per pair constraint: over 2h that allows ~1e-8.
      EXPECT_LT((J - J_fd).cwiseAbs().maxCoeff(), 5e-8) << "geometry " << g << " point " << n;
      // dR/dp matters: without it (the mean E_k at R(p)) the Jacobian is off.
      const InverseKinematics ik = model.inverseKinematics(p);
      for (int w = 0; w < model.numWinches(); ++w) {
        Eigen::Vector3d e = Eigen::Vector3d::Zero();
        const auto& cables = model.winchCables()[static_cast<std::size_t>(w)];
        for (int k : cables) e += ik.unit_vectors.col(k) / static_cast<double>(cables.size());
        rotation_part = std::max(rotation_part, (J.row(w).transpose() - e).norm());
      }
    }
  }
  std::printf("largest rotation part of the winch-length Jacobian: %.3g\n", rotation_part);
  EXPECT_GT(rotation_part, 1e-6);
}

TEST_F(SurveyedTest, WrenchMatrixIsTheCablesWrenchAtTheRotatedPose) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> tension(20.0, 200.0);
  for (int g = 0; g < kGeometries; ++g) {
    const config::RobotConfig robot = surveyed(rng);
    const RobotModel model(robot);
    for (int n = 0; n < kPointsPerGeometry; ++n) {
      const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
      Eigen::VectorXd t(model.numCables());
      for (int k = 0; k < t.size(); ++k) t[k] = tension(rng);
      const Eigen::Matrix3d R = model.platformRotation(p);
      Vector6d expected = Vector6d::Zero();
      for (int k = 0; k < model.numCables(); ++k) {
        const Eigen::Vector3d l = cableVector(robot, k, p, R);
        const Eigen::Vector3d f = -t[k] * l / l.norm();   // pulls towards the anchor
        expected.head<3>() += f;
        expected.tail<3>() += (R * robot.cables[static_cast<std::size_t>(k)].p_MB).cross(f);
      }
      const Vector6d Wt = model.wrenchMatrix(p) * t;
      EXPECT_LT((Wt - expected).cwiseAbs().maxCoeff(), 1e-10);
      EXPECT_LT((model.cableWrench(p, R, t) - expected).cwiseAbs().maxCoeff(), 1e-10);
    }
  }
}

TEST_F(SurveyedTest, CableWrenchDerivativeAtTheRotatedPoseMatchesCentralDifferences) {
  std::mt19937_64 rng(7);
  for (int g = 0; g < 5; ++g) {
    const RobotModel model(surveyed(rng));
    for (int n = 0; n < 5; ++n) {
      const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
      const Eigen::VectorXd t = Eigen::VectorXd::Constant(model.numCables(), 50.0);
      const Eigen::Matrix3d R = model.platformRotation(p);
      const Matrix6d D = model.cableWrenchDerivative(p, t);
      constexpr double h = 1e-6;
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector3d e = Eigen::Vector3d::Unit(j);
        const Vector6d dp = (model.cableWrench(p + h * e, R, t) - model.cableWrench(p - h * e, R, t)) / (2.0 * h);
        const Vector6d dphi =
            (model.cableWrench(p, rotationOf(h * e) * R, t) - model.cableWrench(p, rotationOf(-h * e) * R, t)) / (2.0 * h);
        EXPECT_LT((D.col(j) - dp).cwiseAbs().maxCoeff(), 1e-4);
        EXPECT_LT((D.col(3 + j) - dphi).cwiseAbs().maxCoeff(), 1e-4);
      }
    }
  }
}

TEST_F(SurveyedTest, ExplicitLengthOffsetsOverrideTheLevelPosition) {
  // Given offsets (a survey of the cables' lengths) are used as given: level then where they
  // say, which for an exact parallelogram with delta = 0 is everywhere.
  config::RobotConfig robot = config_.robot;
  robot.cables[1].has_length_offset = true;
  robot.cables[1].length_offset_m = 0.0;
  EXPECT_TRUE(RobotModel(robot).isParallelogram());
  robot.cables[1].length_offset_m = 0.001;   // 1 mm: the pair must turn everywhere
  const RobotModel turned(robot);
  EXPECT_FALSE(turned.isParallelogram());
  EXPECT_EQ(turned.cableLengthOffsets()[1], 0.001);
  const InverseKinematics ik = turned.inverseKinematics(Eigen::Vector3d(0.0, 0.0, -0.4));
  EXPECT_GT(Eigen::AngleAxisd(ik.R_OM).angle(), 1e-3);
  EXPECT_NEAR(ik.cable_lengths_m[1] - ik.cable_lengths_m[0], 0.001, 1e-12);
}

}  // namespace
}  // namespace lcdr::model
