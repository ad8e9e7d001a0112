#include "lcdr/estimation/compliance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace lcdr::estimation {

ComplianceIdentifier::ComplianceIdentifier(int n_w, const Eigen::VectorXd& encoder_sigma_m,
                                           const ComplianceSettings& settings)
    : settings_(settings) {
  const ComplianceSettings& s = settings_;
  if (!(s.scale_min > 0.0 && s.scale_min <= 1.0 && s.scale_max >= 1.0 && std::isfinite(s.scale_max))) {
    throw std::invalid_argument("compliance scale bounds must satisfy 0 < min <= 1 <= max, got [" +
                                std::to_string(s.scale_min) + ", " + std::to_string(s.scale_max) + "]");
  }
  if (!(s.prior_sigma > 0.0 && std::isfinite(s.prior_sigma))) {
    throw std::invalid_argument("compliance prior sigma must be > 0, got " + std::to_string(s.prior_sigma));
  }
  if (!(s.walk_per_sqrt_s >= 0.0 && std::isfinite(s.walk_per_sqrt_s))) {
    throw std::invalid_argument("compliance random walk must be >= 0, got " + std::to_string(s.walk_per_sqrt_s));
  }
  if (!(s.noise_m > 0.0 && std::isfinite(s.noise_m))) {
    throw std::invalid_argument("compliance noise must be > 0, got " + std::to_string(s.noise_m));
  }
  if (!(s.com_radius_m >= 0.0 && std::isfinite(s.com_radius_m))) {
    throw std::invalid_argument("centre-of-mass radius must be >= 0, got " + std::to_string(s.com_radius_m));
  }
  if (n_w < 1 || encoder_sigma_m.size() != n_w || !encoder_sigma_m.allFinite() || encoder_sigma_m.minCoeff() < 0.0) {
    throw std::invalid_argument("ComplianceIdentifier: need one finite encoder sigma >= 0 per winch");
  }
  inv_var_ = (encoder_sigma_m.array().square() + s.noise_m * s.noise_m).inverse().matrix();
  h_ = Eigen::MatrixX3d::Zero(n_w, 3);
  g_ = Eigen::MatrixX3d::Zero(n_w, 3);
  rp_ = Eigen::VectorXd::Zero(n_w);
  reset();
}

void ComplianceIdentifier::reset() {
  x_ = Eigen::Vector3d(1.0, 0.0, 0.0);
  const double sc = settings_.com_radius_m;
  cov_ = Eigen::Vector3d(settings_.prior_sigma * settings_.prior_sigma, sc * sc, sc * sc).asDiagonal();
  used_ = 0;
  gated_ = 0;
}

double ComplianceIdentifier::sigma() const { return std::sqrt(cov_(0, 0)); }

bool ComplianceIdentifier::update(double dt_s, const Eigen::Ref<const Eigen::VectorXd>& residual_m,
                                  const Eigen::Ref<const Eigen::VectorXd>& regressor_m,
                                  const Eigen::Ref<const Eigen::MatrixX3d>& J,
                                  const Eigen::Ref<const Eigen::VectorXd>& in_fit) {
  if (regressor_m.size() == g_.rows()) {
    g_.col(0) = regressor_m;
    g_.rightCols<2>().setZero();
  } else {
    g_.col(0).setConstant(std::numeric_limits<double>::quiet_NaN());   // refused below, after the walk
  }
  return updateWithCom(dt_s, residual_m, g_, J, in_fit);
}

