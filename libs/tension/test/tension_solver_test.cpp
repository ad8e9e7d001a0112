#include "lcdr/tension/tension_solver.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "lcdr/model/robot_model.h"
#include "reference_solver.h"
#include "lcdr/testing/workspace.h"

namespace lcdr::tension {
namespace {

using lcdr::testing::randomWorkspacePoint;

using testing::referenceSolve;
using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr double kAgreeTol = 1e-6;      // N: the agreement required of the two solvers
constexpr double kBalanceTol = 1e-9;    // |W t - w|, N: rounding of ~1e3 N sums

// Checks one solve against the reference and the invariants of a solution.
void expectMatchesReference(const Matrix6Xd& W, const Vector6d& w, const Eigen::VectorXd& lo,
                            const Eigen::VectorXd& hi, const Result& r, const Eigen::VectorXd& t,
                            const testing::ReferenceResult& ref, const std::string& what) {
  ASSERT_EQ(r.ok(), ref.feasible) << what << ": solver says " << toString(r.status);
  if (!ref.feasible) return;
  ASSERT_EQ(t.size(), W.cols());
  EXPECT_LE((t - ref.t).cwiseAbs().maxCoeff(), kAgreeTol) << what;
  EXPECT_LE((W * t - w).cwiseAbs().maxCoeff(), kBalanceTol * (1.0 + w.cwiseAbs().maxCoeff())) << what;
  for (int k = 0; k < W.cols(); ++k) {
    EXPECT_GE(t[k], lo[k]) << what;
    EXPECT_LE(t[k], hi[k]) << what;
    if (r.at_min_mask & (1u << k)) {
      EXPECT_EQ(t[k], lo[k]) << what;
    }
    if (r.at_max_mask & (1u << k)) {
      EXPECT_EQ(t[k], hi[k]) << what;
    }
  }
}

class TensionTest : public ::testing::Test {
 protected:
  TensionTest() : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)), model_(config_.robot) {}

  config::LcdrConfig config_;
  model::RobotModel model_;
};

TEST_F(TensionTest, StaticHoldAtTheCircleStartMatchesTheModelDocument) {
  // docs/model.md §5: at (0, 0, -0.4) at rest with t_min = 20 N the minimum-norm
  // tensions are 20 N in each upper cable and 38.461 N in each lower cable.
  TensionSolver solver(9, 20.0, 2000.0);
  Eigen::VectorXd t;
  const Result r = solver.solve(model_.wrenchMatrix(Eigen::Vector3d(0, 0, -0.4)),
                                model_.requiredWrench(Eigen::Vector3d::Zero()), t);
  ASSERT_TRUE(r.ok());
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(t[k], 20.0, 1e-9) << k;
  for (int k = 6; k < 9; ++k) EXPECT_NEAR(t[k], 38.461, 1e-3) << k;   // the document rounds
  EXPECT_EQ(r.at_min_mask, 0b111111u);
  EXPECT_EQ(r.at_max_mask, 0u);
  EXPECT_FALSE(r.saturated());
}

