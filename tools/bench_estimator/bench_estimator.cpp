// lcdr-bench-estimator: time per pose estimate, on the paper's circle.
//
// Samples, precomputed before any timing: the paper's circle (Eq. 23-26, docs/model.md §7)
// at 1 kHz over its 5 s (5001 samples, in trajectory order as the estimator meets them at
// the control rate), winch lengths of the inverse kinematics (Eq. 3-9) quantised to whole
// encoder counts (robot.winches[*].encoder_counts_per_rev, drum radius). The tensions are
// those that give the circle's acceleration (Eq. 16, solved by the controller's tension
// distribution), as the chain's load cells read them: the velocity filter's input
// (docs/model.md §10, step 6) is then what it is on the robot.
//
// Methods:
//   closed_form     RobotModel::forwardKinematics (trilateration, Eq. 10-11) of the three
//                   fk_winches, nearer the previous sample's solution;
//   estimator       Estimator::update: Ceres refinement over all 6 winches, fault check,
//                   covariance, Kalman filter (the whole per-sample work of lcdr-estimator);
//   estimator_stuck the same with winch 4's encoder frozen at its first reading: DEGRADED,
//                   one refit of the 5 good winches per sample (after one leave-one-out
//                   search when the fault first shows).
//   elastic_fixed_ea, elastic_identified
//                   the elastic robot's work: the pay-outs of the cables under those
//                   tensions with a stiffness 0.8 x the model's (l = L / (1 + T / (n EA_true))), the
//                   config with the elastic cable model (stretch and tilt corrections),
//                   with estimator.identify_compliance off and on: the cost of the online
//                   compliance identification (docs/model.md §10).
//   compliance_update
//                   ComplianceIdentifier::update alone (the identification's own share of
//                   elastic_identified), on the circle's Jacobians and stretch pattern.
//
// Sequence: an accuracy check (estimator vs circle: max error, health counts; exit 2 if the
// estimate is not OK and within kMaxErrorM everywhere), Google Benchmark (one update per
// iteration, cycling through the samples), then a summary of medians of individually
// timed updates (steady_clock, clock overhead subtracted) against the targets
// (estimator <= 20 us, closed form <= 0.3 us median). A miss is reported, not an error.
//
// Usage: lcdr-bench-estimator [--quick] [--config=PATH] [--benchmark_* flags...]
// Exit status: 0 done (targets met or not), 1 bad arguments or set-up, 2 accuracy failed.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "lcdr/bench/options.h"
#include "lcdr/bench/timing.h"
#include "lcdr/config/config.h"
#include "lcdr/estimation/compliance.h"
#include "lcdr/estimation/estimator.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/trajectory/circle.h"

namespace {

using Clock = std::chrono::steady_clock;
using lcdr::estimation::Estimator;
using lcdr::estimation::Health;
using lcdr::bench::Timing;
using lcdr::bench::summarise;

constexpr double kSampleRateHz = 1000.0;
constexpr std::int64_t kSamplePeriodUs = 1000;
constexpr double kTargetEstimatorUs = 20.0;
constexpr double kTargetClosedFormUs = 0.3;
// Quantisation is +-0.5 count = 3.8 um per winch; the fit error is a few um.
constexpr double kMaxErrorM = 20e-6;
constexpr int kStuckWinch = 3;   // 0-based: winch 4, the first lower drum
constexpr char kQuickMinTimeS[] = "0.02";   // --benchmark_min_time of --quick, unless given

struct Samples {
  std::vector<Eigen::Vector3d> p_OM;     // truth
  std::vector<Eigen::VectorXd> length_m; // quantised winch lengths
  std::vector<Eigen::VectorXd> tension_n; // winch tensions of the motion
};

constexpr double kElasticEaScale = 0.8;

// The circle's quantised pay-outs and the tensions of its motion. With a stiffness `ea_n`
// (> 0: elastic cables) each cable's pay-out is its length shortened by its stretch; without,
// the pay-out is the geometric length (ideal cables).
Samples makeCircleSamples(const lcdr::config::LcdrConfig& config, const lcdr::model::RobotModel& model,
                          double ea_n = 0.0) {
  const auto circle = lcdr::trajectory::paperCircle();
  const int count = static_cast<int>(std::lround(circle.duration_s() * kSampleRateHz)) + 1;
  lcdr::tension::TensionSolver solver(model.numCables(), config.limits.t_min_n, config.limits.t_max_n);
  Samples s;
  Eigen::VectorXd L, t = Eigen::VectorXd::Zero(model.numCables()), T;
  for (int i = 0; i < count; ++i) {
    const auto c = circle.evaluate(i / kSampleRateHz);
    if (!solver.solve(model.wrenchMatrix(c.p_OM), model.requiredWrench(c.a_OM), t).ok()) {
      throw std::runtime_error("no tensions for the circle at sample " + std::to_string(i));
    }
    model.winchTensions(t, T);
    model.winchLengths(c.p_OM, L);
    for (int w = 0; w < model.numWinches(); ++w) {
      const auto& winch = config.robot.winches[static_cast<std::size_t>(w)];
      const double counts_per_m = winch.encoder_counts_per_rev / (2.0 * M_PI * winch.drum_radius_m);
      const double n_w = static_cast<double>(model.winchCables()[static_cast<std::size_t>(w)].size());
      const double stretch = ea_n > 0.0 ? 1.0 + T[w] / (n_w * ea_n) : 1.0;
      L[w] = std::round(L[w] / stretch * counts_per_m) / counts_per_m;
    }
    s.p_OM.push_back(c.p_OM);
    s.length_m.push_back(L);
    s.tension_n.push_back(T);
  }
  return s;
}

Samples withStuckEncoder(Samples s, int winch) {
  const double frozen = s.length_m.front()[winch];
  for (auto& L : s.length_m) L[winch] = frozen;
  return s;
}

// One method, run sample after sample (wrapping around with time still increasing).
class Runner {
 public:
  virtual ~Runner() = default;
  virtual void step() = 0;
};

class ClosedFormRunner : public Runner {
 public:
  ClosedFormRunner(const lcdr::model::RobotModel& model, const Samples& samples)
      : model_(model), samples_(samples), p_near_(samples.p_OM.front()) {}
  void step() override {
    const auto fk = model_.forwardKinematics(samples_.length_m[i_], &p_near_);
    p_near_ = fk.p_OM;
    benchmark::DoNotOptimize(p_near_.data());
    if (++i_ == samples_.length_m.size()) i_ = 0;
  }

