#include "lcdr/trajectory/circle.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "lcdr/trajectory/quintic.h"

namespace lcdr::trajectory {

namespace {

constexpr double kTwoPi = 6.283185307179586476925;

void requirePositiveFinite(const char* name, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    std::ostringstream msg;
    msg << "CircleTrajectory: " << name << " must be finite and > 0, got " << value;
    throw std::invalid_argument(msg.str());
  }
}

}  // namespace

CircleTrajectory::CircleTrajectory(const Eigen::Vector3d& p_OC, double radius_m,
                                   double duration_s)
    : p_OC_(p_OC), radius_m_(radius_m), duration_s_(duration_s) {
  if (!p_OC.allFinite()) {
    throw std::invalid_argument("CircleTrajectory: centre p_OC must be finite");
  }
  requirePositiveFinite("radius_m", radius_m);
  requirePositiveFinite("duration_s", duration_s);
}

double CircleTrajectory::beta_rad(double t_s) const noexcept {
  return kTwoPi * quinticScaling(t_s / duration_s_).s;   // Eq. 23
}

Sample CircleTrajectory::evaluate(double t_s) const noexcept {
  // Eq. 23: beta = 2 pi s(t/T); chain rule for its time derivatives.
  const TimeScaling q = quinticScaling(t_s / duration_s_);
  const double beta = kTwoPi * q.s;                                          // [rad]
  const double beta_dot = kTwoPi * q.ds_dtau / duration_s_;                  // [rad/s]
  const double beta_ddot = kTwoPi * q.d2s_dtau2 / (duration_s_ * duration_s_);  // [rad/s^2]
  const double c = std::cos(beta);
  const double s = std::sin(beta);
  const double r = radius_m_;

  Sample out;
  // Eq. 24-26: x = cx + r cos beta, y = cy + r sin beta, z = cz.
  out.p_OM = p_OC_ + Eigen::Vector3d(r * c, r * s, 0.0);
  // v = r beta' (-sin beta, cos beta, 0).
  out.v_OM = Eigen::Vector3d(-r * beta_dot * s, r * beta_dot * c, 0.0);
  // a = r beta'' (-sin beta, cos beta, 0) - r beta'^2 (cos beta, sin beta, 0).
  const double centripetal = r * beta_dot * beta_dot;
  out.a_OM = Eigen::Vector3d(-r * beta_ddot * s - centripetal * c,
                             r * beta_ddot * c - centripetal * s, 0.0);
  return out;
}

CircleTrajectory paperCircle() {
  // docs/model.md §7: centre (-0.1, 0, -0.4) m, r = 0.1 m, T = 5 s.
  return CircleTrajectory(Eigen::Vector3d(-0.1, 0.0, -0.4), 0.1, 5.0);
}

}  // namespace lcdr::trajectory
