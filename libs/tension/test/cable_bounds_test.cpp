#include "lcdr/tension/cable_bounds.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/testing/workspace.h"

namespace lcdr::tension {
namespace {

using lcdr::testing::randomWorkspacePoint;

using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;

class CableBoundsTest : public ::testing::Test {
 protected:
  CableBoundsTest() : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)), model_(config_.robot) {}

  Eigen::Vector3d weight() const { return model_.massKg() * model_.gravity(); }

  config::LcdrConfig config_;
  model::RobotModel model_;
};

// The reference: the true tensions when the centre of mass is dr off the model, found as the
// whole static problem, not through the pairs' moment arms. The controller fixes each winch's
// sum and the lower cables; the true t' must balance the true wrench (W t' = w with the moment
// of the offset weight) with those sums. Stacked as one 12 x 9 linear system and solved by QR.
Eigen::VectorXd trueTensions(const model::RobotModel& model, const Matrix6Xd& W, const Eigen::VectorXd& t,
                             const Eigen::Vector3d& dr) {
  const int m = model.numCables(), n_w = model.numWinches();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6 + n_w, m);
  Eigen::VectorXd b(6 + n_w);
  A.topRows(6) = W;
  b.head<6>() = W * t;
  b.segment<3>(3) -= dr.cross(model.massKg() * model.gravity());   // the extra moment the cables must hold
  for (int w = 0; w < n_w; ++w) {
    double sum = 0.0;
    for (const int k : model.winchCables()[static_cast<std::size_t>(w)]) {
      A(6 + w, k) = 1.0;
      sum += t[k];
    }
    b[6 + w] = sum;
  }
  const Eigen::VectorXd t_true = A.colPivHouseholderQr().solve(b);
  EXPECT_LE((A * t_true - b).norm(), 1e-9) << "the offset moment must be carried by the pairs' splits alone";
  return t_true;
}

TEST_F(CableBoundsTest, MarginBoundsTheSplitShiftOfEveryOffsetWithinTheRadiusAndIsTight) {
  constexpr double kRadius = 0.01;
  CableBounds bounds(model_.numCables(), model_.winchCables(), 20.0, 2000.0, weight(), kRadius);
  TensionSolver solver(model_.numCables(), 20.0, 2000.0);
  std::mt19937_64 rng(20261217);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> u01;
  int used = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
    const Matrix6Xd W = model_.wrenchMatrix(p);
    Eigen::VectorXd t;
    // Corners of the box can hold no static balance within the limits: nothing to bound there.
    if (!solver.solve(W, model_.requiredWrench(Eigen::Vector3d::Zero()), t).ok()) continue;
    ++used;
    ASSERT_TRUE(bounds.update(W));
    Eigen::Vector3d worst = Eigen::Vector3d::Zero();
    for (int s = 0; s < 400; ++s) {
      Eigen::Vector3d dir(n01(rng), n01(rng), n01(rng));
      dir.normalize();
      // Mostly on the sphere (where the maximum is), some inside.
      const Eigen::Vector3d dr = kRadius * (s % 4 == 0 ? std::cbrt(u01(rng)) : 1.0) * dir;
      const Eigen::VectorXd shift = trueTensions(model_, W, t, dr) - t;
      int i = 0;
      for (const auto& cables : model_.winchCables()) {
        if (cables.size() != 2) continue;
        const double d = std::abs(shift[cables[0]]);
        EXPECT_NEAR(shift[cables[0]], -shift[cables[1]], 1e-9) << "a split moves tension within its pair";
        EXPECT_LE(d, bounds.pairMargins()[i] / CableBounds::kDynamicFactor + 1e-9) << "trial " << trial << " pair " << i;
        worst[i] = std::max(worst[i], d);
        ++i;
      }
      ASSERT_EQ(i, 3);
    }
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(worst[i], 0.97 * bounds.pairMargins()[i] / CableBounds::kDynamicFactor) << "trial " << trial << ": not tight";
    }
    // The pair cables' lower bound carries the margin; the single cables keep t_min.
    int i = 0;
    for (const auto& cables : model_.winchCables()) {
      for (const int k : cables) {
        const double expected = cables.size() == 2 ? 20.0 + bounds.pairMargins()[i] : 20.0;
        EXPECT_DOUBLE_EQ(bounds.lower()[k], expected);
        EXPECT_DOUBLE_EQ(bounds.upper()[k], 2000.0);
      }
      if (cables.size() == 2) ++i;
    }
  }
  EXPECT_GE(used, 150);
}

TEST_F(CableBoundsTest, TheLcdrMarginForTenMillimetresIsAFewNewtons) {
  // About 0.2 N m of moment (10 mm x 19.6 N) over pair spacings of 58 mm: ~3 N per pair,
  // twice that for the dynamic answer (docs/model.md §9, "Pair margins").
  CableBounds bounds(model_.numCables(), model_.winchCables(), 20.0, 2000.0, weight(), 0.01);
  ASSERT_TRUE(bounds.update(model_.wrenchMatrix(Eigen::Vector3d(0.0, 0.0, -0.45))));
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(bounds.pairMargins()[i], 4.0);
    EXPECT_LT(bounds.pairMargins()[i], 7.0);
  }
}

