#include "slsqp_baseline.h"

#include <stdexcept>
#include <string>

namespace lcdr::bench {
namespace {

void check(nlopt_result code, const char* what) {
  if (code < 0) {
    throw std::runtime_error(std::string("SlsqpBaseline: ") + what + " failed: " +
                             nlopt_result_to_string(code));
  }
}

}  // namespace

SlsqpBaseline::SlsqpBaseline(int num_cables, double t_min_n, double t_max_n,
                             const SlsqpOptions& options)
    : num_cables_(num_cables) {
  if (num_cables <= 6) {
    throw std::invalid_argument("SlsqpBaseline: num_cables must be > 6, got " +
                                std::to_string(num_cables));
  }
  opt_ = nlopt_create(NLOPT_LD_SLSQP, static_cast<unsigned>(num_cables));
  if (opt_ == nullptr) throw std::runtime_error("SlsqpBaseline: nlopt_create failed");
  try {
    check(nlopt_set_min_objective(opt_, &SlsqpBaseline::objective, this), "set_min_objective");
    const double tol[6] = {options.equality_tol_n, options.equality_tol_n,
                           options.equality_tol_n, options.equality_tol_n,
                           options.equality_tol_n, options.equality_tol_n};
    check(nlopt_add_equality_mconstraint(opt_, 6, &SlsqpBaseline::equalities, this, tol),
          "add_equality_mconstraint");
    check(nlopt_set_lower_bounds1(opt_, t_min_n), "set_lower_bounds");
    check(nlopt_set_upper_bounds1(opt_, t_max_n), "set_upper_bounds");
    check(nlopt_set_xtol_rel(opt_, options.xtol_rel), "set_xtol_rel");
    check(nlopt_set_ftol_rel(opt_, options.ftol_rel), "set_ftol_rel");
    check(nlopt_set_maxeval(opt_, options.max_evaluations), "set_maxeval");
  } catch (...) {
    nlopt_destroy(opt_);
    throw;
  }
}

SlsqpBaseline::~SlsqpBaseline() { nlopt_destroy(opt_); }

SlsqpResult SlsqpBaseline::solve(const model::Matrix6Xd& W, const model::Vector6d& w,
                                 Eigen::VectorXd& t) {
  SlsqpResult result;
  if (W.cols() != num_cables_ || t.size() != num_cables_) {
    result.code = NLOPT_INVALID_ARGS;
    return result;
  }
  W_ = &W;
  w_ = &w;
  evaluations_ = 0;
  double f = 0.0;
  result.code = nlopt_optimize(opt_, t.data(), &f);
  result.evaluations = evaluations_;
  W_ = nullptr;
  w_ = nullptr;
  return result;
}

double SlsqpBaseline::objective(unsigned n, const double* x, double* gradient, void* data) {
  auto* self = static_cast<SlsqpBaseline*>(data);
  ++self->evaluations_;
  const Eigen::Map<const Eigen::VectorXd> t(x, n);
  if (gradient != nullptr) Eigen::Map<Eigen::VectorXd>(gradient, n) = 2.0 * t;   // d f / d t
  return t.squaredNorm();   // f = sum_k t_k^2
}

void SlsqpBaseline::equalities(unsigned m, double* result, unsigned n, const double* x,
                               double* gradient, void* data) {
  auto* self = static_cast<SlsqpBaseline*>(data);
  const model::Matrix6Xd& W = *self->W_;
  const Eigen::Map<const Eigen::VectorXd> t(x, n);
  Eigen::Map<model::Vector6d> h(result);
  h = W * t - *self->w_;   // h(t) = W t - w, m = 6
  if (gradient != nullptr) {
    // NLopt wants d h_i / d t_j at gradient[i * n + j] (row-major m x n): that is W.
    Eigen::Map<Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>>(gradient, m, n) = W;
  }
}

}  // namespace lcdr::bench
