// The LCDR paper's test trajectory: a horizontal circle timed by the quintic.
//
// Eq. 23-26 of the LCDR paper (docs/model.md §7), for a centre C = (cx, cy, cz) in {O},
// radius r and duration T:
//
//   beta(t) = 2 pi s(t/T),  s the quintic of Eq. 23 (lcdr/trajectory/quintic.h)   (Eq. 23)
//   x = cx + r cos beta,  y = cy + r sin beta,  z = cz                              (Eq. 24-26)
//
// and, by the chain rule (exact, no finite differences), with beta' = 2 pi s'(t/T) / T and
// beta'' = 2 pi s''(t/T) / T^2:
//
//   v = r beta'  (-sin beta, cos beta, 0)
//   a = r beta'' (-sin beta, cos beta, 0) - r beta'^2 (cos beta, sin beta, 0).
//
// The circle starts at beta = 0, i.e. at (cx + r, cy, cz), at rest, and ends there at rest
// with beta(T) = 2 pi exactly. Before t = 0 and after t = T it holds that point at rest.
// The paper's circle (paperCircle()) has C = (-0.1, 0, -0.4) m, r = 0.1 m, T = 5 s, so it
// starts and ends at (0, 0, -0.4) (we follow Eq. 24, not the paper's text; docs/model.md §7).
#pragma once

#include <Eigen/Core>

#include "lcdr/trajectory/sample.h"

namespace lcdr::trajectory {

class CircleTrajectory {
 public:
  /// p_OC: centre C of the circle in {O} [m]; the circle lies in the plane z = p_OC.z().
  /// Throws std::invalid_argument for a non-finite centre or a radius or duration that is
  /// not finite and > 0.
  CircleTrajectory(const Eigen::Vector3d& p_OC, double radius_m, double duration_s);

  /// p, v, a of M at time t_s from the start of the circle. Allocation-free.
  Sample evaluate(double t_s) const noexcept;

  /// beta(t) = 2 pi s(t/T) [rad] (Eq. 23), clamped to [0, 2 pi]; beta(T) = 2 pi exactly.
  double beta_rad(double t_s) const noexcept;

  const Eigen::Vector3d& centre_O() const noexcept { return p_OC_; }
  double radius_m() const noexcept { return radius_m_; }
  double duration_s() const noexcept { return duration_s_; }

 private:
  Eigen::Vector3d p_OC_;
  double radius_m_;
  double duration_s_;
};

/// The circle of the paper's experiment (docs/model.md §7): centre (-0.1, 0, -0.4) m,
/// radius 0.1 m, 5 s; starts and ends at (0, 0, -0.4) m.
CircleTrajectory paperCircle();

}  // namespace lcdr::trajectory