TEST_F(CableBoundsTest, WithoutUncertaintyTheBandIsTheLimits) {
  CableBounds bounds(model_.numCables(), model_.winchCables(), 20.0, 2000.0, weight(), 0.0);
  EXPECT_FALSE(bounds.active());
  EXPECT_TRUE(bounds.update(model_.wrenchMatrix(Eigen::Vector3d(0.1, -0.1, -0.5))));
  EXPECT_EQ(bounds.lower(), Eigen::VectorXd::Constant(model_.numCables(), 20.0));
  EXPECT_EQ(bounds.upper(), Eigen::VectorXd::Constant(model_.numCables(), 2000.0));
  EXPECT_EQ(bounds.pairMargins(), Eigen::Vector3d::Zero());
}

TEST_F(CableBoundsTest, ApplyGivesTheSolverThePoseBoundsOrLeavesItsOwn) {
  const Matrix6Xd W = model_.wrenchMatrix(Eigen::Vector3d(0.1, -0.1, -0.5));
  TensionSolver solver(model_.numCables(), 20.0, 2000.0);
  CableBounds with(model_.numCables(), model_.winchCables(), 20.0, 2000.0, weight(), 0.01);
  with.apply(W, solver);
  for (int k = 0; k < model_.numCables(); ++k) {
    EXPECT_EQ(solver.lowerBound(k), with.lower()[k]) << k;
    EXPECT_EQ(solver.upperBound(k), 2000.0) << k;
  }
  EXPECT_GT(with.lower().maxCoeff(), 24.0);   // the pair cables raised (a margin of 4..7 N)
  // Without uncertainty the solver's own band is left as it was, here a narrower one.
  TensionSolver own(model_.numCables(), 25.0, 1000.0);
  CableBounds without(model_.numCables(), model_.winchCables(), 20.0, 2000.0, weight(), 0.0);
  without.apply(W, own);
  for (int k = 0; k < model_.numCables(); ++k) {
    EXPECT_EQ(own.lowerBound(k), 25.0) << k;
    EXPECT_EQ(own.upperBound(k), 1000.0) << k;
  }
}

TEST_F(CableBoundsTest, TheMarginIsCappedAtHalfTheBand) {
  // A 5 cm uncertainty on a 20..30 N band: the margin cannot take more than 5 N.
  CableBounds bounds(model_.numCables(), model_.winchCables(), 20.0, 30.0, weight(), 0.05);
  ASSERT_TRUE(bounds.update(model_.wrenchMatrix(Eigen::Vector3d(0.0, 0.0, -0.45))));
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(bounds.pairMargins()[i], 5.0);
}

TEST_F(CableBoundsTest, RefusesWhatItCannotBound) {
  const int m = model_.numCables();
  // Four drums with two cables: the splits are not fixed by the moment balance alone.
  std::vector<std::vector<int>> four_pairs = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {8}};
  EXPECT_THROW(CableBounds(m, four_pairs, 20.0, 2000.0, weight(), 0.01), std::invalid_argument);
  EXPECT_NO_THROW(CableBounds(m, four_pairs, 20.0, 2000.0, weight(), 0.0));   // no margin asked
  std::vector<std::vector<int>> triple = {{0, 1, 2}, {3, 4}, {5, 6}, {7, 8}};
  EXPECT_THROW(CableBounds(m, triple, 20.0, 2000.0, weight(), 0.01), std::invalid_argument);
  EXPECT_THROW(CableBounds(m, {{0, 1}, {2, 3}, {4, 99}}, 20.0, 2000.0, weight(), 0.01), std::invalid_argument);
  EXPECT_THROW(CableBounds(m, model_.winchCables(), 20.0, 10.0, weight(), 0.01), std::invalid_argument);
  EXPECT_THROW(CableBounds(m, model_.winchCables(), 20.0, 2000.0, weight(), -0.01), std::invalid_argument);
  EXPECT_THROW(CableBounds(m, model_.winchCables(), 20.0, 2000.0, Eigen::Vector3d(0, 0, NAN), 0.01),
               std::invalid_argument);
}

TEST_F(CableBoundsTest, KeepsTheLastMarginWhereThePairsCannotCarryAMoment) {
  CableBounds bounds(model_.numCables(), model_.winchCables(), 20.0, 2000.0, weight(), 0.01);
  ASSERT_TRUE(bounds.update(model_.wrenchMatrix(Eigen::Vector3d(0.0, 0.0, -0.45))));
  const Eigen::Vector3d before = bounds.pairMargins();
  Matrix6Xd W = model_.wrenchMatrix(Eigen::Vector3d(0.0, 0.0, -0.45));
  for (const auto& cables : model_.winchCables()) {
    if (cables.size() == 2) W.col(cables[1]) = W.col(cables[0]);   // no moment arm left
  }
  EXPECT_FALSE(bounds.update(W));
  EXPECT_EQ(bounds.pairMargins(), before);
}

}  // namespace
}  // namespace lcdr::tension
