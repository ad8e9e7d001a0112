// Drive unit conversions against hand-computed values and, over random cases with a fixed
// seed, against the formulas written out independently.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "lcdr/cia402/scaling.h"

namespace lcdr::cia402 {
namespace {

WinchScaling lcdr() {
  WinchScaling s;
  s.drum_radius_m = 0.02;
  s.gear_ratio = 1.0;
  s.rated_torque_nm = 2.5;
  s.counts_per_rev = 16384;
  s.zero_offset_counts = 1000;
  s.drum_inertia_kgm2 = 0.58e-4;
  s.drum_damping_nms = 0.01;
  return s;
}

TEST(Cia402Scaling, HandComputedValues) {
  const WinchScaling s = lcdr();
  // 40 N on a 20 mm drum: 0.8 N m = 320 per mille of 2.5 N m.
  EXPECT_NEAR(motorTorqueNm(s, 40.0, 0.0, 0.0), 0.8, 1e-12);
  std::int16_t pm = 0;
  ASSERT_TRUE(torqueToPermille(s, 0.8, 32767, pm));
  EXPECT_EQ(pm, 320);
  // Feedforward: a = 1 m/s^2, v = 0.1 m/s: J a / r = 2.9e-3, C v / r = 0.05 N m.
  EXPECT_NEAR(motorTorqueNm(s, 40.0, 0.1, 1.0), 0.8 - 0.0029 - 0.05, 1e-12);
  // Clipping at the torque limit 0x6072 and refusal of non-finite values.
  ASSERT_TRUE(torqueToPermille(s, 100.0, 16000, pm));
  EXPECT_EQ(pm, 16000);
  ASSERT_TRUE(torqueToPermille(s, -100.0, 16000, pm));
  EXPECT_EQ(pm, -16000);
  EXPECT_FALSE(torqueToPermille(s, std::nan(""), 16000, pm));
  EXPECT_FALSE(torqueToPermille(s, INFINITY, 16000, pm));
  EXPECT_NEAR(permilleToTorqueNm(s, 320), 0.8, 1e-12);
  // One drum turn = 16384 counts = 2 pi 0.02 m of cable.
  EXPECT_NEAR(countsToLengthM(s, 1000 + 16384), 2.0 * M_PI * 0.02, 1e-12);
  EXPECT_EQ(lengthToCounts(s, 2.0 * M_PI * 0.02), 1000 + 16384);
  EXPECT_NEAR(countsPerSecondToSpeedMps(s, 16384), 2.0 * M_PI * 0.02, 1e-12);
  EXPECT_EQ(speedToCountsPerSecond(s, -2.0 * M_PI * 0.02), -16384);
  // Tension estimate: 0.8 N m at rest -> 40 N; never negative.
  EXPECT_NEAR(tensionFromMotorTorque(s, 0.8, 0.0), 40.0, 1e-12);
  EXPECT_EQ(tensionFromMotorTorque(s, -0.8, 0.0), 0.0);
  EXPECT_NEAR(drumTensionEquivalent(s, 0.8), 40.0, 1e-12);
}

TEST(Cia402Scaling, RandomCasesAgainstIndependentFormulas) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 5000; ++i) {
    WinchScaling s;
    s.drum_radius_m = 0.005 + 0.1 * u(rng);
    s.gear_ratio = 1.0 + 50.0 * u(rng);
    s.rated_torque_nm = 0.1 + 10.0 * u(rng);
    s.counts_per_rev = std::round(1000 + 1e6 * u(rng));
    s.zero_offset_counts = std::round(-1e5 + 2e5 * u(rng));
    s.drum_inertia_kgm2 = 1e-3 * u(rng);
    s.drum_damping_nms = 0.1 * u(rng);
    const double T = 4000.0 * u(rng), v = -2.0 + 4.0 * u(rng), a = -20.0 + 40.0 * u(rng);
    // Drum torque balance written out: G tau_m = r T - J (a / r) - C (v / r).
    const double expect = (s.drum_radius_m * T - s.drum_inertia_kgm2 * (a / s.drum_radius_m) -
                           s.drum_damping_nms * (v / s.drum_radius_m)) / s.gear_ratio;
    const double tau = motorTorqueNm(s, T, v, a);
    ASSERT_NEAR(tau, expect, 1e-9 * (1.0 + std::abs(expect)));
    std::int16_t pm = 0;
    ASSERT_TRUE(torqueToPermille(s, tau, 32767, pm));
    const double pm_exact = tau * 1000.0 / s.rated_torque_nm;
    if (std::abs(pm_exact) < 32766) {
      ASSERT_LE(std::abs(pm - pm_exact), 0.5 + 1e-9);
    }
    // Length round trip within half a count; metres per count = 2 pi r / cpr.
    const double m_per_count = 2.0 * M_PI * s.drum_radius_m / s.counts_per_rev;
    const double L = 0.05 + 2.0 * u(rng);
    const std::int32_t c = lengthToCounts(s, L);
    ASSERT_NEAR((c - s.zero_offset_counts) * m_per_count, L, 0.5 * m_per_count + 1e-12);
    ASSERT_NEAR(countsToLengthM(s, c), (c - s.zero_offset_counts) * m_per_count, 1e-12);
    ASSERT_NEAR(countsPerSecondToSpeedMps(s, speedToCountsPerSecond(s, v)), v, 0.5 * m_per_count + 1e-12);
    // The tension estimate inverts the drum balance (feedforward = the actual motion).
    ASSERT_NEAR(tensionFromMotorTorque(s, motorTorqueNm(s, T, v, 0.0), v), T, 1e-6 * (1.0 + T));
    ASSERT_NEAR(tensionFromMotorTorque(s, motorTorqueNm(s, T, v, a), v, a), T, 1e-6 * (1.0 + T));
  }
}

}  // namespace
}  // namespace lcdr::cia402