 private:
  const lcdr::model::RobotModel& model_;
  const Samples& samples_;
  Eigen::Vector3d p_near_;
  std::size_t i_ = 0;
};

class EstimatorRunner : public Runner {
 public:
  EstimatorRunner(const lcdr::config::LcdrConfig& config, const Samples& samples)
      : estimator_(config), samples_(samples) {}
  void step() override {
    const auto& e = estimator_.update(utime_, samples_.length_m[i_], samples_.tension_n[i_]);
    benchmark::DoNotOptimize(e.p_OM.data());
    last_solve_time_us_ = e.solve_time_us;
    utime_ += kSamplePeriodUs;
    if (++i_ == samples_.length_m.size()) i_ = 0;
  }
  double lastSolveTimeUs() const { return last_solve_time_us_; }

 private:
  Estimator estimator_;
  const Samples& samples_;
  std::int64_t utime_ = 0;
  std::size_t i_ = 0;
  double last_solve_time_us_ = 0.0;
};

// The identifier alone: residuals of a scale 5 % off, on each circle sample's Jacobian and
// stretch pattern (precomputed).
class ComplianceRunner : public Runner {
 public:
  ComplianceRunner(const lcdr::model::RobotModel& model, const Samples& samples)
      : id_(model.numWinches(), Eigen::VectorXd::Constant(model.numWinches(), 2.2e-6),
            lcdr::estimation::ComplianceSettings{}),
        in_fit_(Eigen::VectorXd::Ones(model.numWinches())) {
    for (std::size_t i = 0; i < samples.p_OM.size(); ++i) {
      Eigen::MatrixX3d J;
      model.winchLengthJacobian(samples.p_OM[i], J);
      Eigen::VectorXd g = samples.length_m[i].cwiseProduct(samples.tension_n[i]) * 1e-5 * 0.5;
      const Eigen::VectorXd d = 0.05 * g;
      const Eigen::Vector3d x = (J.transpose() * J).ldlt().solve(J.transpose() * d);
      J_.push_back(J);
      g_.push_back(g);
      r_.push_back(d - J * x);
    }
  }
  void step() override {
    benchmark::DoNotOptimize(id_.update(1e-3, r_[i_], g_[i_], J_[i_], in_fit_));
    if (++i_ == J_.size()) {
      i_ = 0;
      id_.reset();
    }
  }

