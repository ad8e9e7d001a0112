// lcdr-bench-tension: time per solve of the optimal tension distribution (Eq. 22 of the
// LCDR paper, docs/model.md §6)
//
//     minimise sum_k t_k^2   subject to   W t = w,   t_min <= t_k <= t_max,
//
// by our exact solver (lcdr::tension::TensionSolver) and by the baseline, NLopt's SLSQP
// (slsqp_baseline.h, the analogue of the paper's fmincon), each cold and warm-started.
//
// Problem sets, precomputed before any timing (W(p) and w = requiredWrench(a), Eq. 16):
//   circle  the paper's circle (Eq. 23-26) sampled at 1 kHz over its 5 s: 5001 problems in
//           trajectory order, as a 1 kHz control loop meets them;
//   random  5000 uniform points of the workspace box (fixed seed), alternately at rest and
//           with a random acceleration of 0..5 m/s^2; only the feasible ones are kept.
//
// Sequence of the run:
//   1. agreement check: every method solves every problem once, in order; SLSQP must match
//      our solution to kAgreementTolN on the circle (else exit 2, before any timing);
//   2. Google Benchmark, one solve per iteration cycling through a set (time = per solve);
//   3. summary: medians of individually timed solves (steady_clock), the ratios SLSQP/ours,
//      and whether the targets of the issue are met (a miss is reported, not an error).
//
// Usage: lcdr-bench-tension [--quick] [--config=PATH] [--benchmark_* flags...]
//   --quick (or LCDR_BENCH_QUICK=1): short run (min time 0.02 s unless given, 1 summary pass).
// Exit status: 0 done (targets met or not), 1 bad arguments or set-up, 2 agreement failed.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Core>

#include "lcdr/bench/options.h"
#include "lcdr/bench/timing.h"
#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/trajectory/circle.h"
#include "slsqp_baseline.h"

