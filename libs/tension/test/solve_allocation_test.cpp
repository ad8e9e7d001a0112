// TensionSolver::solve() runs at every control step: it must allocate nothing, on every path
// (warm vertex, full dual active set, saturated, infeasible, singular, invalid input). This
// binary links lcdr::test_allocations (a counting global operator new); the problems are built
// before the count starts, so only solve() is counted. The time per solve is printed.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/testing/allocation_counter.h"

namespace lcdr::tension {
namespace {

using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

struct Problem {
  Matrix6Xd W;
  Vector6d w;
};

TEST(SolveRealTime, AllocatesNothingOnAnyPath) {
  const config::LcdrConfig config = config::loadConfig(LCDR_DEFAULT_CONFIG);
  const model::RobotModel model(config.robot);
  const int m = model.numCables();
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  // A walk along the paper's circle (consecutive problems close: the warm vertex), with a
  // random load every 7th problem (the full path, some infeasible), a rank-deficient W every
  // 101st and a non-finite w every 103rd.
  constexpr int kProblems = 20000;
  std::vector<Problem> problems(kProblems);
  for (int i = 0; i < kProblems; ++i) {
    const double s = 2.0 * 3.14159265358979 * i / 5000.0;
    const Eigen::Vector3d p(-0.1 + 0.1 * std::cos(s), 0.1 * std::sin(s), -0.4);
    Eigen::Vector3d a = 0.4 * Eigen::Vector3d(-std::cos(s), -std::sin(s), 0.0);
    Eigen::Vector3d f = Eigen::Vector3d::Zero();
    if (i % 7 == 0) {
      const double load = 2.0 * (unit(rng) + 1.0);   // 0..4: easy to impossible
      a = load * 20.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
      f = load * 60.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    }
    problems[i].W = model.wrenchMatrix(p);
    problems[i].w = model.requiredWrench(a, f);
    if (i % 101 == 0) problems[i].W.row(5).setZero();   // no moment about z: rank 5
    if (i % 103 == 0) problems[i].w[2] = std::numeric_limits<double>::quiet_NaN();
  }
  // The robot's bounds, and upper bounds 1..5 N above the static-hold tensions, which the
  // circle's accelerations reach (saturated) or pass (infeasible): each problem goes to one of
  // the two, in blocks (each keeps its warm start).
  TensionSolver wide(m, config.limits.t_min_n, config.limits.t_max_n);
  TensionSolver tight(m, config.limits.t_min_n, config.limits.t_max_n);
  Eigen::VectorXd t_static;
  ASSERT_TRUE(wide.solve(problems[1].W, model.requiredWrench(Eigen::Vector3d::Zero()), t_static).ok());
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(m, config.limits.t_min_n), hi(m);
  for (int k = 0; k < m; ++k) hi[k] = t_static[k] + 1.0 + 2.0 * (unit(rng) + 1.0);
  tight.setBounds(lo, hi);
  Eigen::VectorXd t(m);
  std::vector<Result> results(kProblems);

  const std::int64_t before = testing::allocations();
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kProblems; ++i) {
    TensionSolver& solver = (i / 1000) % 2 == 0 ? wide : tight;
    if (i % 7 == 0) solver.resetWarmStart();   // a jump in the operating point: the full path
    results[i] = solver.solve(problems[i].W, problems[i].w, t);
  }
  const auto stop = std::chrono::steady_clock::now();
  const std::int64_t allocated = testing::allocations() - before;
  EXPECT_EQ(allocated, 0) << "solve() allocated";

  // Every path was taken, or the test proves little.
  int ok = 0, warm = 0, saturated = 0, infeasible = 0, singular = 0, invalid = 0;
  for (const Result& r : results) {
    ok += r.ok();
    warm += r.ok() && r.warm_started;
    saturated += r.ok() && r.saturated();
    infeasible += r.status == Status::kInfeasible;
    singular += r.status == Status::kSingular;
    invalid += r.status == Status::kInvalidInput;
  }
  std::printf("solve: %.2f us per problem; ok %d (warm %d, saturated %d), infeasible %d, singular %d, invalid %d\n",
              std::chrono::duration<double, std::micro>(stop - start).count() / kProblems, ok, warm, saturated,
              infeasible, singular, invalid);
  EXPECT_GT(warm, kProblems / 3);
  EXPECT_GT(ok - warm, kProblems / 20);   // the full path
  EXPECT_GT(saturated, 5);   // rare on the robot: an upper bound active on an exact solution
  EXPECT_GT(infeasible, 100);
  EXPECT_GT(singular, 0);
  EXPECT_GT(invalid, 0);
  EXPECT_TRUE(testing::counterWorks());
}

}  // namespace
}  // namespace lcdr::tension
