#include "lcdr/cia402/scaling.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lcdr::cia402 {

double WinchScaling::countsPerMetre() const { return counts_per_rev / (2.0 * M_PI * drum_radius_m); }

double motorTorqueNm(const WinchScaling& s, double tension_n, double speed_ff_mps, double accel_ff_mps2) {
  const double r = s.drum_radius_m;
  const double tau_drum = r * tension_n - s.drum_inertia_kgm2 * accel_ff_mps2 / r - s.drum_damping_nms * speed_ff_mps / r;
  return tau_drum / s.gear_ratio;
}

bool torqueToPermille(const WinchScaling& s, double motor_torque_nm, int limit_permille, std::int16_t& out) {
  const double pm = motor_torque_nm / s.rated_torque_nm * 1000.0;
  if (!std::isfinite(pm)) return false;
  const double lim = std::min<double>(limit_permille, std::numeric_limits<std::int16_t>::max());
  out = static_cast<std::int16_t>(std::lround(std::clamp(pm, -lim, lim)));
  return true;
}

double permilleToTorqueNm(const WinchScaling& s, std::int16_t permille) { return permille * 1e-3 * s.rated_torque_nm; }

double countsToLengthM(const WinchScaling& s, std::int32_t counts) {
  return (static_cast<double>(counts) - s.zero_offset_counts) / s.countsPerMetre();
}

std::int32_t lengthToCounts(const WinchScaling& s, double length_m) {
  return static_cast<std::int32_t>(std::llround(length_m * s.countsPerMetre() + s.zero_offset_counts));
}

double countsPerSecondToSpeedMps(const WinchScaling& s, std::int32_t counts_per_s) {
  return counts_per_s / s.countsPerMetre();
}

std::int32_t speedToCountsPerSecond(const WinchScaling& s, double speed_mps) {
  return static_cast<std::int32_t>(std::llround(speed_mps * s.countsPerMetre()));
}

double tensionFromMotorTorque(const WinchScaling& s, double motor_torque_nm, double speed_mps, double accel_mps2) {
  const double r = s.drum_radius_m;
  return std::max(0.0, (s.gear_ratio * motor_torque_nm + s.drum_damping_nms * speed_mps / r +
                        s.drum_inertia_kgm2 * accel_mps2 / r) / r);
}

double drumTensionEquivalent(const WinchScaling& s, double motor_torque_nm) {
  return s.gear_ratio * motor_torque_nm / s.drum_radius_m;
}

std::vector<cia402::WinchScaling> winchScalings(const config::LcdrConfig& config) {
  std::vector<cia402::WinchScaling> out;
  for (std::size_t w = 0; w < config.robot.winches.size(); ++w) {
    const auto& wc = config.robot.winches[w];
    cia402::WinchScaling s;
    s.drum_radius_m = wc.drum_radius_m;
    s.gear_ratio = config.drives.gear_ratio;
    s.rated_torque_nm = config.drives.rated_torque_nm;
    s.counts_per_rev = wc.encoder_counts_per_rev;
    s.zero_offset_counts = w < config.drives.zero_offset_counts.size() ? config.drives.zero_offset_counts[w] : 0.0;
    s.drum_inertia_kgm2 = wc.drum_inertia_kgm2;
    s.drum_damping_nms = wc.drum_damping_nms;
    out.push_back(s);
  }
  return out;
}

}  // namespace lcdr::cia402