 private:
  lcdr::estimation::ComplianceIdentifier id_;
  Eigen::VectorXd in_fit_;
  std::vector<Eigen::MatrixX3d> J_;
  std::vector<Eigen::VectorXd> g_, r_;
  std::size_t i_ = 0;
};

struct Method {
  std::string name;
  std::string label;
  std::function<std::unique_ptr<Runner>()> make;
  double target_us;   // <= 0: no target
};

// ---- Accuracy check ----------------------------------------------------------------------

struct Accuracy {
  double max_error_m = 0.0;
  int ok = 0, degraded = 0, lost = 0, wrong_exclusion = 0;
  double mean_iterations = 0.0;
};

Accuracy checkAccuracy(const lcdr::config::LcdrConfig& config, const Samples& samples, int expected_excluded) {
  Estimator estimator(config);
  Accuracy a;
  std::int64_t utime = 0;
  long iterations = 0;
  for (std::size_t i = 0; i < samples.length_m.size(); ++i, utime += kSamplePeriodUs) {
    const auto& e = estimator.update(utime, samples.length_m[i], samples.tension_n[i]);
    a.max_error_m = std::max(a.max_error_m, (e.p_OM - samples.p_OM[i]).norm());
    iterations += e.iterations;
    if (e.health == Health::kOk) ++a.ok;
    if (e.health == Health::kDegraded) ++a.degraded;
    if (e.health == Health::kLost) ++a.lost;
    if (e.health == Health::kDegraded && e.excluded_winch != expected_excluded) ++a.wrong_exclusion;
  }
  a.mean_iterations = static_cast<double>(iterations) / static_cast<double>(samples.length_m.size());
  return a;
}

// ---- Timing -------------------------------------------------------------------------------

// One warm-up pass, then `passes` passes, each update timed alone.
Timing timeUpdates(const Method& method, std::size_t count, int passes, double overhead_ns) {
  auto runner = method.make();
  std::vector<double> samples;
  samples.reserve(count * static_cast<std::size_t>(passes));
  for (int pass = 0; pass <= passes; ++pass) {
    for (std::size_t i = 0; i < count; ++i) {
      const auto t0 = Clock::now();
      runner->step();
      const auto t1 = Clock::now();
      if (pass > 0) samples.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() - overhead_ns);
    }
  }
  return summarise(samples);
}

// The estimator's own solve_time_us (what POSE_ESTIMATE reports), over one pass.
Timing selfReported(const lcdr::config::LcdrConfig& config, const Samples& samples) {
  EstimatorRunner runner(config, samples);
  std::vector<double> out;
  for (std::size_t i = 0; i < samples.length_m.size(); ++i) runner.step();   // warm-up
  for (std::size_t i = 0; i < samples.length_m.size(); ++i) {
    runner.step();
    out.push_back(runner.lastSolveTimeUs() * 1e3);
  }
  return summarise(out);
}

std::string formatTime(double ns) {
  char buffer[32];
  if (ns < 10000.0) {
    std::snprintf(buffer, sizeof buffer, "%8.3f us", ns * 1e-3);
  } else {
    std::snprintf(buffer, sizeof buffer, "%8.1f us", ns * 1e-3);
  }
  return buffer;
}

}  // namespace

