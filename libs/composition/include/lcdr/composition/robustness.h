// The robustness suite: simulated robots that differ from the model the chain uses, run
// through the in-process composition, with the figures from SIM_TRUTH against the mission's
// path and pass/fail against the targets below.
//
// A case file (config/robustness/*.yaml) changes the simulated robot only:
//   name: ea_x0.5
//   description: cable stiffness EA x 0.5
//   sim:                          # every key optional; unchanged when absent
//     ea_scale: 0.5               # robot.cable_axial_stiffness_n x this        (0.1 .. 10)
//     mass_scale: 1.2             # robot.mass_kg x this                        (0.05 .. 20)
//     com_offset_m: [0.01, 0, 0]  # robot.com_offset_m                          (|r_g| <= 0.05)
//     drum_radius_scale: 1.01     # every winch's drum_radius_m x this          (0.9 .. 1.1)
//     drum_dynamics_scale: 0.5    # every drum_inertia_kgm2 and drum_damping_nms x this (0.1 .. 10)
//     encoder_noise_counts: 1.0   # sim.encoder_noise_counts                    (0 .. 10)
//     tension_noise_n: 1.0        # sim.tension_noise_n                         (0 .. 10)
//     extra_delay_ms: 1.0         # sim.extra_delay_ms                          (whole periods)
//
// Targets (per case and scenario):
//   circle (no disturbance)  RMS error <= 0.1 mm, max error <= 0.3 mm
//   every run                no true cable tension below 10 N; no LOST estimate
//   disturbance              settling <= 0.3 s from the onset
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lcdr/config/config.h"
#include "lcdr/scenario/metrics.h"

namespace lcdr::composition {

struct RobotChange {
  std::string name;
  std::string description;
  std::string source;
  double ea_scale = 1.0;
  double mass_scale = 1.0;
  std::optional<Eigen::Vector3d> com_offset_m;
  double drum_radius_scale = 1.0;
  double drum_dynamics_scale = 1.0;   ///< the drums' inertia and damping
  std::optional<double> encoder_noise_counts;
  std::optional<double> tension_noise_n;
  std::optional<double> extra_delay_ms;
};

/// Loads a case file; throws config::ConfigError naming the key, the value and what is valid.
RobotChange loadRobotChange(const std::string& path);

/// The case file of `change` (name, description, every sim key it sets), numbers to 17
/// significant digits: loadRobotChange reads back the same change.
std::string robotChangeYaml(const RobotChange& change);

/// Where a Monte Carlo robot is drawn (lcdr-sweep --monte-carlo): the ranges the robustness
/// suite's cases span, every property at once.
struct RobotRanges {
  double ea_scale_min = 0.5, ea_scale_max = 2.0;               ///< log-uniform
  double mass_scale_min = 0.8, mass_scale_max = 1.2;           ///< uniform
  double com_offset_max_m = 0.01;                              ///< uniform in the ball of this radius
  double drum_radius_scale_min = 0.99, drum_radius_scale_max = 1.01;   ///< uniform (all drums alike)
  double encoder_noise_max_counts = 1.0;                       ///< uniform from 0
  double tension_noise_max_n = 1.0;                            ///< uniform from 0
  int extra_delay_max_ms = 1;                                  ///< whole milliseconds, uniform over 0..max
};

/// `count` robots drawn from `ranges`, named mc<seed>_<i>; the same seed gives the same robots
/// on every platform (the draws use the generator's bits directly, not the standard library's
/// distributions, whose algorithms differ between implementations).
std::vector<RobotChange> drawRobotChanges(int count, std::uint64_t seed, const RobotRanges& ranges = {});

/// The simulated robot's config: `model` with `change` applied. Throws config::ConfigError if
/// the result is not a valid config (the same checks as a config file).
config::LcdrConfig applyRobotChange(const config::LcdrConfig& model, const RobotChange& change);

struct Targets {
  double rms_error_m = 0.1e-3;
  double max_error_m = 0.3e-3;
  double min_tension_n = 10.0;
  double settling_s = 0.3;
};

/// One run of the suite.
struct SuiteRow {
  std::string case_name, description, scenario;
  bool disturbance = false;
  bool completed = false;            ///< the run ended normally (mission accepted, not abandoned)
  std::string message;
  scenario::Metrics metrics;
  std::int64_t estimates_lost = 0, estimates_degraded = 0;
  double realtime_factor = 0.0;
  // Pass/fail per target; unset = not applicable.
  std::optional<bool> rms_ok, max_ok, settling_ok;
  bool tension_ok = false, lost_ok = false;
  bool pass() const;
};

/// Fills the pass/fail fields of `row` from its figures.
void judge(SuiteRow& row, const Targets& targets);

/// Writes DIR/robustness.md (the table, the targets, the failures named) and
/// DIR/robustness.png (max error and min tension per case, gnuplot; skipped without it).
/// Returns the path of robustness.md.
std::string writeRobustnessReport(const std::vector<SuiteRow>& rows, const Targets& targets,
                                  const std::string& dir, const std::string& gnuplot);

}  // namespace lcdr::composition
