// The only translation unit that includes Ceres (autodiff instantiations are slow to
// compile; keeping them here keeps the rest of the library Ceres-free).
#include "winch_length_fit.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <ceres/ceres.h>

namespace lcdr::estimation::detail {
namespace {

constexpr double kNearConvergedSigma = 0.01;   // see solve()

// Shared between the solver and every cost functor: written before each solve.
struct FitData {
  Eigen::VectorXd z_m;      // measured winch lengths [m]
  Eigen::VectorXd active;   // 1 = winch in the fit, 0 = excluded
};

// r_w = a_w (L_w(p_OM) - z_w) / sigma_w, L_w = mean over the winch's cables k of
// |p_OM + b_k - a_k| = |p_OM - s_k| with s_k = a_k - b_k (Eq. 3-4 and 7-8).
struct WinchLengthResidual {
  const FitData* data;
  int winch;
  double inv_sigma;                       // 1 / sigma_w [1/m]
  std::vector<Eigen::Vector3d> s_O;       // s_k of the winch's cables, in {O}

  template <class T>
  bool operator()(const T* const p_OM, T* residual) const {
    T sum(0.0);
    for (const Eigen::Vector3d& s : s_O) {
      const T dx = p_OM[0] - s.x();
      const T dy = p_OM[1] - s.y();
      const T dz = p_OM[2] - s.z();
      sum += ceres::sqrt(dx * dx + dy * dy + dz * dz);
    }
    const T length = sum / static_cast<double>(s_O.size());
    residual[0] = (length - data->z_m[winch]) * (data->active[winch] * inv_sigma);
    return true;
  }
};

// The same residual for a robot whose pairs are not exact parallelograms (docs/model.md
// §15): L_w(p_OM) then includes the platform's rotation R_OM(p_OM), solved by Newton inside
// the model, so the residual and its Jacobian come from RobotModel (winchLengths and the
// implicit-function winchLengthJacobian) rather than from automatic differentiation.
// One evaluation serves all winches: the model's lengths and Jacobian at the last p_OM are
// cached (Ceres evaluates the residual blocks one after another at the same point).
struct ModelCache {
  const model::RobotModel* model = nullptr;
  Eigen::Vector3d p = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d p_jacobian = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::VectorXd s;
  Eigen::MatrixX3d J;
};

class GeneralWinchLengthResidual final : public ceres::SizedCostFunction<1, 3> {
 public:
  GeneralWinchLengthResidual(const FitData* data, ModelCache* cache, int winch, double inv_sigma)
      : data_(data), cache_(cache), winch_(winch), inv_sigma_(inv_sigma) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Vector3d p(parameters[0][0], parameters[0][1], parameters[0][2]);
    if (!(p == cache_->p)) {
      cache_->model->winchLengths(p, cache_->s);
      cache_->p = p;
    }
    const double scale = data_->active[winch_] * inv_sigma_;
    residuals[0] = (cache_->s[winch_] - data_->z_m[winch_]) * scale;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      if (!(p == cache_->p_jacobian)) {
        cache_->model->winchLengthJacobian(p, cache_->J);
        cache_->p_jacobian = p;
      }
      for (int j = 0; j < 3; ++j) jacobians[0][j] = cache_->J(winch_, j) * scale;
    }
    return std::isfinite(residuals[0]);
  }

 private:
  const FitData* data_;
  ModelCache* cache_;
  int winch_;
  double inv_sigma_;
};

}  // namespace

struct WinchLengthFit::Impl {
  FitData data;
  std::unique_ptr<model::RobotModel> model;   // a copy, for the general residual
  ModelCache cache;
  double p_OM[3] = {0.0, 0.0, 0.0};   // the parameter block Ceres reads and writes
  double near_converged_step_m = 0.0;
  ceres::Context* context = nullptr;  // owned (Problem::Options::context does not own)
  std::unique_ptr<ceres::Problem> problem;
  ceres::Solver::Options options;
  ceres::Solver::Summary summary;

  ~Impl() {
    problem.reset();   // before the context it uses
    delete context;
  }
};

