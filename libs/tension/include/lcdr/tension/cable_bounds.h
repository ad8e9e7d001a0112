// The tension band of each cable for the distribution (Eq. 22) at one pose, with a margin for
// what the model does not know about the centre of mass (docs/model.md §9, "Pair margins").
//
// A drum winds two cables with one pay-out, so the controller sets only their sum; how the sum
// splits between them follows from the moment balance (through a small tilt of the platform on
// elastic cables). If the true centre of mass is r_g + dr instead of the modelled r_g, the
// weight F = m g adds the moment dr x F, and the three pairs' splits d (cable a: +d_i, cable b: -d_i) shift by
// A^-1 (dr x F), A's columns being the moment of a unit split of each pair, m_a - m_b (moment
// rows of W). For |dr| <= r_u the shift of pair i is at most
//   s_i = r_u || e_i^T A^-1 [F]x ||.
// The split does not arrive statically: the tilt that carries it is a lightly damped mode
// (cable damping ratio ~0.02), and a lightly damped mode answers a step with up to twice its
// static value. Both cables' lower bound is raised by 2 s_i (kDynamicFactor); with s_i alone
// the light cable of a pair was seen rocking down to 3 N (docs/stability.md). The weight alone,
// not m (a - g): on the project's paths |a| << g, and a margin that followed the feedback's
// acceleration fed the control loop into the pair tensions (the disturbance with EA x 0.8 then
// settled in 1.18 s instead of 0.23 s).
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "lcdr/tension/tension_solver.h"

namespace lcdr::tension {

class CableBounds {
 public:
  using Matrix6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;

  /// `winch_cables`: the cables each drum winds (model::RobotModel::winchCables()); with
  /// com_uncertainty_m > 0 exactly three drums must wind two cables and none more, as on the
  /// LCDR. weight_n = m g in {O}. Throws std::invalid_argument for a bad index, band,
  /// weight or uncertainty.
  CableBounds(int num_cables, const std::vector<std::vector<int>>& winch_cables, double t_min_n, double t_max_n,
              const Eigen::Vector3d& weight_n, double com_uncertainty_m);

  static constexpr double kDynamicFactor = 2.0;

  /// The bounds at the pose of W (6 x num_cables). Where the pairs' moment arms are (nearly)
  /// singular the margin of the last good pose is kept and it returns false. Allocates nothing.
  bool update(const Matrix6X& W);
  /// update(W), then these bounds for `solver` (the distribution at that pose); nothing
  /// without uncertainty, where the solver keeps its own [t_min, t_max]. Allocates nothing.
  void apply(const Matrix6X& W, TensionSolver& solver);

  const Eigen::VectorXd& lower() const { return lo_; }
  const Eigen::VectorXd& upper() const { return hi_; }
  /// The margin of each pair at the last update() [N] (zero without uncertainty).
  const Eigen::Vector3d& pairMargins() const { return margin_; }
  bool active() const { return r_u_ > 0.0; }

 private:
  std::vector<std::array<int, 2>> pairs_;
  double t_min_n_, t_max_n_, r_u_;
  Eigen::Matrix3d weight_skew_;   // [m g]x
  Eigen::VectorXd lo_, hi_;
  Eigen::Vector3d margin_ = Eigen::Vector3d::Zero();
};

}  // namespace lcdr::tension
