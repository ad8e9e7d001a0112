#include "lcdr/model/elastic.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/LU>

namespace lcdr::model {

TiltCorrection::TiltCorrection(const RobotModel& model, double ea_n)
    : ea_n_(ea_n),
      c0_(3, model.numCables()),
      c_(3, model.numCables()),
      e_(3, model.numCables()),
      length_(model.numCables()),
      length0_(model.numCables()),
      dl_m_(Eigen::VectorXd::Zero(model.numWinches())) {
  model.inverseKinematics(model.config().p_level, ik_);   // sizes ik_: predict() allocates nothing
}

bool TiltCorrection::predict(const RobotModel& model, const Eigen::Vector3d& p_OM,
                             const Eigen::Ref<const Eigen::VectorXd>& winch_tension_n) {
  return predict(model, p_OM, winch_tension_n, ea_n_);
}

bool TiltCorrection::predict(const RobotModel& model, const Eigen::Vector3d& p_OM,
                             const Eigen::Ref<const Eigen::VectorXd>& winch_tension_n, double ea_n) {
  return predict(model, p_OM, winch_tension_n, ea_n, model.comOffset());
}

bool TiltCorrection::predict(const RobotModel& model, const Eigen::Vector3d& p_OM,
                             const Eigen::Ref<const Eigen::VectorXd>& winch_tension_n, double ea_n,
                             const Eigen::Vector3d& r_g) {
  // With elastic cables on shared drums the two cables of a pair have one free length,
  // so they can carry the different tensions the moment balance needs only if the
  // platform tilts by a small rotation phi. Quasi-statically (no external moment):
  //   1. split: with t_a,b = T_w / 2 +- d_i for pair i (T_w measured) and the lower
  //      cables at their measured T_w, the moment rows of Eq. 16 (the cables' moments about M
  //      balance the gravity moment r_g x m g of a centre of mass off M) give the 3 splits d_i;
  //   2. tilt: the pair's length difference must change by 2 d_i L / EA; to first order it
  //      changes by ((b_a - b_b) x E) . phi, 3 equations for phi;
  //   3. each winch's mean length then changes by the mean of its cables' length changes.
  // The moment arms and cable directions of 1. are those of the tilted platform, and 2. is
  // solved on the exact lengths: a few fixed-point steps from phi = 0, whose first is the linear
  // prediction. Each step solves 2. for phi with the split of the current tilt held (the split's
  // own dependence on phi is left out of the step, so it converges by the ratio of geometric
  // to elastic stiffness). The tilted arms are the cables' geometric stiffness: about x and y ~10 % of the
  // pairs' differential stretch, twice that on cables half as stiff (at EA x 0.5 and an 8 mrad
  // tilt the linear prediction left ~50 um in the fit); about z comparable to it, where the
  // step is halved (below; docs/model.md §11).
  // A robot whose pairs are not exact parallelograms stands at R_OM(p) != I without any
  // stretch (docs/model.md §15): everything above is then taken at R_OM(p), with R_OM(p) b_k
  // for b_k, and phi is the tilt on top of R_OM(p).
  if (model.numCables() != e_.cols() || model.numWinches() != dl_m_.size()) return false;
  if (!(ea_n > 0.0 && std::isfinite(ea_n))) return false;
  const int m = model.numCables();
  const int n_w = model.numWinches();
  if (winch_tension_n.size() != n_w) return false;
  int pair = 0;
  model.inverseKinematics(p_OM, ik_);
  for (int k = 0; k < m; ++k) {
    c0_.col(k) = model.isParallelogram() ? Eigen::Vector3d(model.attachments().col(k))
                                         : Eigen::Vector3d(ik_.R_OM * model.attachments().col(k));
  }
  for (int w = 0; w < n_w; ++w) {
    const auto& cables = model.winchCables()[static_cast<std::size_t>(w)];
    if (cables.size() != 2) continue;
    if (pair == 3) return false;   // the correction is written for three pairs (the LCDR)
    pair_winch_[pair++] = w;
  }
  if (pair != 3) return false;
  if (!r_g.allFinite()) return false;
  const Eigen::Vector3d weight = model.massKg() * model.gravity();
  Eigen::Vector3d phi = Eigen::Vector3d::Zero(), phi_linear = Eigen::Vector3d::Zero();
  for (int step = 0; step < kRefinementSteps; ++step) {
    // The platform tilted by phi about M: attachment points, cable vectors and lengths.
    const Eigen::Matrix3d R = rotationOf(phi);
    for (int k = 0; k < m; ++k) {
      c_.col(k) = R * c0_.col(k);
      const Eigen::Vector3d v = p_OM + c_.col(k) - model.anchors().col(k);
      length_(k) = v.norm();
      e_.col(k) = v / length_(k);   // E_k, base -> platform; the pull is -E_k
    }
    if (step == 0) length0_ = length_;
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero(), B = Eigen::Matrix3d::Zero();
    Eigen::Vector3d moment = Eigen::Vector3d::Zero(), residual = Eigen::Vector3d::Zero();
    for (int w = 0; w < n_w; ++w) {
      const auto& cables = model.winchCables()[static_cast<std::size_t>(w)];
      const double t_each = std::max(0.0, winch_tension_n[w]) / static_cast<double>(cables.size());
      for (int k : cables) moment += c_.col(k).cross(-t_each * e_.col(k));
    }
    for (int i = 0; i < 3; ++i) {
      const auto& cables = model.winchCables()[static_cast<std::size_t>(pair_winch_[i])];
      const int a = cables[0], b = cables[1];
      A.col(i) = c_.col(a).cross(-e_.col(a)) - c_.col(b).cross(-e_.col(b));
      // d(L_a - L_b)/dphi: E_k . (dphi x c_k) = (c_k x E_k) . dphi per cable.
      B.row(i) = (c_.col(a).cross(e_.col(a)) - c_.col(b).cross(e_.col(b))).transpose();
    }
    const Eigen::FullPivLU<Eigen::Matrix3d> lu_a(A);
    if (!lu_a.isInvertible()) return false;
    const Eigen::Vector3d split = lu_a.solve(-moment - (R * r_g).cross(weight));
    for (int i = 0; i < 3; ++i) {
      const auto& cables = model.winchCables()[static_cast<std::size_t>(pair_winch_[i])];
      const int a = cables[0], b = cables[1];
      const double wanted = 2.0 * split[i] * length0_(a) / ea_n;
      residual[i] = (length_(a) - length_(b)) - (length0_(a) - length0_(b)) - wanted;
    }
    const Eigen::FullPivLU<Eigen::Matrix3d> lu_b(B);
    if (!lu_b.isInvertible()) return false;
    const Eigen::Vector3d dphi = lu_b.solve(residual);
    if (step == 0) {
      phi = -dphi;   // the linear prediction
      if (!phi.allFinite() || phi.norm() > kMaxTiltRad) return false;
      phi_linear = phi;
      continue;
    }
    // A refinement that is not small against the linear prediction means the tilted arms
    // matter as much as the stretch: the split the moment balance asks for is then itself in
    // doubt (a centre of mass the model does not know, a pair near slack), and the refinement
    // amplifies that error instead of converging. The linear prediction is kept.
    if (!(dphi.norm() <= kMaxRefinement * phi_linear.norm())) {
      phi = phi_linear;
      break;
    }
    // About z the tilted arms weigh about as much as the stretch, so the full fixed-point
    // step overshoots (at EA x 0.5 it left the yaw 0.38 of itself off, median); half a step
    // converges: the median yaw error against the full static balance falls from 0.23 / 0.51
    // of the yaw (linear, EA x 1 / x 0.5) to 0.025 / 0.057 (docs/model.md §11).
    phi.head<2>() -= dphi.head<2>();
    phi.z() -= kYawStep * dphi.z();
  }
  if (!phi.allFinite() || phi.norm() > kMaxTiltRad) return false;
  // The lengths at the final phi.
  const Eigen::Matrix3d R = rotationOf(phi);
  for (int w = 0; w < n_w; ++w) {
    const auto& cables = model.winchCables()[static_cast<std::size_t>(w)];
    double dl = 0.0;
    for (int k : cables) dl += (p_OM + R * c0_.col(k) - model.anchors().col(k)).norm() - length0_(k);
    dl_m_[w] = dl / static_cast<double>(cables.size());
  }
  phi_ = phi;
  return true;
}

}  // namespace lcdr::model