namespace {

using lcdr::model::Matrix6Xd;
using lcdr::model::Vector6d;
using Clock = std::chrono::steady_clock;
using lcdr::bench::Timing;

constexpr double kAgreementTolN = 1e-5;     // SLSQP vs ours on the circle (the agreement required)
constexpr double kWarmColdTolN = 1e-8;      // ours warm vs ours cold: same optimum, rounding only
constexpr double kTargetMedianNs = 1000.0;  // ours: <= 1 us median per solve
constexpr double kTargetSpeedup = 100.0;    // ours: >= 100x faster than SLSQP
constexpr double kSampleRateHz = 1000.0;    // circle sampling, as the control loop
constexpr int kRandomDraws = 5000;
constexpr std::uint64_t kRandomSeed = 20240601;
constexpr double kMaxRandomAccelMps2 = 5.0;
constexpr char kQuickMinTimeS[] = "0.02";   // --benchmark_min_time of --quick, unless given

// ---- Problem sets ---------------------------------------------------------------------

struct Problem {
  Matrix6Xd W;            // wrench matrix W(p) (6 x 9)
  Vector6d w;             // required wrench (Eq. 16)
  Eigen::VectorXd t_ref;  // our cold solution [N], the reference for the agreement check
};

struct ProblemSet {
  std::string name;
  std::string description;
  std::vector<Problem> problems;
};

struct Bounds {
  int num_cables = 0;
  double t_min_n = 0.0;
  double t_max_n = 0.0;
};

ProblemSet makeCircleSet(const lcdr::model::RobotModel& model, const Bounds& bounds) {
  const auto circle = lcdr::trajectory::paperCircle();
  lcdr::tension::TensionSolver solver(bounds.num_cables, bounds.t_min_n, bounds.t_max_n);
  solver.setWarmStartEnabled(false);
  ProblemSet set{"circle", "paper circle, 1 kHz, trajectory order", {}};
  const int count = static_cast<int>(std::lround(circle.duration_s() * kSampleRateHz)) + 1;
  set.problems.reserve(count);
  for (int i = 0; i < count; ++i) {
    const auto sample = circle.evaluate(i / kSampleRateHz);
    Problem problem{model.wrenchMatrix(sample.p_OM), model.requiredWrench(sample.a_OM),
                    Eigen::VectorXd::Zero(bounds.num_cables)};
    const auto result = solver.solve(problem.W, problem.w, problem.t_ref);
    if (!result.ok()) {
      throw std::runtime_error("circle sample " + std::to_string(i) + " (t = " +
                               std::to_string(i / kSampleRateHz) + " s) is not solvable: " +
                               lcdr::tension::toString(result.status));
    }
    set.problems.push_back(std::move(problem));
  }
  return set;
}

ProblemSet makeRandomSet(const lcdr::model::RobotModel& model, const Bounds& bounds,
                         const lcdr::config::LimitsConfig& limits) {
  lcdr::tension::TensionSolver solver(bounds.num_cables, bounds.t_min_n, bounds.t_max_n);
  solver.setWarmStartEnabled(false);
  std::mt19937_64 rng(kRandomSeed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  ProblemSet set{"random", "", {}};
  set.problems.reserve(kRandomDraws);
  for (int i = 0; i < kRandomDraws; ++i) {
    Eigen::Vector3d p_OM;
    for (int d = 0; d < 3; ++d) {
      p_OM[d] = limits.workspace_min_m[d] +
                unit(rng) * (limits.workspace_max_m[d] - limits.workspace_min_m[d]);
    }
    Eigen::Vector3d a_OM = Eigen::Vector3d::Zero();
    const Eigen::Vector3d direction(normal(rng), normal(rng), normal(rng));
    const double accel_mps2 = kMaxRandomAccelMps2 * unit(rng);
    if (i % 2 == 1 && direction.norm() > 0.0) a_OM = accel_mps2 * direction.normalized();
    Problem problem{model.wrenchMatrix(p_OM), model.requiredWrench(a_OM),
                    Eigen::VectorXd::Zero(bounds.num_cables)};
    if (solver.solve(problem.W, problem.w, problem.t_ref).ok()) {
      set.problems.push_back(std::move(problem));
    }
  }
  if (set.problems.empty()) throw std::runtime_error("no feasible random workspace point");
  set.description = "random workspace points, seed " + std::to_string(kRandomSeed) + ", " +
                    std::to_string(set.problems.size()) + " of " +
                    std::to_string(kRandomDraws) + " feasible";
  return set;
}

// ---- Methods --------------------------------------------------------------------------

enum class Method { kOursCold, kOursWarm, kSlsqpCold, kSlsqpWarm };
constexpr Method kMethods[] = {Method::kOursCold, Method::kOursWarm, Method::kSlsqpCold,
                               Method::kSlsqpWarm};

const char* methodName(Method method) {
  switch (method) {
    case Method::kOursCold: return "ours_cold";
    case Method::kOursWarm: return "ours_warm";
    case Method::kSlsqpCold: return "slsqp_cold";
    case Method::kSlsqpWarm: return "slsqp_warm";
  }
  return "?";
}

const char* methodLabel(Method method) {
  switch (method) {
    case Method::kOursCold: return "TensionSolver, warm start disabled";
    case Method::kOursWarm: return "TensionSolver, warm from previous active set";
    case Method::kSlsqpCold: return "NLopt SLSQP, start t = (t_min + t_max) / 2";
    case Method::kSlsqpWarm: return "NLopt SLSQP, start = previous solution";
  }
  return "?";
}

bool isOurs(Method method) { return method == Method::kOursCold || method == Method::kOursWarm; }

// One method with its solver state, solving problems one at a time in sequence order.
class Runner {
 public:
  Runner(Method method, const Bounds& bounds)
      : method_(method),
        bounds_(bounds),
        ours_(bounds.num_cables, bounds.t_min_n, bounds.t_max_n),
        slsqp_(bounds.num_cables, bounds.t_min_n, bounds.t_max_n),
        t_(Eigen::VectorXd::Constant(bounds.num_cables, coldStartN())) {
    ours_.setWarmStartEnabled(method == Method::kOursWarm);
  }

  // Fixed cold start of SLSQP: the middle of the box.
  double coldStartN() const { return 0.5 * (bounds_.t_min_n + bounds_.t_max_n); }

  /// Solves one problem; t() holds the result. Returns false if the solver failed.
  bool solve(const Problem& problem) {
    switch (method_) {
      case Method::kOursCold:
      case Method::kOursWarm: {
        const auto result = ours_.solve(problem.W, problem.w, t_);
        work_ += result.iterations;
        return result.ok();
      }
      case Method::kSlsqpCold:
        t_.setConstant(coldStartN());
        [[fallthrough]];
      case Method::kSlsqpWarm: {
        const auto result = slsqp_.solve(problem.W, problem.w, t_);
        work_ += result.evaluations;
        last_code_ = result.code;
        return result.ok();
      }
    }
    return false;
  }

  const Eigen::VectorXd& t() const { return t_; }
  /// Active-set changes (ours) or objective evaluations (SLSQP), summed over solves.
  std::int64_t work() const { return work_; }
  /// NLopt's result code of the last SLSQP solve (NLOPT_SUCCESS for ours).
  nlopt_result lastCode() const { return last_code_; }

 private:
  Method method_;
  Bounds bounds_;
  lcdr::tension::TensionSolver ours_;
  lcdr::bench::SlsqpBaseline slsqp_;
  Eigen::VectorXd t_;
  std::int64_t work_ = 0;
  nlopt_result last_code_ = NLOPT_SUCCESS;
};

// ---- 1. Agreement check -----------------------------------------------------------------

struct Agreement {
  double max_diff_n = 0.0;   // max over problems and cables of |t - t_ref|
  int failures = 0;          // solves that reported failure
  int worst_index = -1;
  std::map<int, int> codes;  // SLSQP: how often each NLopt result code came back
  Eigen::VectorXd worst_t;   // the method's solution at worst_index
};

Agreement checkAgreement(const ProblemSet& set, Method method, const Bounds& bounds) {
  Runner runner(method, bounds);
  Agreement agreement;
  for (int i = 0; i < static_cast<int>(set.problems.size()); ++i) {
    const Problem& problem = set.problems[i];
    if (!runner.solve(problem)) ++agreement.failures;
    if (!isOurs(method)) ++agreement.codes[runner.lastCode()];
    const double diff = (runner.t() - problem.t_ref).cwiseAbs().maxCoeff();
    if (!(diff <= agreement.max_diff_n)) {   // also catches NaN
      agreement.max_diff_n = std::isnan(diff) ? INFINITY : diff;
      agreement.worst_index = i;
      agreement.worst_t = runner.t();
    }
  }
  return agreement;
}

// ---- 2. Google Benchmark ----------------------------------------------------------------

void benchSolve(benchmark::State& state, const ProblemSet* set, Method method, Bounds bounds) {
  Runner runner(method, bounds);
  const std::size_t count = set->problems.size();
  std::size_t i = 0;
  std::int64_t failures = 0;
  for (auto _ : state) {
    if (!runner.solve(set->problems[i])) ++failures;
    benchmark::DoNotOptimize(runner.t().data());
    benchmark::ClobberMemory();
    if (++i == count) i = 0;
  }
  const double solves = static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations());
  state.counters["problems"] = static_cast<double>(count);
  state.counters["failed"] = static_cast<double>(failures);
  state.counters[isOurs(method) ? "as_changes/solve" : "evals/solve"] =
      solves > 0 ? static_cast<double>(runner.work()) / solves : 0.0;
  state.SetLabel(methodLabel(method));
}

// ---- 3. Medians of individually timed solves --------------------------------------------

// One warm-up pass, then `passes` passes over the set in order, each solve timed alone.
Timing timeSolves(const ProblemSet& set, Method method, const Bounds& bounds, int passes,
                  double overhead_ns) {
  Runner runner(method, bounds);
  std::vector<double> samples;
  samples.reserve(set.problems.size() * passes);
  for (int pass = 0; pass <= passes; ++pass) {
    for (const Problem& problem : set.problems) {
      const auto t0 = Clock::now();
      runner.solve(problem);
      const auto t1 = Clock::now();
      benchmark::DoNotOptimize(runner.t().data());
      if (pass > 0) {
        samples.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() -
                          overhead_ns);
      }
    }
  }
  return lcdr::bench::summarise(samples);
}