int main(int argc, char** argv) {
  lcdr::bench::Options options = lcdr::bench::parseOptions(argc, argv, LCDR_DEFAULT_CONFIG, kQuickMinTimeS);
  if (!lcdr::bench::initializeBenchmark(options)) return 1;
  FILE* out = options.text_to_stderr ? stderr : stdout;

  lcdr::config::LcdrConfig config;
  std::unique_ptr<lcdr::model::RobotModel> model;
  Samples circle, stuck, elastic;
  lcdr::config::LcdrConfig elastic_fixed, elastic_identified;
  try {
    config = lcdr::config::loadConfig(options.config_path);
    // Ideal cables for the ideal methods: their encoders read the geometric lengths, so the
    // readings are not stretch-compensated (the rule the estimator process applies too).
    lcdr::config::applyCableModel(config, lcdr::config::CableModel::kIdeal);
    model = std::make_unique<lcdr::model::RobotModel>(config.robot);
    circle = makeCircleSamples(config, *model);
    stuck = withStuckEncoder(circle, kStuckWinch);
    // Elastic cables, EA x kElasticEaScale.
    elastic = makeCircleSamples(config, *model, kElasticEaScale * config.robot.cable_axial_stiffness_n);
    elastic_fixed = elastic_identified = config;
    lcdr::config::applyCableModel(elastic_fixed, lcdr::config::CableModel::kElastic);
    lcdr::config::applyCableModel(elastic_identified, lcdr::config::CableModel::kElastic);
    elastic_fixed.estimator.identify_compliance = false;
    elastic_identified.estimator.identify_compliance = true;
    Estimator probe(config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lcdr-bench-estimator: set-up failed: %s\n", e.what());
    return 1;
  }

  std::fprintf(out, "lcdr-bench-estimator: paper circle, %zu samples at %.0f Hz, quantised encoders, config %s%s\n",
               circle.length_m.size(), kSampleRateHz, options.config_path.c_str(), options.quick ? " (quick)" : "");

  // 1. Accuracy check.
  const Accuracy good = checkAccuracy(config, circle, -1);
  const Accuracy bad = checkAccuracy(config, stuck, kStuckWinch);
  std::fprintf(out, "\nAccuracy against the circle (max |p - p_true|):\n");
  std::fprintf(out, "  healthy encoders   max error %6.2f um, OK %d, DEGRADED %d, LOST %d, iterations/sample %.2f\n",
               good.max_error_m * 1e6, good.ok, good.degraded, good.lost, good.mean_iterations);
  std::fprintf(out, "  winch %d stuck      max error %6.2f um, OK %d, DEGRADED %d (wrong winch %d), LOST %d, "
               "iterations/sample %.2f\n",
               kStuckWinch + 1, bad.max_error_m * 1e6, bad.ok, bad.degraded, bad.wrong_exclusion, bad.lost,
               bad.mean_iterations);
  if (!(good.max_error_m <= kMaxErrorM) || good.ok != static_cast<int>(circle.length_m.size())) {
    std::fprintf(stderr, "lcdr-bench-estimator: accuracy check FAILED (healthy encoders: max error must be <= %.0f um, "
                 "every estimate OK); no timing is meaningful\n", kMaxErrorM * 1e6);
    return 2;
  }
  std::fflush(out);

  const std::vector<Method> methods = {
      {"closed_form", "RobotModel::forwardKinematics, 3 upper winches", [&] {
         return std::unique_ptr<Runner>(new ClosedFormRunner(*model, circle)); }, kTargetClosedFormUs},
      {"estimator", "Estimator::update, Ceres over 6 winches + filter", [&] {
         return std::unique_ptr<Runner>(new EstimatorRunner(config, circle)); }, kTargetEstimatorUs},
      {"estimator_stuck", "Estimator::update, winch 4 stuck (DEGRADED)", [&] {
         return std::unique_ptr<Runner>(new EstimatorRunner(config, stuck)); }, 0.0},
      {"elastic_fixed_ea", "Estimator::update, elastic, EA x 0.8, identification off", [&] {
         return std::unique_ptr<Runner>(new EstimatorRunner(elastic_fixed, elastic)); }, 0.0},
      {"elastic_identified", "Estimator::update, elastic, EA x 0.8, identification on", [&] {
         return std::unique_ptr<Runner>(new EstimatorRunner(elastic_identified, elastic)); }, 0.0},
      {"compliance_update", "ComplianceIdentifier::update alone", [&] {
         return std::unique_ptr<Runner>(new ComplianceRunner(*model, elastic)); }, 0.0},
  };

  // 2. Google Benchmark.
  for (const Method& m : methods) {
    benchmark::RegisterBenchmark(m.name.c_str(), [&m](benchmark::State& state) {
      auto runner = m.make();
      for (auto _ : state) runner->step();
      state.SetItemsProcessed(state.iterations());
      state.SetLabel(m.label);
    })->Unit(benchmark::kMicrosecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::fflush(stdout);

  // 3. Summary.
  const int passes = options.quick ? 1 : 5;
  const double overhead_ns = lcdr::bench::clockOverheadNs();
  std::fprintf(out, "\nTime per update: each timed with steady_clock, %d pass%s over the circle after one warm-up "
               "pass, clock overhead %.0f ns subtracted\n", passes, passes == 1 ? "" : "es", overhead_ns);
  std::fprintf(out, "  %-18s %11s %11s %11s %11s   target\n", "method", "median", "mean", "p90", "p99");
  bool all_met = true;
  for (const Method& m : methods) {
    const Timing t = timeUpdates(m, circle.length_m.size(), passes, overhead_ns);
    std::string verdict = "-";
    if (m.target_us > 0.0) {
      const bool met = t.median_ns <= m.target_us * 1e3;
      all_met = all_met && met;
      char buffer[64];
      std::snprintf(buffer, sizeof buffer, "<= %.1f us median: %s", m.target_us, met ? "MET" : "MISSED");
      verdict = buffer;
    }
    std::fprintf(out, "  %-18s %s %s %s %s   %s\n", m.name.c_str(), formatTime(t.median_ns).c_str(),
                 formatTime(t.mean_ns).c_str(), formatTime(t.p90_ns).c_str(), formatTime(t.p99_ns).c_str(),
                 verdict.c_str());
  }
  const Timing self = selfReported(config, circle);
  std::fprintf(out, "  %-18s %s %s %s %s   (Estimate::solve_time_us, as published)\n", "self-reported",
               formatTime(self.median_ns).c_str(), formatTime(self.mean_ns).c_str(), formatTime(self.p90_ns).c_str(),
               formatTime(self.p99_ns).c_str());
  std::fprintf(out, "  overall: %s\n", all_met ? "all targets met" : "some targets MISSED");
  return 0;
}
