// Private to lcdr::estimation: the Ceres least-squares refinement of p_OM from the winch
// lengths. All of Ceres (and its automatic differentiation) lives in winch_length_fit.cpp,
// behind this Ceres-free interface.
//
// Problem (docs/model.md §4: the redundant lengths refine the closed form):
//
//   minimise over p_OM   sum_w  rho( r_w(p_OM)^2 ),   r_w = a_w (L_w(p_OM) - z_w) / sigma_w
//
// with L_w the winch length of the inverse kinematics (Eq. 3-9 and docs/model.md §15: the mean length of the
// cables winch w winds), z_w the measured (stretch-compensated) length, sigma_w the encoder
// standard deviation [m], a_w = 1 for a winch in the fit and 0 for an excluded one, and rho
// Ceres' Cauchy loss of scale s (in sigmas): rho(q) = s^2 log(1 + q / s^2).
//
// The ceres::Problem (one parameter block p_OM, one residual block per winch) is built
// once; each solve only writes z and a, which the cost functors read through a pointer.
#pragma once

#include <memory>

#include <Eigen/Core>

#include "lcdr/model/robot_model.h"

namespace lcdr::estimation::detail {

struct FitResult {
  bool usable = false;   ///< Ceres returned a finite point (converged or out of iterations)
  bool converged = false;   ///< ... and met its convergence tolerances
  int iterations = 0;    ///< Ceres iterations (successful and unsuccessful steps)
  double cost = 0.0;     ///< final robust cost, 1/2 sum rho
};

class WinchLengthFit {
 public:
  /// sigma_m: encoder std dev per winch [m] (> 0); loss_scale_sigma: Cauchy scale in sigmas
  /// (> 0); max_iterations >= 1. Throws std::invalid_argument otherwise.
  WinchLengthFit(const model::RobotModel& model, const Eigen::VectorXd& sigma_m,
                 double loss_scale_sigma, int max_iterations);
  ~WinchLengthFit();
  WinchLengthFit(const WinchLengthFit&) = delete;
  WinchLengthFit& operator=(const WinchLengthFit&) = delete;

  /// Refines p_OM (in: initial guess, out: solution) against the lengths z_m with the
  /// winch weights `active` (1 = in the fit, 0 = excluded), both of size numWinches().
  FitResult solve(const Eigen::VectorXd& z_m, const Eigen::VectorXd& active, Eigen::Vector3d& p_OM);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lcdr::estimation::detail
