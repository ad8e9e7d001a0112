// Baseline for the tension benchmark: Eq. 22 of the LCDR paper solved by a general-purpose
// NLP solver, NLopt's SLSQP (NLOPT_LD_SLSQP, Kraft 1988), the closest free analogue of the
// MATLAB fmincon (SQP) that the paper runs at every control step:
//
//     minimise   f(t) = sum_k t_k^2          (gradient 2 t)
//     subject to W t - w = 0                 (6 equality constraints, Jacobian W)
//                t_min <= t_k <= t_max       (bounds)
//
// for a wrench matrix W (6 x m) and a required wrench w (Eq. 16). It is started from the
// t passed in: the previous solution (warm, as the paper's fmincon) or a fixed point (cold).
//
// Benchmark use only: nlopt_optimize allocates its workspace on every call.
#pragma once

#include <nlopt.h>

#include <Eigen/Core>

#include "lcdr/model/robot_model.h"

namespace lcdr::bench {

struct SlsqpOptions {
  // Tight enough that SLSQP lands within ~1e-7 N of the exact optimum on the LCDR's
  // problems (tensions 20..2000 N, f ~ 1e4 N^2); checked against TensionSolver at start-up.
  double xtol_rel = 1e-10;
  double ftol_rel = 1e-12;
  double equality_tol_n = 1e-9;   // |W t - w| per component [N, N m]
  int max_evaluations = 1000;     // safety net; ~5..30 are used
};

struct SlsqpResult {
  nlopt_result code = NLOPT_FAILURE;
  int evaluations = 0;   // objective evaluations (one per SLSQP iteration or line-search step)

  /// Converged on a tolerance, or stopped by rounding (NLOPT_ROUNDOFF_LIMITED, which SLSQP
  /// reports when a warm start is already optimal to rounding; NLopt: "still typically a
  /// useful result"). Not: stopped by the evaluation limit, or any other failure. Whether
  /// the point is right is for the caller to check (the benchmark compares with ours).
  bool ok() const {
    return (code > 0 && code != NLOPT_MAXEVAL_REACHED && code != NLOPT_MAXTIME_REACHED) ||
           code == NLOPT_ROUNDOFF_LIMITED;
  }
};

class SlsqpBaseline {
 public:
  /// Throws std::runtime_error if NLopt rejects the set-up.
  SlsqpBaseline(int num_cables, double t_min_n, double t_max_n, const SlsqpOptions& options = {});
  ~SlsqpBaseline();
  SlsqpBaseline(const SlsqpBaseline&) = delete;   // NLopt holds a pointer to this object
  SlsqpBaseline& operator=(const SlsqpBaseline&) = delete;

  /// Solves Eq. 22 for W (6 x num_cables) and w (6), starting from t (size num_cables),
  /// which receives NLopt's final point (also when it did not converge).
  SlsqpResult solve(const model::Matrix6Xd& W, const model::Vector6d& w, Eigen::VectorXd& t);

 private:
  static double objective(unsigned n, const double* x, double* gradient, void* data);
  static void equalities(unsigned m, double* result, unsigned n, const double* x,
                         double* gradient, void* data);

  nlopt_opt opt_ = nullptr;
  int num_cables_ = 0;
  const model::Matrix6Xd* W_ = nullptr;   // the problem being solved (valid during solve)
  const model::Vector6d* w_ = nullptr;
  int evaluations_ = 0;
};

}  // namespace lcdr::bench
