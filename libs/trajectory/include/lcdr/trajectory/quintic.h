// Quintic (minimum-jerk) time scaling and the rest-to-rest point-to-point move built on it.
//
// The LCDR paper times its circle with the quintic (Eq. 23 of the LCDR paper)
//
//   s(tau)        = 10 tau^3 - 15 tau^4 + 6 tau^5                 tau = t / T in [0, 1]
//   ds/dtau       = 30 tau^2 (1 - tau)^2
//   d2s/dtau2     = 60 tau (1 - tau) (1 - 2 tau)
//
// s goes from 0 to 1 with ds/dtau = d2s/dtau2 = 0 at both ends, so anything timed by it
// starts and ends at rest. Its peaks (used to size a move against speed and acceleration
// limits):
//   max ds/dtau   = 15/8            at tau = 1/2
//   max |d2s/dtau2| = 10/sqrt(3)    at tau = (3 -+ sqrt(3)) / 6
// (d3s/dtau3 = 60 - 360 tau + 360 tau^2 vanishes there, and tau (1 - tau) = 1/6).
//
// Eq. 23 as printed in the paper rounds the coefficients (0.5026 t^3 - ...) and ends at
// 6.39 rad instead of 2 pi; this library always uses the exact form above.
#pragma once

#include <Eigen/Core>

#include "lcdr/trajectory/sample.h"

namespace lcdr::trajectory {

/// Peak of ds/dtau of the quintic: a move of length D over T peaks at 15/8 D/T [m/s].
inline constexpr double kQuinticPeakSpeedFactor = 15.0 / 8.0;
/// Peak of |d2s/dtau2| of the quintic: 10/sqrt(3); peak acceleration 10/sqrt(3) D/T^2.
inline constexpr double kQuinticPeakAccelFactor = 5.773502691896257645;  // 10/sqrt(3)

/// Value and derivatives of a time scaling with respect to its normalised time tau.
struct TimeScaling {
  double s = 0.0;           ///< s(tau) [-]
  double ds_dtau = 0.0;     ///< ds/dtau [-]
  double d2s_dtau2 = 0.0;   ///< d2s/dtau2 [-]
};

/// The quintic time scaling of Eq. 23 of the LCDR paper at normalised time tau.
/// Clamped outside [0, 1]: tau <= 0 gives s = 0, tau >= 1 gives s = 1 exactly, both with
/// zero derivatives (so s(1) = 1 without rounding and beta(T) = 2 pi exactly). A NaN tau
/// gives NaN.
TimeScaling quinticScaling(double tau) noexcept;

/// Smallest duration T [s] of a rest-to-rest quintic move of length distance_m whose peak
/// speed 15/8 D/T and peak acceleration 10/sqrt(3) D/T^2 stay within the limits:
///
///   T = max( 15/8 D / v_max ,  sqrt( 10/sqrt(3) D / a_max ) ).
///
/// Returns 0 for distance_m = 0. Throws std::invalid_argument if distance_m is negative or
/// non-finite, or if a limit is non-finite or not > 0.
double minimumQuinticDuration(double distance_m, double max_speed_mps, double max_accel_mps2);

/// Straight-line rest-to-rest move of M from p_O0 to p_O1 in duration_s, timed by the quintic:
///   p(t) = p0 + (p1 - p0) s(t/T),  v = (p1 - p0) s'(t/T) / T,  a = (p1 - p0) s''(t/T) / T^2.
/// Before t = 0 it holds p0, after t = T it holds p1, both at rest.
class PointToPoint {
 public:
  /// Throws std::invalid_argument for non-finite points or a duration that is not finite
  /// and > 0.
  PointToPoint(const Eigen::Vector3d& p_O0, const Eigen::Vector3d& p_O1, double duration_s);

  /// Allocation-free; t_s is measured from the start of the move.
  Sample evaluate(double t_s) const noexcept;

  const Eigen::Vector3d& start_O() const noexcept { return p_O0_; }
  const Eigen::Vector3d& end_O() const noexcept { return p_O1_; }
  double duration_s() const noexcept { return duration_s_; }

 private:
  Eigen::Vector3d p_O0_;
  Eigen::Vector3d p_O1_;
  double duration_s_;
};

}  // namespace lcdr::trajectory
