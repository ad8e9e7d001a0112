#include "lcdr/trajectory/quintic.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace lcdr::trajectory {

namespace {

// Throws unless value is finite and > 0; `name` is the argument's name in the message.
void requirePositiveFinite(const char* function, const char* name, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    std::ostringstream msg;
    msg << function << ": " << name << " must be finite and > 0, got " << value;
    throw std::invalid_argument(msg.str());
  }
}

}  // namespace

TimeScaling quinticScaling(double tau) noexcept {
  // Clamp: at rest at s = 0 before the start and at s = 1 (exactly) after the end.
  if (tau <= 0.0) return {0.0, 0.0, 0.0};
  if (tau >= 1.0) return {1.0, 0.0, 0.0};
  // Eq. 23 of the LCDR paper, exact coefficients, in factored form.
  const double one_minus = 1.0 - tau;
  TimeScaling q;
  q.s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));   // 10 tau^3 - 15 tau^4 + 6 tau^5
  q.ds_dtau = 30.0 * tau * tau * one_minus * one_minus;          // 30 tau^2 (1 - tau)^2
  q.d2s_dtau2 = 60.0 * tau * one_minus * (1.0 - 2.0 * tau);      // 60 tau (1 - tau)(1 - 2 tau)
  return q;
}

double minimumQuinticDuration(double distance_m, double max_speed_mps, double max_accel_mps2) {
  if (!(std::isfinite(distance_m) && distance_m >= 0.0)) {
    std::ostringstream msg;
    msg << "minimumQuinticDuration: distance_m must be finite and >= 0, got " << distance_m;
    throw std::invalid_argument(msg.str());
  }
  requirePositiveFinite("minimumQuinticDuration", "max_speed_mps", max_speed_mps);
  requirePositiveFinite("minimumQuinticDuration", "max_accel_mps2", max_accel_mps2);
  // Peak speed 15/8 D/T <= v_max and peak acceleration 10/sqrt(3) D/T^2 <= a_max.
  const double t_speed_s = kQuinticPeakSpeedFactor * distance_m / max_speed_mps;
  const double t_accel_s = std::sqrt(kQuinticPeakAccelFactor * distance_m / max_accel_mps2);
  return std::max(t_speed_s, t_accel_s);
}

PointToPoint::PointToPoint(const Eigen::Vector3d& p_O0, const Eigen::Vector3d& p_O1,
                           double duration_s)
    : p_O0_(p_O0), p_O1_(p_O1), duration_s_(duration_s) {
  if (!p_O0.allFinite() || !p_O1.allFinite()) {
    throw std::invalid_argument("PointToPoint: p_O0 and p_O1 must be finite");
  }
  requirePositiveFinite("PointToPoint", "duration_s", duration_s);
}

Sample PointToPoint::evaluate(double t_s) const noexcept {
  const TimeScaling q = quinticScaling(t_s / duration_s_);
  const Eigen::Vector3d d_O = p_O1_ - p_O0_;
  Sample out;
  // p = p0 + D s(t/T); v = D s'(t/T) / T; a = D s''(t/T) / T^2. At s = 1 this is p1 up to
  // rounding of p0 + (p1 - p0); return p1 itself there so the hold after the end is exact.
  out.p_OM = q.s >= 1.0 ? p_O1_ : Eigen::Vector3d(p_O0_ + q.s * d_O);
  out.v_OM = (q.ds_dtau / duration_s_) * d_O;
  out.a_OM = (q.d2s_dtau2 / (duration_s_ * duration_s_)) * d_O;
  return out;
}

}  // namespace lcdr::trajectory