WinchLengthFit::WinchLengthFit(const model::RobotModel& model, const Eigen::VectorXd& sigma_m,
                               double loss_scale_sigma, int max_iterations)
    : impl_(std::make_unique<Impl>()) {
  const int n_w = model.numWinches();
  if (sigma_m.size() != n_w || !sigma_m.allFinite() || !(sigma_m.minCoeff() > 0.0)) {
    throw std::invalid_argument("WinchLengthFit: need one finite sigma > 0 per winch");
  }
  if (!(std::isfinite(loss_scale_sigma) && loss_scale_sigma > 0.0)) {
    throw std::invalid_argument("WinchLengthFit: loss scale must be finite and > 0, got " +
                                std::to_string(loss_scale_sigma));
  }
  if (max_iterations < 1) {
    throw std::invalid_argument("WinchLengthFit: max_iterations must be >= 1, got " +
                                std::to_string(max_iterations));
  }
  Impl& im = *impl_;
  im.data.z_m = Eigen::VectorXd::Zero(n_w);
  im.data.active = Eigen::VectorXd::Ones(n_w);
  im.context = ceres::Context::Create();
  im.near_converged_step_m = kNearConvergedSigma * sigma_m.minCoeff();

  ceres::Problem::Options problem_options;
  problem_options.context = im.context;
  im.problem = std::make_unique<ceres::Problem>(problem_options);
  if (!model.isParallelogram()) {
    im.model = std::make_unique<model::RobotModel>(model);
    im.cache.model = im.model.get();
    im.cache.s = Eigen::VectorXd::Zero(n_w);
    im.cache.J = Eigen::MatrixX3d::Zero(n_w, 3);
  }
  for (int w = 0; w < n_w; ++w) {
    if (!model.isParallelogram()) {
      auto* cost = new GeneralWinchLengthResidual(&im.data, &im.cache, w, 1.0 / sigma_m[w]);
      im.problem->AddResidualBlock(cost, new ceres::CauchyLoss(loss_scale_sigma), im.p_OM);
      continue;
    }
    auto* functor = new WinchLengthResidual{&im.data, w, 1.0 / sigma_m[w], {}};
    for (int k : model.winchCables()[static_cast<std::size_t>(w)]) {
      functor->s_O.push_back(model.anchors().col(k) - model.attachments().col(k));
    }
    auto* cost = new ceres::AutoDiffCostFunction<WinchLengthResidual, 1, 3>(functor);
    // Residuals are in sigmas, so the Cauchy scale is too.
    im.problem->AddResidualBlock(cost, new ceres::CauchyLoss(loss_scale_sigma), im.p_OM);
  }

  ceres::Solver::Options& o = im.options;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = max_iterations;
  o.num_threads = 1;
  o.minimizer_progress_to_stdout = false;
  o.logging_type = ceres::SILENT;
  // Tolerances. Noise-free lengths must give p_OM to 1e-9 m: Ceres stops on a step
  // below parameter_tolerance * |p_OM| (~0.5 m) without taking it, so 1e-10 leaves
  // <= 5e-11 m. With noise the cost is ~1 per winch (residuals in sigmas) and a relative
  // change of function_tolerance = 1e-6 means an error of ~1e-3 sigma (Ceres' default).
  o.parameter_tolerance = 1e-10;
  o.function_tolerance = 1e-6;
  o.gradient_tolerance = 1e-10;
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("WinchLengthFit: " + why);
}

WinchLengthFit::~WinchLengthFit() = default;

FitResult WinchLengthFit::solve(const Eigen::VectorXd& z_m, const Eigen::VectorXd& active,
                                Eigen::Vector3d& p_OM) {
  Impl& im = *impl_;
  FitResult result;
  if (z_m.size() != im.data.z_m.size() || active.size() != im.data.active.size() || !p_OM.allFinite()) {
    return result;
  }
  im.data.z_m = z_m;       // same size: no allocation
  im.data.active = active;
  im.p_OM[0] = p_OM.x();
  im.p_OM[1] = p_OM.y();
  im.p_OM[2] = p_OM.z();
  ceres::Solve(im.options, im.problem.get(), &im.summary);
  const Eigen::Vector3d p(im.p_OM[0], im.p_OM[1], im.p_OM[2]);
  result.iterations = static_cast<int>(im.summary.iterations.size()) - 1;   // [0] is the start
  if (result.iterations < 0) result.iterations = 0;
  result.cost = im.summary.final_cost;
  result.usable = im.summary.termination_type != ceres::FAILURE && p.allFinite() &&
                  std::isfinite(result.cost);
  // Ceres drops the second-order (Triggs) correction of a robust loss whose rho'' < 0,
  // as Cauchy's always is, so near the optimum the steps are IRLS steps and converge
  // linearly (rate ~2 (r/s)^2 for residuals r ~ 1 sigma, loss scale s = 3 sigma). A fit
  // stopped by the iteration limit whose last step was below kNearConvergedSigma
  // encoder sigmas has a remaining error below that too (rate < 1/2): it counts as
  // converged.
  const bool near_converged = im.summary.termination_type == ceres::NO_CONVERGENCE &&
                              !im.summary.iterations.empty() &&
                              im.summary.iterations.back().step_norm <= im.near_converged_step_m;
  result.converged =
      result.usable && (im.summary.termination_type == ceres::CONVERGENCE || near_converged);
  if (result.usable) p_OM = p;
  return result;
}

}  // namespace lcdr::estimation::detail
