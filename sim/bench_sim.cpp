// lcdr-bench-sim: the physics alone (no LCM), control steps per second and real-time
// factor for both cable models, at the configured control and physics rates.
// The platform holds the static tensions at (0, 0, -0.4) with a small disturbance so
// that every sub-step does real work.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <CLI/CLI.hpp>

#include "lcdr/config/config.h"
#include "lcdr/physics/platform_sim.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-bench-sim: physics steps per second and real-time factor"};
  std::string config_path = LCDR_DEFAULT_CONFIG;
  double sim_seconds = 5.0;
  int repeats = 3;
  app.add_option("--config", config_path, "robot configuration (YAML)")->capture_default_str();
  app.add_option("--seconds", sim_seconds, "sim time per run [s]")->check(CLI::Range(0.01, 1000.0))->capture_default_str();
  app.add_option("--repeats", repeats, "runs per model (the median is reported)")->check(CLI::Range(1, 100))->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  config::LcdrConfig config;
  try {
    config = config::loadConfig(config_path);
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "lcdr-bench-sim: %s\n", e.what());
    return 2;
  }
  std::printf("physics at %.0f Hz sub-steps under %.0f Hz control, %.1f s of sim time per run, median of %d\n",
              config.rates.physics_rate_hz, config.rates.control_rate_hz, sim_seconds, repeats);
  std::printf("%-8s %14s %14s %16s %12s\n", "model", "steps/s", "substeps/s", "real-time factor", "us/step");
  constexpr double kTargetFactor = 200.0;
  bool all_met = true;
  for (config::CableModel model : {config::CableModel::kIdeal, config::CableModel::kElastic}) {
    std::vector<double> rates;
    int substeps = 1;
    for (int r = 0; r < repeats; ++r) {
      physics::PlatformSim sim(config, model);
      sim.reset(Eigen::Vector3d(0, 0, -0.4), physics::InitialTensions::kStatic);
      sim.setDisturbance(Eigen::Vector3d(0.5, 0.0, 0.0), Eigen::Vector3d(0.0, 0.0, 0.001));
      substeps = sim.substeps();
      const int steps = static_cast<int>(sim_seconds / sim.controlPeriod());
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < steps; ++i) {
        sim.step();
        sim.sense();
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      rates.push_back(steps / wall);
    }
    std::sort(rates.begin(), rates.end());
    const double steps_per_s = rates[rates.size() / 2];
    const double factor = steps_per_s / config.rates.control_rate_hz;
    all_met = all_met && factor >= kTargetFactor;
    std::printf("%-8s %14.0f %14.0f %16.1f %12.2f\n", config::toString(model), steps_per_s, steps_per_s * substeps,
                factor, 1e6 / steps_per_s);
  }
  std::printf("target: real-time factor >= %.0f for both models: %s\n", kTargetFactor, all_met ? "met" : "NOT met");
  return 0;
}
