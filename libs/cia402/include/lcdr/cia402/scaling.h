// Unit conversions between the LCM side (SI, per winch) and the CiA 402 objects of a drive:
//   0x6071 target torque, 0x6077 torque actual: INT16, per mille of the rated torque 0x6076;
//   0x6064 position actual: INT32 counts; 0x606C velocity actual: INT32 counts/s.
// The encoder turns with the drum: counts_per_rev counts per drum revolution
// (robot.winches[*].encoder_counts_per_rev), so one count is 2 pi r / counts_per_rev of cable;
// counts grow when the drum pays cable out (CABLE_STATE sign), and zero_offset_counts is the
// reading at zero cable length (per-winch calibration, drives.zero_offset_counts).
// The gear ratio G is motor turns per drum turn: drum torque = G * motor torque.
//
// Motor torque from the CABLE_CMD (the drum model of libs/physics, docs/model.md Table 1):
//   tau_drum = r T_set - J a_ff / r - C v_ff / r,   tau_motor = tau_drum / G
// (J th_dd = r sum T - tau_drum - C th_d with th = pay-out angle: the feedforward terms
// compensate drum inertia J and viscous damping C along the trajectory).
// Tension estimate from the motor current (no load cell), the drum balance inverted with the
// measured cable speed v and acceleration a:  sum T = (G tau_motor + C v / r + J a / r) / r.
// (Without the J a term the estimate would follow the commanded torque, and the estimator's
// stretch compensation would feed the command straight back into the pose: an algebraic loop
// that the Kalman velocity amplifies.)
#pragma once

#include <cstdint>
#include <vector>

#include "lcdr/config/config.h"

namespace lcdr::cia402 {

struct WinchScaling {
  double drum_radius_m = 0.02;
  double gear_ratio = 1.0;
  double rated_torque_nm = 1.0;       ///< 0x6076 (motor side)
  double counts_per_rev = 16384.0;    ///< per drum revolution
  double zero_offset_counts = 0.0;
  double drum_inertia_kgm2 = 0.0;
  double drum_damping_nms = 0.0;

  double countsPerMetre() const;
};

/// tau_motor [N m] for a winch tension setpoint and the feedforward speed/acceleration.
double motorTorqueNm(const WinchScaling& s, double tension_n, double speed_ff_mps, double accel_ff_mps2);
/// Per-mille of the rated torque, rounded and clipped to +-limit_permille (0x6072). False if
/// the input is not finite (then nothing is to be sent).
bool torqueToPermille(const WinchScaling& s, double motor_torque_nm, int limit_permille, std::int16_t& out);
double permilleToTorqueNm(const WinchScaling& s, std::int16_t permille);

double countsToLengthM(const WinchScaling& s, std::int32_t counts);
std::int32_t lengthToCounts(const WinchScaling& s, double length_m);
double countsPerSecondToSpeedMps(const WinchScaling& s, std::int32_t counts_per_s);
std::int32_t speedToCountsPerSecond(const WinchScaling& s, double speed_mps);

/// Winch tension estimated from the motor torque and the measured speed and acceleration of
/// the cable (>= 0): the drum balance inverted, sum T = (G tau + C v / r + J a / r) / r.
double tensionFromMotorTorque(const WinchScaling& s, double motor_torque_nm, double speed_mps, double accel_mps2 = 0.0);
/// The winch tension setpoint whose drum torque equals G tau_motor (no feedforward): what an
/// emulated drive hands to the physics (libs/physics drum model).
double drumTensionEquivalent(const WinchScaling& s, double motor_torque_nm);

/// Per winch scaling from the config (robot.winches and the drives: section).
std::vector<WinchScaling> winchScalings(const config::LcdrConfig& config);

}  // namespace lcdr::cia402
