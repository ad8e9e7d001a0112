#include "lcdr/model/elastic.h"

#include <algorithm>

#include <Eigen/Geometry>
#include <Eigen/LU>

namespace lcdr::model {

TiltCorrection::TiltCorrection(const RobotModel& model, double ea_n)
    : ea_n_(ea_n), c_(3, model.numCables()), e_(3, model.numCables()), dl_m_(Eigen::VectorXd::Zero(model.numWinches())) {
  model.inverseKinematics(model.config().p_level, ik_);   // sizes ik_: predict() allocates nothing
}

bool TiltCorrection::predict(const RobotModel& model, const Eigen::Vector3d& p_OM,
                             const Eigen::Ref<const Eigen::VectorXd>& winch_tension_n) {
  // With elastic cables on shared drums the two cables of a pair have one free length,
  // so they can carry the different tensions the moment balance needs only if the
  // platform tilts by a small rotation phi. Quasi-statically (no external moment):
  //   1. split: with t_a,b = T_w / 2 +- d_i for pair i (T_w measured) and the lower
  //      cables at their measured T_w, the moment rows of Eq. 16 (the cables' moments about M
  //      balance the gravity moment r_g x m g of a centre of mass off M) give the 3 splits d_i;
  //   2. tilt: the pair's length difference L_a - L_b = 2 d_i L / EA equals
  //      E . (phi x (b_a - b_b)) = ((b_a - b_b) x E) . phi, 3 equations for phi;
  //   3. each winch's mean length then changes by mean_k E_k . (phi x b_k).
  // A robot whose pairs are not exact parallelograms stands at R_OM(p) != I without any
  // stretch (docs/model.md §15): everything above is then taken at R_OM(p), with R_OM(p) b_k
  // for b_k, and phi is the tilt on top of R_OM(p); a pair's row in 2. is
  // (c_a x E_a - c_b x E_b), which is (b_a - b_b) x E for a parallelogram (E_a = E_b).
  if (model.numCables() != e_.cols() || model.numWinches() != dl_m_.size()) return false;
  const int m = model.numCables();
  const int n_w = model.numWinches();
  if (winch_tension_n.size() != n_w) return false;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero(), B = Eigen::Matrix3d::Zero();
  Eigen::Vector3d moment = Eigen::Vector3d::Zero(), rhs = Eigen::Vector3d::Zero();
  int pair = 0;
  model.inverseKinematics(p_OM, ik_);
  for (int k = 0; k < m; ++k) {
    e_.col(k) = ik_.unit_vectors.col(k);   // E_k, base -> platform; the pull is -E_k
    c_.col(k) = model.isParallelogram() ? Eigen::Vector3d(model.attachments().col(k))
                                        : Eigen::Vector3d(ik_.R_OM * model.attachments().col(k));
  }
  for (int w = 0; w < n_w; ++w) {
    const auto& cables = model.winchCables()[static_cast<std::size_t>(w)];
    const double t_each = std::max(0.0, winch_tension_n[w]) / static_cast<double>(cables.size());
    for (int k : cables) moment += c_.col(k).cross(-t_each * e_.col(k));
    if (cables.size() != 2) continue;
    if (pair == 3) return false;   // the correction is written for three pairs (the LCDR)
    const int a = cables[0], b = cables[1];
    A.col(pair) = c_.col(a).cross(-e_.col(a)) - c_.col(b).cross(-e_.col(b));
    if (model.isParallelogram()) {
      const Eigen::Vector3d b_ab = model.attachments().col(a) - model.attachments().col(b);
      B.row(pair) = b_ab.cross(e_.col(a)).transpose();
    } else {
      B.row(pair) = (c_.col(a).cross(e_.col(a)) - c_.col(b).cross(e_.col(b))).transpose();
    }
    pair_winch_[pair] = w;
    ++pair;
  }
  if (pair != 3) return false;
  const Eigen::FullPivLU<Eigen::Matrix3d> lu_a(A);
  if (!lu_a.isInvertible()) return false;
  const Eigen::Vector3d split = lu_a.solve(-moment - model.comOffset().cross(model.massKg() * model.gravity()));
  for (int i = 0; i < 3; ++i) {
    const int w = pair_winch_[i];
    const int a = model.winchCables()[static_cast<std::size_t>(w)][0];
    const double L = ik_.cable_lengths_m[a];
    rhs[i] = 2.0 * split[i] * L / ea_n_;
  }
  const Eigen::FullPivLU<Eigen::Matrix3d> lu_b(B);
  if (!lu_b.isInvertible()) return false;
  const Eigen::Vector3d phi = lu_b.solve(rhs);
  if (!phi.allFinite() || phi.norm() > kMaxTiltRad) return false;
  for (int w = 0; w < n_w; ++w) {
    const auto& cables = model.winchCables()[static_cast<std::size_t>(w)];
    double dl = 0.0;
    for (int k : cables) dl += e_.col(k).dot(phi.cross(c_.col(k)));
    dl_m_[w] = dl / static_cast<double>(cables.size());
  }
  phi_ = phi;
  return true;
}

}  // namespace lcdr::model
