#include "lcdr/estimation/compliance.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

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
  if (n_w < 1 || encoder_sigma_m.size() != n_w || !encoder_sigma_m.allFinite() || encoder_sigma_m.minCoeff() < 0.0) {
    throw std::invalid_argument("ComplianceIdentifier: need one finite encoder sigma >= 0 per winch");
  }
  inv_var_ = (encoder_sigma_m.array().square() + s.noise_m * s.noise_m).inverse().matrix();
  h_ = Eigen::VectorXd::Zero(n_w);
  rp_ = Eigen::VectorXd::Zero(n_w);
  reset();
}

void ComplianceIdentifier::reset() {
  scale_ = 1.0;
  variance_ = settings_.prior_sigma * settings_.prior_sigma;
  used_ = 0;
  gated_ = 0;
}

double ComplianceIdentifier::sigma() const { return std::sqrt(variance_); }

bool ComplianceIdentifier::update(double dt_s, const Eigen::Ref<const Eigen::VectorXd>& residual_m,
                                  const Eigen::Ref<const Eigen::VectorXd>& regressor_m,
                                  const Eigen::Ref<const Eigen::MatrixX3d>& J,
                                  const Eigen::Ref<const Eigen::VectorXd>& in_fit) {
  const int n_w = static_cast<int>(inv_var_.size());
  // The random walk first: the scale's uncertainty grows with time, whatever the sample.
  const double dt = std::isfinite(dt_s) ? std::clamp(dt_s, 0.0, kMaxStepS) : 0.0;
  const double prior_var = settings_.prior_sigma * settings_.prior_sigma;
  variance_ = std::min(prior_var, variance_ + settings_.walk_per_sqrt_s * settings_.walk_per_sqrt_s * dt);
  if (residual_m.size() != n_w || regressor_m.size() != n_w || J.rows() != n_w || in_fit.size() != n_w) return false;

  // Weighted projection onto what a translation cannot explain: A = J^T W J over the winches
  // in the fit, h = g - J A^-1 J^T W g, P r likewise.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d bg = Eigen::Vector3d::Zero(), br = Eigen::Vector3d::Zero();
  int m = 0;
  for (int w = 0; w < n_w; ++w) {
    if (in_fit[w] == 0.0) continue;
    const double r = residual_m[w], g = regressor_m[w];
    const Eigen::Vector3d j = J.row(w).transpose();
    if (!std::isfinite(r) || !std::isfinite(g) || !j.allFinite()) return false;
    const double wt = inv_var_[w];
    A.noalias() += wt * j * j.transpose();
    bg += (wt * g) * j;
    br += (wt * r) * j;
    ++m;
  }
  // A change of c plus three coordinates: at least one degree of freedom must be left to
  // test the sample with (five winches).
  const int dof = m - 4;
  if (dof < 1) return false;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return false;
  const Eigen::Vector3d xg = ldlt.solve(bg), xr = ldlt.solve(br);
  double info = 0.0, y = 0.0;
  for (int w = 0; w < n_w; ++w) {
    if (in_fit[w] == 0.0) {
      h_[w] = rp_[w] = 0.0;
      continue;
    }
    h_[w] = regressor_m[w] - J.row(w).dot(xg);
    rp_[w] = residual_m[w] - J.row(w).dot(xr);
    info += inv_var_[w] * h_[w] * h_[w];
    y += inv_var_[w] * h_[w] * rp_[w];
  }
  if (!(info > kMinInformation) || !std::isfinite(y)) return false;
  // This sample's own least-squares change, dc = c^ - c, and what it leaves unexplained.
  const double dc = y / info;
  double chi2 = 0.0;
  for (int w = 0; w < n_w; ++w) {
    if (in_fit[w] == 0.0) continue;
    const double e = rp_[w] - h_[w] * dc;
    chi2 += inv_var_[w] * e * e;
  }
  if (!(chi2 <= kGateSigmas * kGateSigmas * dof)) {
    ++gated_;
    return false;
  }
  // Kalman update of the scalar state c with the measurement r = -h (c - c^) + noise:
  // gain variance h^T W / (1 + variance info), new variance variance / (1 + variance info).
  const double k = variance_ / (1.0 + variance_ * info);
  scale_ = std::clamp(scale_ - k * y, settings_.scale_min, settings_.scale_max);
  variance_ = k;
  ++used_;
  return true;
}

}  // namespace lcdr::estimation