std::string formatTime(double ns) {
  char buffer[32];
  if (ns < 10000.0) {
    std::snprintf(buffer, sizeof buffer, "%7.0f ns", ns);
  } else {
    std::snprintf(buffer, sizeof buffer, "%7.1f us", ns * 1e-3);
  }
  return buffer;
}

}  // namespace

int main(int argc, char** argv) {
  lcdr::bench::Options options =
      lcdr::bench::parseOptions(argc, argv, LCDR_DEFAULT_CONFIG, kQuickMinTimeS);
  if (!lcdr::bench::initializeBenchmark(options)) return 1;
  FILE* out = options.text_to_stderr ? stderr : stdout;

  Bounds bounds;
  ProblemSet sets[2];
  try {
    const auto config = lcdr::config::loadConfig(options.config_path);
    const lcdr::model::RobotModel model(config.robot);
    bounds = Bounds{model.numCables(), config.limits.t_min_n, config.limits.t_max_n};
    sets[0] = makeCircleSet(model, bounds);
    sets[1] = makeRandomSet(model, bounds, config.limits);
    Runner probe(Method::kOursCold, bounds);   // fails early if NLopt rejects the set-up
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lcdr-bench-tension: set-up failed: %s\n", e.what());
    return 1;
  }

  // 1. Agreement check, before any timing.
  std::fprintf(out, "lcdr-bench-tension: Eq. 22, %d cables, t in [%g, %g] N, config %s%s\n",
               bounds.num_cables, bounds.t_min_n, bounds.t_max_n, options.config_path.c_str(),
               options.quick ? " (quick)" : "");
  for (const auto& set : sets) {
    std::fprintf(out, "  set %-7s %zu problems: %s\n", set.name.c_str(), set.problems.size(),
                 set.description.c_str());
  }
  std::fprintf(out, "\nAgreement with our cold solution (max |t - t_ours| over the set, N):\n");
  bool agreement_ok = true;
  for (const auto& set : sets) {
    for (Method method : kMethods) {
      if (method == Method::kOursCold) continue;   // the reference itself
      const Agreement a = checkAgreement(set, method, bounds);
      const bool enforced = set.name == "circle" || isOurs(method);
      const double tol = isOurs(method) ? kWarmColdTolN : kAgreementTolN;
      const bool ok = a.failures == 0 && a.max_diff_n <= tol;
      if (enforced && !ok) agreement_ok = false;
      std::fprintf(out, "  %-7s %-11s max diff %.2e N, failed solves %d  %s\n", set.name.c_str(),
                   methodName(method), a.max_diff_n, a.failures,
                   ok ? "ok" : (enforced ? "FAIL" : "(not enforced)"));
      if (!ok && a.worst_index >= 0) {
        // Who is right there: objective, force balance and bounds of both solutions.
        const Problem& problem = set.problems[a.worst_index];
        const auto violation = [&](const Eigen::VectorXd& t) {
          return std::max({0.0, bounds.t_min_n - t.minCoeff(), t.maxCoeff() - bounds.t_max_n});
        };
        std::fprintf(out,
                     "          worst at problem %d (limit %.0e N): sum t^2 ours %.9f, %s %.9f "
                     "N^2; |W t - w| ours %.1e, %s %.1e; bound violation ours %.1e, %s %.1e N\n",
                     a.worst_index, tol, problem.t_ref.squaredNorm(), methodName(method),
                     a.worst_t.squaredNorm(),
                     (problem.W * problem.t_ref - problem.w).cwiseAbs().maxCoeff(),
                     methodName(method), (problem.W * a.worst_t - problem.w).cwiseAbs().maxCoeff(),
                     violation(problem.t_ref), methodName(method), violation(a.worst_t));
      }
      if (!a.codes.empty()) {
        std::fprintf(out, "          NLopt results:");
        for (const auto& [code, count] : a.codes) {
          std::fprintf(out, " %s x%d", nlopt_result_to_string(static_cast<nlopt_result>(code)),
                       count);
        }
        std::fprintf(out, "\n");
      }
    }
  }
  if (!agreement_ok) {
    std::fflush(out);
    std::fprintf(stderr,
                 "lcdr-bench-tension: agreement check FAILED: SLSQP must match TensionSolver to "
                 "%.0e N on the circle (and ours warm must match ours cold to %.0e N); no timing "
                 "is meaningful. Aborting.\n",
                 kAgreementTolN, kWarmColdTolN);
    return 2;
  }
  std::fprintf(out, "\n");
  std::fflush(out);

  // 2. Google Benchmark.
  for (const auto& set : sets) {
    for (Method method : kMethods) {
      benchmark::RegisterBenchmark((set.name + "/" + methodName(method)).c_str(), benchSolve,
                                   &set, method, bounds)
          ->Unit(benchmark::kMicrosecond);
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::fflush(stdout);

  // 3. Summary from individually timed solves.
  const int passes = options.quick ? 1 : 5;
  const double overhead_ns = lcdr::bench::clockOverheadNs();
  Timing timing[2][4];
  for (int s = 0; s < 2; ++s) {
    for (int m = 0; m < 4; ++m) timing[s][m] = timeSolves(sets[s], kMethods[m], bounds, passes,
                                                           overhead_ns);
  }
  std::fprintf(out,
               "\nTime per solve: each solve timed with steady_clock, %d pass%s over each set in "
               "order after one warm-up pass, clock overhead %.0f ns subtracted\n",
               passes, passes == 1 ? "" : "es", overhead_ns);
  std::fprintf(out, "  %-7s %-11s %10s %10s %10s %10s\n", "set", "method", "median", "mean",
               "p90", "p99");
  for (int s = 0; s < 2; ++s) {
    for (int m = 0; m < 4; ++m) {
      const Timing& t = timing[s][m];
      std::fprintf(out, "  %-7s %-11s %s %s %s %s\n", sets[s].name.c_str(),
                   methodName(kMethods[m]), formatTime(t.median_ns).c_str(),
                   formatTime(t.mean_ns).c_str(), formatTime(t.p90_ns).c_str(),
                   formatTime(t.p99_ns).c_str());
    }
  }
  // kMethods order: 0 ours_cold, 1 ours_warm, 2 slsqp_cold, 3 slsqp_warm.
  std::fprintf(out, "\nSpeed-up, median SLSQP / median ours:\n");
  for (int s = 0; s < 2; ++s) {
    std::fprintf(out, "  %-7s warm vs warm %7.1fx   cold vs cold %7.1fx\n", sets[s].name.c_str(),
                 timing[s][3].median_ns / timing[s][1].median_ns,
                 timing[s][2].median_ns / timing[s][0].median_ns);
  }
  std::fprintf(out, "\nTargets (issue): ours <= %.0f us median per solve, >= %.0fx faster than "
               "SLSQP\n", kTargetMedianNs * 1e-3, kTargetSpeedup);
  bool all_met = true;
  for (int s = 0; s < 2; ++s) {
    for (int ours = 0; ours < 2; ++ours) {
      const double median_ns = timing[s][ours].median_ns;
      const double speedup = timing[s][ours == 0 ? 2 : 3].median_ns / median_ns;
      const bool fast = median_ns <= kTargetMedianNs;
      const bool faster = speedup >= kTargetSpeedup;
      all_met = all_met && fast && faster;
      std::fprintf(out, "  %-7s %-10s %s  %-6s   %7.1fx  %s\n", sets[s].name.c_str(),
                   methodName(kMethods[ours]), formatTime(median_ns).c_str(),
                   fast ? "MET" : "MISSED", speedup, faster ? "MET" : "MISSED");
    }
  }
  std::fprintf(out, "  overall: %s\n", all_met ? "all targets met" : "some targets MISSED");
  return 0;
}