// The main proof: >= 20,000 random poses x wrenches x bounds on the LCDR, feasible,
// saturated and infeasible, cold and warm-started, against the enumeration reference.
TEST_F(TensionTest, AgreesWithEnumerationOnRandomLcdrProblems) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  constexpr int kCases = 24000;
  TensionSolver warm(9, 20.0, 2000.0);   // warm-started from the previous (unrelated) case
  int feasible = 0, infeasible = 0, saturated = 0, warm_used = 0;
  for (int i = 0; i < kCases; ++i) {
    // Three regimes: per-cable bounds, some tight, with moderate loads (upper bounds
    // active); the robot's own bounds with loads from easy to impossible; and uniform
    // bounds anywhere in between.
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    Eigen::VectorXd lo = Eigen::VectorXd::Constant(9, 20.0), hi = Eigen::VectorXd::Constant(9, 2000.0);
    double load = 1.0;
    switch (i % 3) {
      case 0:
        for (int k = 0; k < 9; ++k) {
          lo[k] = 20.0 * u01(rng);
          hi[k] = lo[k] + (u01(rng) < 0.3 ? 5.0 + 30.0 * u01(rng) : 2000.0);
        }
        load = 0.3;
        break;
      case 1: load = 2.0 * u01(rng); break;
      default: {
        const double t_min = 60.0 * u01(rng);
        lo.setConstant(t_min);
        hi.setConstant(t_min + 20.0 + 1500.0 * u01(rng));
        load = u01(rng);
        break;
      }
    }
    TensionSolver cold(9, 0.0, 1.0);
    cold.setBounds(lo, hi);
    warm.setBounds(lo, hi);
    // Regime 0 stays near the paper's circle, where the robot is well inside its
    // tension-feasible workspace; the others roam the whole box and beyond.
    const Eigen::Vector3d p = (i % 3 == 0)
        ? Eigen::Vector3d(-0.1 + 0.15 * unit(rng), 0.12 * unit(rng), -0.4 + 0.15 * unit(rng))
        : randomWorkspacePoint(config_, rng, 0.05);
    // At load 1: accelerations up to 20 m/s^2, forces up to 60 N, torques up to 3 N m.
    const Eigen::Vector3d a = load * 20.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    const Eigen::Vector3d f = load * 60.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    const Eigen::Vector3d tau = load * 3.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    const Matrix6Xd W = model_.wrenchMatrix(p);
    const Vector6d w = model_.requiredWrench(a, f, tau);
    const auto ref = referenceSolve(W, w, lo, hi);

    Eigen::VectorXd t_cold, t_warm;
    const Result rc = cold.solve(W, w, t_cold);
    const Result rw = warm.solve(W, w, t_warm);
    const std::string what = "case " + std::to_string(i);
    expectMatchesReference(W, w, lo, hi, rc, t_cold, ref, what + " cold");
    expectMatchesReference(W, w, lo, hi, rw, t_warm, ref, what + " warm");
    if (HasFatalFailure() || HasFailure()) return;
    feasible += ref.feasible;
    infeasible += !ref.feasible;
    saturated += rc.saturated();
    warm_used += rw.warm_started;
  }
  // The sample must exercise every regime, or the test proves little.
  EXPECT_GT(feasible, kCases / 5);
  EXPECT_GT(infeasible, kCases / 10);
  EXPECT_GT(saturated, kCases / 50);
  EXPECT_GT(warm_used, 0);
  std::printf("feasible %d, infeasible %d, saturated %d, warm starts used %d\n", feasible,
              infeasible, saturated, warm_used);
}

// The solver is written for any cable count: random dense W (m = 7..10), random bounds.
TEST_F(TensionTest, AgreesWithEnumerationOnRandomGeneralProblems) {
  std::mt19937_64 rng(33);
  std::normal_distribution<double> normal(0.0, 1.0);
  int feasible = 0, infeasible = 0;
  for (int i = 0; i < 4000; ++i) {
    const int m = 7 + i % 4;
    Matrix6Xd W(6, m);
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < m; ++c) W(r, c) = normal(rng);
    // A wrench reachable with positive tensions half of the time.
    Eigen::VectorXd t_gen(m);
    for (int k = 0; k < m; ++k) t_gen[k] = 10.0 + 40.0 * std::abs(normal(rng));
    Vector6d w = W * t_gen;
    if (i % 2 == 1) {
      for (int r = 0; r < 6; ++r) w[r] += 60.0 * normal(rng);
    }
    const Eigen::VectorXd lo = Eigen::VectorXd::Constant(m, 5.0);
    const Eigen::VectorXd hi = Eigen::VectorXd::Constant(m, 80.0 + (i % 3) * 40.0);
    TensionSolver solver(m, 5.0, hi[0]);
    Eigen::VectorXd t;
    const Result r = solver.solve(W, w, t);
    const auto ref = referenceSolve(W, w, lo, hi);
    expectMatchesReference(W, w, lo, hi, r, t, ref, "general case " + std::to_string(i));
    if (HasFailure()) return;
    feasible += ref.feasible;
    infeasible += !ref.feasible;
  }
  EXPECT_GT(feasible, 500);
  EXPECT_GT(infeasible, 500);
}

