#include "lcdr/tension/cable_bounds.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

namespace lcdr::tension {

CableBounds::CableBounds(int num_cables, const std::vector<std::vector<int>>& winch_cables, double t_min_n,
                         double t_max_n, const Eigen::Vector3d& weight_n, double com_uncertainty_m)
    : t_min_n_(t_min_n), t_max_n_(t_max_n), r_u_(com_uncertainty_m) {
  if (num_cables <= 0) throw std::invalid_argument("CableBounds: no cables");
  if (!(std::isfinite(t_min_n) && std::isfinite(t_max_n) && t_min_n >= 0.0 && t_min_n < t_max_n)) {
    throw std::invalid_argument("CableBounds: need finite 0 <= t_min < t_max");
  }
  if (!(std::isfinite(r_u_) && r_u_ >= 0.0)) {
    throw std::invalid_argument("CableBounds: the centre-of-mass uncertainty must be finite and >= 0");
  }
  if (!weight_n.allFinite()) throw std::invalid_argument("CableBounds: non-finite weight");
  weight_skew_ << 0.0, -weight_n.z(), weight_n.y(),  //
      weight_n.z(), 0.0, -weight_n.x(),              //
      -weight_n.y(), weight_n.x(), 0.0;
  bool wider = false;   // a drum with more than two cables: its splits are not one number
  for (const auto& cables : winch_cables) {
    for (const int k : cables) {
      if (k < 0 || k >= num_cables) throw std::invalid_argument("CableBounds: cable index out of range");
    }
    if (cables.size() == 2) pairs_.push_back({cables[0], cables[1]});
    wider = wider || cables.size() > 2;
  }
  if (r_u_ > 0.0 && (pairs_.size() != 3 || wider)) {
    throw std::invalid_argument(
        "robot.com_uncertainty_m > 0 needs exactly three drums that wind two cables each and none that winds more, got " +
        std::to_string(pairs_.size()) + " pair drums");
  }
  lo_ = Eigen::VectorXd::Constant(num_cables, t_min_n_);
  hi_ = Eigen::VectorXd::Constant(num_cables, t_max_n_);
}

bool CableBounds::update(const Matrix6X& W) {
  if (!active()) return true;
  Eigen::Matrix3d A;
  for (int i = 0; i < 3; ++i) {
    const auto& p = pairs_[static_cast<std::size_t>(i)];
    A.col(i) = W.col(p[0]).tail<3>() - W.col(p[1]).tail<3>();
  }
  // A pair's moment arm is its cable spacing (~58 mm on the LCDR) times a unit force: a
  // determinant this small means the splits are not determined by the balance at all.
  constexpr double kMinDet = 1e-9;   // m^3
  const double det = A.determinant();
  if (!(std::abs(det) > kMinDet)) return false;
  const Eigen::Matrix3d S = A.inverse() * weight_skew_;
  // A margin above half the band would leave no room for the distribution itself.
  const double cap = 0.5 * (t_max_n_ - t_min_n_);
  for (int i = 0; i < 3; ++i) {
    margin_[i] = std::min(cap, kDynamicFactor * r_u_ * S.row(i).norm());
    for (const int k : pairs_[static_cast<std::size_t>(i)]) lo_[k] = t_min_n_ + margin_[i];
  }
  return true;
}

void CableBounds::apply(const Matrix6X& W, TensionSolver& solver) {
  if (!active()) return;
  update(W);
  solver.setBounds(lo_, hi_);
}

}  // namespace lcdr::tension
