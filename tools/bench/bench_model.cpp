// lcdr-bench-model: time per call of the kinematics and statics the control loop runs
// (docs/model.md §3-5 and §15), for the shipped geometry (every drum's cables an exact
// parallelogram: the closed forms) and for a surveyed one (each pair's second anchor 2 mm off
// the parallelogram: the general pair model with its Newton solve of the rotation).
//
//   ik        RobotModel::inverseKinematics (cable and winch lengths, unit vectors, R_OM)
//   lengths   RobotModel::winchLengths
//   jacobian  RobotModel::winchLengthJacobian
//   wrench    RobotModel::wrenchMatrix
//   fk        RobotModel::forwardKinematics from the IK's winch lengths
//
// Each call cycles through 1000 points of the workspace box (fixed seed). Google Benchmark
// times the calls; a summary of medians of individually timed calls (steady_clock) and the
// ratio surveyed / nominal follows. Before any timing the surveyed FK is checked against its
// IK (|FK(IK(p)) - p| < 1e-9 m), else exit 2.
//
// Usage: lcdr-bench-model [--quick] [--config=PATH] [--benchmark_* flags...]
// Exit status: 0 done, 1 bad arguments or set-up, 2 the check failed.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Core>

#include "lcdr/bench/options.h"
#include "lcdr/bench/timing.h"
#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"

namespace {

using lcdr::model::RobotModel;
using Clock = std::chrono::steady_clock;

constexpr int kPoints = 1000;
constexpr std::uint64_t kSeed = 20261217;
constexpr const char* kQuickMinTimeS = "0.02";

struct Case {
  std::string name;
  std::unique_ptr<RobotModel> model;
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::VectorXd> lengths;   // IK winch lengths at the points (for FK)
};

// The surveyed geometry of the tests (docs/model.md §15).
lcdr::config::RobotConfig surveyed(lcdr::config::RobotConfig robot) {
  robot.cables[1].p_OA += Eigen::Vector3d(0.002, 0.0, 0.0);
  robot.cables[3].p_OA += Eigen::Vector3d(0.0, -0.002, 0.0);
  robot.cables[5].p_OA += Eigen::Vector3d(-0.0014142135623731, 0.0014142135623731, 0.0);
  return robot;
}

Case makeCase(const std::string& name, const lcdr::config::RobotConfig& robot, const lcdr::config::LimitsConfig& limits) {
  Case c;
  c.name = name;
  c.model = std::make_unique<RobotModel>(robot);
  std::mt19937_64 rng(kSeed);
  for (int n = 0; n < kPoints; ++n) {
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) {
      std::uniform_real_distribution<double> d(limits.workspace_min_m[i], limits.workspace_max_m[i]);
      p[i] = d(rng);
    }
    c.points.push_back(p);
    c.lengths.push_back(c.model->inverseKinematics(p).winch_lengths_m);
  }
  return c;
}

struct Op {
  const char* name;
  std::function<void(const Case&, int)> call;
};

// Outputs are static so that every call writes into sized storage (no allocation), as in the loop.
lcdr::model::InverseKinematics g_ik;
Eigen::VectorXd g_s;
Eigen::MatrixX3d g_J;
lcdr::model::Matrix6Xd g_W;
Eigen::Vector3d g_p;

const std::vector<Op>& ops() {
  static const std::vector<Op> list = {
      {"ik", [](const Case& c, int i) { c.model->inverseKinematics(c.points[i], g_ik); benchmark::DoNotOptimize(g_ik.cable_lengths_m.data()); }},
      {"lengths", [](const Case& c, int i) { c.model->winchLengths(c.points[i], g_s); benchmark::DoNotOptimize(g_s.data()); }},
      {"jacobian", [](const Case& c, int i) { c.model->winchLengthJacobian(c.points[i], g_J); benchmark::DoNotOptimize(g_J.data()); }},
      {"wrench", [](const Case& c, int i) { c.model->wrenchMatrix(c.points[i], g_W); benchmark::DoNotOptimize(g_W.data()); }},
      {"fk", [](const Case& c, int i) { g_p = c.model->forwardKinematics(c.lengths[i]).p_OM; benchmark::DoNotOptimize(g_p.data()); }},
  };
  return list;
}

double medianNs(const Case& c, const Op& op, int passes) {
  const double overhead = lcdr::bench::clockOverheadNs();
  std::vector<double> samples;
  for (int pass = 0; pass < passes; ++pass) {
    for (int i = 0; i < kPoints; ++i) {
      const auto t0 = Clock::now();
      op.call(c, i);
      const auto t1 = Clock::now();
      if (pass > 0) samples.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() - overhead);
    }
  }
  return lcdr::bench::summarise(samples).median_ns;
}

}  // namespace

int main(int argc, char** argv) {
  lcdr::bench::Options options = lcdr::bench::parseOptions(argc, argv, LCDR_DEFAULT_CONFIG, kQuickMinTimeS);
  if (!lcdr::bench::initializeBenchmark(options)) return 1;
  FILE* out = options.text_to_stderr ? stderr : stdout;
  std::vector<Case> cases;
  try {
    const auto config = lcdr::config::loadConfig(options.config_path);
    cases.push_back(makeCase("nominal", config.robot, config.limits));
    cases.push_back(makeCase("surveyed", surveyed(config.robot), config.limits));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lcdr-bench-model: set-up failed: %s\n", e.what());
    return 1;
  }
  std::fprintf(out, "lcdr-bench-model: %d points of the workspace box, config %s%s\n", kPoints,
               options.config_path.c_str(), options.quick ? " (quick)" : "");
  for (const Case& c : cases) {
    double worst = 0.0;
    for (int i = 0; i < kPoints; ++i) {
      const auto fk = c.model->forwardKinematics(c.lengths[static_cast<std::size_t>(i)]);
      worst = std::max(worst, fk.status == lcdr::model::FkStatus::kOk ? (fk.p_OM - c.points[static_cast<std::size_t>(i)]).norm() : 1.0);
    }
    std::fprintf(out, "  %-8s %s, max |FK(IK(p)) - p| = %.2e m\n", c.name.c_str(),
                 c.model->isParallelogram() ? "exact parallelograms (closed forms)" : "general pair model", worst);
    if (!(worst < 1e-9)) {
      std::fprintf(stderr, "lcdr-bench-model: FK(IK(p)) misses p by %.3g m (%s)\n", worst, c.name.c_str());
      return 2;
    }
  }

  for (const Case& c : cases) {
    for (const Op& op : ops()) {
      benchmark::RegisterBenchmark((std::string(op.name) + "/" + c.name).c_str(), [&c, &op](benchmark::State& state) {
        int i = 0;
        for (auto _ : state) {
          op.call(c, i);
          i = (i + 1) % kPoints;
        }
      });
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();

  const int passes = options.quick ? 2 : 6;
  std::fprintf(out, "\nMedian per call (individually timed, %d passes over the points):\n", passes - 1);
  std::fprintf(out, "  %-9s %12s %12s %8s\n", "call", "nominal", "surveyed", "ratio");
  for (const Op& op : ops()) {
    const double a = medianNs(cases[0], op, passes);
    const double b = medianNs(cases[1], op, passes);
    std::fprintf(out, "  %-9s %9.0f ns %9.0f ns %7.2fx\n", op.name, a, b, a > 0.0 ? b / a : 0.0);
  }
  return 0;
}