bool ComplianceIdentifier::updateWithCom(double dt_s, const Eigen::Ref<const Eigen::VectorXd>& residual_m,
                                         const Eigen::Ref<const Eigen::MatrixX3d>& regressors_m,
                                         const Eigen::Ref<const Eigen::MatrixX3d>& J,
                                         const Eigen::Ref<const Eigen::VectorXd>& in_fit) {
  const int n_w = static_cast<int>(inv_var_.size());
  // The random walk of c first: its uncertainty grows with time, whatever the sample, up to the
  // prior's (added to the diagonal only, so the covariance stays positive semi-definite).
  const double dt = std::isfinite(dt_s) ? std::clamp(dt_s, 0.0, kMaxStepS) : 0.0;
  const double prior_var = settings_.prior_sigma * settings_.prior_sigma;
  cov_(0, 0) += std::clamp(settings_.walk_per_sqrt_s * settings_.walk_per_sqrt_s * dt, 0.0,
                           std::max(0.0, prior_var - cov_(0, 0)));
  if (residual_m.size() != n_w || regressors_m.rows() != n_w || J.rows() != n_w || in_fit.size() != n_w) return false;
  const bool com = identifiesCom();

  // Weighted projection onto what a translation cannot explain: A = J^T W J over the winches
  // in the fit, h = g - J A^-1 J^T W g, P r likewise.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero(), bg = Eigen::Matrix3d::Zero();
  Eigen::Vector3d br = Eigen::Vector3d::Zero();
  int m = 0;
  for (int w = 0; w < n_w; ++w) {
    if (in_fit[w] == 0.0) continue;
    const double r = residual_m[w];
    const Eigen::RowVector3d g(regressors_m(w, 0), com ? regressors_m(w, 1) : 0.0, com ? regressors_m(w, 2) : 0.0);
    const Eigen::Vector3d j = J.row(w).transpose();
    if (!std::isfinite(r) || !g.allFinite() || !j.allFinite()) return false;
    const double wt = inv_var_[w];
    A.noalias() += wt * j * j.transpose();
    bg.noalias() += wt * j * g;
    br += (wt * r) * j;
    ++m;
  }
  // Three coordinates and a change of c: at least one degree of freedom must be left beyond
  // them to test the sample with (five winches).
  if (m < 5) return false;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return false;
  const Eigen::Matrix3d xg = ldlt.solve(bg);
  const Eigen::Vector3d xr = ldlt.solve(br);
  Eigen::Matrix3d info = Eigen::Matrix3d::Zero();   // H^T W H
  Eigen::Vector3d y = Eigen::Vector3d::Zero();      // H^T W P r
  double rr = 0.0;                                  // (P r)^T W P r
  for (int w = 0; w < n_w; ++w) {
    if (in_fit[w] == 0.0) {
      h_.row(w).setZero();
      rp_[w] = 0.0;
      continue;
    }
    const Eigen::RowVector3d g(regressors_m(w, 0), com ? regressors_m(w, 1) : 0.0, com ? regressors_m(w, 2) : 0.0);
    h_.row(w) = g - J.row(w) * xg;
    rp_[w] = residual_m[w] - J.row(w).dot(xr);
    info.noalias() += inv_var_[w] * h_.row(w).transpose() * h_.row(w);
    y += (inv_var_[w] * rp_[w]) * h_.row(w).transpose();
    rr += inv_var_[w] * rp_[w] * rp_[w];
  }
  if (!(info(0, 0) > kMinInformation) || !y.allFinite() || !std::isfinite(rr)) return false;
  // The measurement r = -H (x - x^) + noise in information form: the new covariance
  // (C^-1 + H^T W H)^-1 = C (I + H^T W H C)^-1 (C itself may be singular: a state not identified
  // has no variance), the state x^ - C' y. The innovation's chi-square is what of P r a change of x
  // within C does not explain: (P r)^T W P r - y^T C' y (Woodbury), with m - 3 degrees of freedom.
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(Eigen::Matrix3d::Identity() + info * cov_);
  if (!lu.isInvertible()) return false;
  Eigen::Matrix3d cov_new = cov_ * lu.inverse();
  cov_new = 0.5 * (cov_new + cov_new.transpose()).eval();
  const double chi2 = rr - y.dot(cov_new * y);
  if (!(chi2 <= kGateSigmas * kGateSigmas * (m - 3))) {
    ++gated_;
    return false;
  }
  const Eigen::Vector3d x_new = x_ - cov_new * y;
  if (!x_new.allFinite() || !cov_new.allFinite()) return false;
  x_[0] = std::clamp(x_new[0], settings_.scale_min, settings_.scale_max);
  const Eigen::Vector2d offset = x_new.tail<2>();
  const double radius = settings_.com_radius_m;
  x_.tail<2>() = offset.norm() > radius ? Eigen::Vector2d(offset * (radius / offset.norm())) : offset;
  cov_ = cov_new;
  ++used_;
  return true;
}

}  // namespace lcdr::estimation