TEST_F(TensionTest, WarmStartAlongTheCircleAgreesWithColdAndReference) {
  // The paper's circle (Eq. 24-26, quintic beta over 5 s) sampled at 1 kHz: the warm
  // start must change nothing but the work done.
  TensionSolver warm(9, 20.0, 2000.0), cold(9, 20.0, 2000.0);
  cold.setWarmStartEnabled(false);
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(9, 20.0), hi = Eigen::VectorXd::Constant(9, 2000.0);
  int warm_iterations = 0, cold_iterations = 0;
  for (int i = 0; i <= 5000; i += 5) {
    const double T = 5.0, tau = i * 1e-3 / T;
    const double s = 10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5);
    const double sd = (30 * tau * tau - 60 * std::pow(tau, 3) + 30 * std::pow(tau, 4)) / T;
    const double sdd = (60 * tau - 180 * tau * tau + 120 * std::pow(tau, 3)) / (T * T);
    const double beta = 2 * M_PI * s, bd = 2 * M_PI * sd, bdd = 2 * M_PI * sdd;
    const Eigen::Vector3d p(-0.1 + 0.1 * std::cos(beta), 0.1 * std::sin(beta), -0.4);
    const Eigen::Vector3d a(-0.1 * (std::cos(beta) * bd * bd + std::sin(beta) * bdd),
                            0.1 * (-std::sin(beta) * bd * bd + std::cos(beta) * bdd), 0.0);
    const Matrix6Xd W = model_.wrenchMatrix(p);
    const Vector6d w = model_.requiredWrench(a);
    Eigen::VectorXd tw, tc;
    const Result rw = warm.solve(W, w, tw);
    const Result rc = cold.solve(W, w, tc);
    const auto ref = referenceSolve(W, w, lo, hi);
    ASSERT_TRUE(ref.feasible) << "the paper's circle must be tension-feasible at " << i << " ms";
    expectMatchesReference(W, w, lo, hi, rw, tw, ref, "warm " + std::to_string(i));
    expectMatchesReference(W, w, lo, hi, rc, tc, ref, "cold " + std::to_string(i));
    EXPECT_GE(tw.minCoeff(), 20.0);
    warm_iterations += rw.iterations;
    cold_iterations += rc.iterations;
  }
  EXPECT_LT(warm_iterations, cold_iterations);   // the warm start saves work
}

TEST_F(TensionTest, InvalidInputIsRejectedAndTIsUntouched) {
  TensionSolver solver(9, 20.0, 2000.0);
  Eigen::VectorXd t = Eigen::VectorXd::Constant(9, 123.0);
  Matrix6Xd W = model_.wrenchMatrix(Eigen::Vector3d(0, 0, -0.4));
  Vector6d w = model_.requiredWrench(Eigen::Vector3d::Zero());
  Vector6d w_nan = w;
  w_nan[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver.solve(W, w_nan, t).status, Status::kInvalidInput);
  Matrix6Xd W_inf = W;
  W_inf(3, 4) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(solver.solve(W_inf, w, t).status, Status::kInvalidInput);
  EXPECT_EQ(solver.solve(W.leftCols(8), w, t).status, Status::kInvalidInput);
  // Singular: every cable along z, no moment arms.
  Matrix6Xd W_singular = Matrix6Xd::Zero(6, 9);
  W_singular.row(2).setOnes();
  EXPECT_EQ(solver.solve(W_singular, w, t).status, Status::kSingular);
  // Infeasible: a 1 kN sideways push with t_max = 100 N.
  TensionSolver weak(9, 20.0, 100.0);
  EXPECT_EQ(weak.solve(W, model_.requiredWrench(Eigen::Vector3d::Zero(), Eigen::Vector3d(1000, 0, 0)), t).status,
            Status::kInfeasible);
  EXPECT_EQ(t, Eigen::VectorXd::Constant(9, 123.0));
  EXPECT_STREQ(toString(Status::kInfeasible), "infeasible");
}

TEST(TensionSolverSetUp, BadArgumentsThrow) {
  EXPECT_THROW(TensionSolver(6, 20, 2000), std::invalid_argument);
  EXPECT_THROW(TensionSolver(kMaxCables + 1, 20, 2000), std::invalid_argument);
  EXPECT_THROW(TensionSolver(9, 20, 10), std::invalid_argument);
  EXPECT_THROW(TensionSolver(9, -1, 10), std::invalid_argument);
  EXPECT_THROW(TensionSolver(9, 0, std::numeric_limits<double>::infinity()), std::invalid_argument);
  TensionSolver s(9, 20, 2000);
  EXPECT_THROW(s.setBounds(Eigen::VectorXd::Zero(8), Eigen::VectorXd::Ones(8)), std::invalid_argument);
  EXPECT_THROW(s.setBounds(Eigen::VectorXd::Ones(9), Eigen::VectorXd::Ones(9)), std::invalid_argument);
}

}  // namespace
}  // namespace lcdr::tension
