#include "lcdr/model/robot_model.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>
#include <Eigen/LU>

namespace lcdr::model {

Eigen::Matrix3d rotationOf(const Eigen::Vector3d& phi) {
  const double angle = phi.norm();
  return angle > 0.0 ? Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
}
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return S;
}

// The rotation of a Newton update dphi: the unit quaternion (1, dphi / 2) normalised. It
// agrees with exp([dphi]x) to second order, so Newton keeps converging quadratically, and it
// needs no trigonometry.
Eigen::Matrix3d smallRotation(const Eigen::Vector3d& dphi) {
  return Eigen::Quaterniond(1.0, 0.5 * dphi.x(), 0.5 * dphi.y(), 0.5 * dphi.z()).normalized().toRotationMatrix();
}

// A drum's cables count as an exact parallelogram when their offsets a_k - b_k agree to
// this (coordinates are written to ~1e-16 m; a surveyed pair is off by millimetres).
constexpr double kParallelogramTol = 1e-9;   // m
// Newton on the pair constraints stops when every one is met to this: far below an
// encoder count (~7.7 um) and a few hundred times the rounding of a ~1 m length.
constexpr double kPairResidualTol = 1e-13;   // m
constexpr int kMaxRotationIterations = 12;   // about 3 from the linear guess (quadratic)
// A Newton step this small leaves a residual of ~|dphi|^2 x 0.1 m (~1e-17 m): stop after it
// without evaluating the constraints once more.
constexpr double kRotationStepTol = 1e-8;    // rad
// The general FK's Newton solve over (p, phi) stops on a step below this.
constexpr double kFkStepTol = 1e-12;         // m
constexpr int kMaxFkIterations = 10;         // converges in 2-4 from the closed form

}  // namespace

const char* toString(FkStatus status) {
  switch (status) {
    case FkStatus::kOk: return "ok";
    case FkStatus::kInvalidInput: return "invalid_input";
    case FkStatus::kInconsistent: return "inconsistent";
    case FkStatus::kDegenerate: return "degenerate";
  }
  return "unknown";
}

RobotModel::RobotModel(const config::RobotConfig& robot)
    : config_(robot),
      mass_kg_(robot.mass_kg),
      g_(robot.gravity_mps2),
      p_MG_(robot.p_MG),
      p_OA_(3, static_cast<Eigen::Index>(robot.cables.size())),
      p_MB_(3, static_cast<Eigen::Index>(robot.cables.size())),
      winch_cables_(robot.winches.size()),
      fk_winches_(robot.fk_winches) {
  for (std::size_t k = 0; k < robot.cables.size(); ++k) {
    const auto& c = robot.cables[k];
    if (c.winch < 0 || c.winch >= static_cast<int>(robot.winches.size())) {
      throw std::invalid_argument("RobotModel: cable '" + c.name + "' has no valid winch");
    }
    p_OA_.col(static_cast<Eigen::Index>(k)) = c.p_OA;
    p_MB_.col(static_cast<Eigen::Index>(k)) = c.p_MB;
    cable_winch_.push_back(c.winch);
    winch_cables_[static_cast<std::size_t>(c.winch)].push_back(static_cast<int>(k));
  }
  for (std::size_t w = 0; w < winch_cables_.size(); ++w) {
    if (winch_cables_[w].empty()) {
      throw std::invalid_argument("RobotModel: winch " + std::to_string(w + 1) + " winds no cable");
    }
  }

  // Each cable's length offset delta_k = L_k - s_w (docs/model.md §15). Gauge: the first
  // cable of each winch has delta = 0, so s_w is that cable's length. The others are given
  // (robot.cables[k].length_offset_m) or make the platform level at robot.p_level; an
  // exact parallelogram gives 0 without any arithmetic, so it keeps the closed forms.
  delta_ = Eigen::VectorXd::Zero(p_OA_.cols());
  int n_pairs = 0;
  for (const auto& cables : winch_cables_) {
    const int k0 = cables.front();
    for (std::size_t j = 1; j < cables.size(); ++j) {
      const int k = cables[j];
      const Eigen::Vector3d d = (p_OA_.col(k) - p_MB_.col(k)) - (p_OA_.col(k0) - p_MB_.col(k0));
      const bool exact = d.norm() <= kParallelogramTol;
      const auto& c = robot.cables[static_cast<std::size_t>(k)];
      if (c.has_length_offset) {
        delta_[k] = c.length_offset_m;
      } else if (!exact) {
        delta_[k] = (robot.p_level + p_MB_.col(k) - p_OA_.col(k)).norm() -
                    (robot.p_level + p_MB_.col(k0) - p_OA_.col(k0)).norm();
      }
      if (!exact || delta_[k] != 0.0) parallelogram_ = false;
      if (n_pairs < 3) pairs_[static_cast<std::size_t>(n_pairs)] = {k0, k};
      ++n_pairs;
    }
  }
  if (!parallelogram_ && n_pairs != 3) {
    throw std::invalid_argument(
        "RobotModel: drums whose cables are not an exact parallelogram need exactly 3 pair "
        "constraints to fix the platform's rotation, got " + std::to_string(n_pairs));
  }
  if (!parallelogram_) {
    // Newton's starting point anywhere: R(p) to first order about the level position.
    p_guess_ = robot.p_level;
    R_guess_ = solveRotation(p_guess_, Eigen::Matrix3d::Identity());
    dphi_dp_guess_ = rotationJacobian(p_guess_, R_guess_);
  }

  // Eq. 10-11: sphere centres S_i = a_k - b_k (the upper anchor shifted by the
  // platform offset), and the trilateration frame of their plane.
  for (int i = 0; i < 3; ++i) {
    const int k = winch_cables_[static_cast<std::size_t>(fk_winches_[i])].front();
    fk_centre_[i] = p_OA_.col(k) - p_MB_.col(k);
  }
  const Eigen::Vector3d d12 = fk_centre_[1] - fk_centre_[0];
  const Eigen::Vector3d d13 = fk_centre_[2] - fk_centre_[0];
  fk_d_ = d12.norm();
  fk_ex_ = d12 / fk_d_;
  fk_i_ = fk_ex_.dot(d13);
  const Eigen::Vector3d ey = d13 - fk_i_ * fk_ex_;
  fk_j_ = ey.norm();
  constexpr double kCollinearTol = 1e-9;   // m; anchors are ~0.3 m apart
  fk_degenerate_ = !(fk_d_ > kCollinearTol) || !(fk_j_ > kCollinearTol);
  fk_ey_ = fk_degenerate_ ? Eigen::Vector3d::UnitY() : Eigen::Vector3d(ey / fk_j_);
  fk_ez_ = fk_ex_.cross(fk_ey_);
}

// ---- Inverse kinematics ----------------------------------------------------------

void RobotModel::inverseKinematics(const Eigen::Vector3d& p_OM, InverseKinematics& out) const {
  const Eigen::Index m = p_OA_.cols();
  out.cable_lengths_m.resize(m);
  out.unit_vectors.resize(3, m);
  if (!parallelogram_) {
    // General model (docs/model.md §15): the rotation first, then every cable at it.
    out.R_OM = solveRotation(p_OM);
    for (Eigen::Index k = 0; k < m; ++k) {
      const Eigen::Vector3d l = p_OM + out.R_OM * p_MB_.col(k) - p_OA_.col(k);
      const double L = l.norm();
      out.cable_lengths_m[k] = L;
      out.unit_vectors.col(k) = l / L;
    }
    out.winch_lengths_m.resize(numWinches());
    for (int w = 0; w < numWinches(); ++w) {
      double sum = 0.0;
      for (int k : winch_cables_[static_cast<std::size_t>(w)]) sum += out.cable_lengths_m[k] - delta_[k];
      out.winch_lengths_m[w] = sum / static_cast<double>(winch_cables_[static_cast<std::size_t>(w)].size());
    }
    return;
  }
  out.R_OM.setIdentity();
  for (Eigen::Index k = 0; k < m; ++k) {
    // Eq. 3 and 7: L_k = P_m + c_k - r_k (upper) or O'O + P_m + c_k - R_k (lower):
    // both are p_OM + b_k - a_k with the anchors written in {O}.
    const Eigen::Vector3d l = p_OM + p_MB_.col(k) - p_OA_.col(k);
    const double L = l.norm();   // Eq. 4 (plain norm: the paper's ||.||^1/2 is a typo)
    out.cable_lengths_m[k] = L;
    out.unit_vectors.col(k) = l / L;   // Eq. 5
  }
  out.winch_lengths_m.resize(numWinches());
  for (int w = 0; w < numWinches(); ++w) {
    double sum = 0.0;
    for (int k : winch_cables_[static_cast<std::size_t>(w)]) sum += out.cable_lengths_m[k];
    out.winch_lengths_m[w] = sum / static_cast<double>(winch_cables_[static_cast<std::size_t>(w)].size());
  }
}

InverseKinematics RobotModel::inverseKinematics(const Eigen::Vector3d& p_OM) const {
  InverseKinematics out;
  inverseKinematics(p_OM, out);
  return out;
}

void RobotModel::winchLengths(const Eigen::Vector3d& p_OM, Eigen::VectorXd& winch_lengths_m) const {
  winch_lengths_m.resize(numWinches());
  if (!parallelogram_) {
    const Eigen::Matrix3d R = solveRotation(p_OM);
    for (int w = 0; w < numWinches(); ++w) winch_lengths_m[w] = winchLengthAt(p_OM, R, w);
    return;
  }
  for (int w = 0; w < numWinches(); ++w) winch_lengths_m[w] = winchLength(p_OM, w);
}

Eigen::Matrix3d RobotModel::platformRotation(const Eigen::Vector3d& p_OM) const {
  if (parallelogram_) return Eigen::Matrix3d::Identity();
  return solveRotation(p_OM);
}

Eigen::Matrix3d RobotModel::solveRotation(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R0) const {
  // Newton on the three pair constraints (docs/model.md §15)
  //   f_i(R) = (L_k - delta_k) - (L_k0 - delta_k0) = 0,   L_k = |p + R b_k - a_k|,
  // with the update R <- exp([dphi]x) R: dL_k/dphi = ((R b_k) x E_k)^T.
  Eigen::Matrix3d R = R0;
  for (int it = 0; it < kMaxRotationIterations; ++it) {
    Eigen::Matrix3d A;
    Eigen::Vector3d r;
    for (int i = 0; i < 3; ++i) {
      const int k0 = pairs_[static_cast<std::size_t>(i)][0];
      const int k = pairs_[static_cast<std::size_t>(i)][1];
      const Eigen::Vector3d c0 = R * p_MB_.col(k0);
      const Eigen::Vector3d c = R * p_MB_.col(k);
      const Eigen::Vector3d l0 = p_OM + c0 - p_OA_.col(k0);
      const Eigen::Vector3d l = p_OM + c - p_OA_.col(k);
      const double L0 = l0.norm();
      const double L = l.norm();
      r[i] = (L - delta_[k]) - (L0 - delta_[k0]);
      A.row(i) = (c.cross(l / L) - c0.cross(l0 / L0)).transpose();
    }
    if (!(r.cwiseAbs().maxCoeff() > kPairResidualTol)) break;   // met (or NaN: give up)
    const Eigen::Vector3d dphi = -(A.inverse() * r);
    if (!dphi.allFinite()) break;   // singular: validation refuses such geometry
    R = smallRotation(dphi) * R;
    if (!(dphi.norm() > kRotationStepTol)) break;
  }
  return R;
}

Eigen::Matrix3d RobotModel::solveRotation(const Eigen::Vector3d& p_OM) const {
  return solveRotation(p_OM, smallRotation(dphi_dp_guess_ * (p_OM - p_guess_)) * R_guess_);
}

double RobotModel::winchLengthAt(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R, int w) const {
  const auto& cables = winch_cables_[static_cast<std::size_t>(w)];
  double sum = 0.0;
  for (int k : cables) sum += (p_OM + R * p_MB_.col(k) - p_OA_.col(k)).norm() - delta_[k];
  return sum / static_cast<double>(cables.size());
}

Eigen::Matrix3d RobotModel::rotationJacobian(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R) const {
  // Implicit-function theorem on f(p, phi) = 0: A dphi + D dp = 0 with A = df/dphi
  // (rows (c_k x E_k - c_k0 x E_k0)^T, c = R b) and D = df/dp (rows (E_k - E_k0)^T).
  Eigen::Matrix3d A, D;
  for (int i = 0; i < 3; ++i) {
    const int k0 = pairs_[static_cast<std::size_t>(i)][0];
    const int k = pairs_[static_cast<std::size_t>(i)][1];
    const Eigen::Vector3d c0 = R * p_MB_.col(k0);
    const Eigen::Vector3d c = R * p_MB_.col(k);
    const Eigen::Vector3d E0 = (p_OM + c0 - p_OA_.col(k0)).normalized();
    const Eigen::Vector3d E = (p_OM + c - p_OA_.col(k)).normalized();
    A.row(i) = (c.cross(E) - c0.cross(E0)).transpose();
    D.row(i) = (E - E0).transpose();
  }
  return -(A.inverse() * D);
}

Eigen::RowVector3d RobotModel::winchJacobianRow(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R,
                                                const Eigen::Matrix3d& dphi_dp, int w) const {
  // ds_w/dp = dL_k/dp + dL_k/dphi dphi/dp = E_k^T + (c_k x E_k)^T dphi/dp, the same for
  // every cable of the winch once the pair constraints hold (their mean is taken).
  const auto& cables = winch_cables_[static_cast<std::size_t>(w)];
  Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
  for (int k : cables) {
    const Eigen::Vector3d c = R * p_MB_.col(k);
    const Eigen::Vector3d E = (p_OM + c - p_OA_.col(k)).normalized();
    sum += E.transpose() + c.cross(E).transpose() * dphi_dp;
  }
  return sum / static_cast<double>(cables.size());
}

double RobotModel::winchLength(const Eigen::Vector3d& p_OM, int w) const {
  const auto& cables = winch_cables_[static_cast<std::size_t>(w)];
  double sum = 0.0;
  for (int k : cables) sum += (p_OM + p_MB_.col(k) - p_OA_.col(k)).norm();
  return sum / static_cast<double>(cables.size());
}

void RobotModel::cableVectors(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R_OM,
                              Eigen::Matrix3Xd& l) const {
  l.resize(3, p_OA_.cols());
  for (Eigen::Index k = 0; k < p_OA_.cols(); ++k) {
    l.col(k) = p_OM + R_OM * p_MB_.col(k) - p_OA_.col(k);
  }
}

void RobotModel::winchLengthJacobian(const Eigen::Vector3d& p_OM, Eigen::MatrixX3d& J) const {
  J.resize(numWinches(), 3);
  if (!parallelogram_) {
    const Eigen::Matrix3d R = solveRotation(p_OM);
    const Eigen::Matrix3d dphi_dp = rotationJacobian(p_OM, R);
    for (int w = 0; w < numWinches(); ++w) J.row(w) = winchJacobianRow(p_OM, R, dphi_dp, w);
    return;
  }
  for (int w = 0; w < numWinches(); ++w) {
    const auto& cables = winch_cables_[static_cast<std::size_t>(w)];
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int k : cables) sum += (p_OM + p_MB_.col(k) - p_OA_.col(k)).normalized();   // E_k
    J.row(w) = (sum / static_cast<double>(cables.size())).transpose();
  }
}

// ---- Forward kinematics ------------------------------------------------------------

ForwardKinematics RobotModel::forwardKinematics(const Eigen::VectorXd& winch_lengths_m,
                                                const Eigen::Vector3d* p_near) const {
  ForwardKinematics fk;
  if (winch_lengths_m.size() != numWinches()) return fk;   // kInvalidInput
  for (Eigen::Index w = 0; w < winch_lengths_m.size(); ++w) {
    if (!std::isfinite(winch_lengths_m[w]) || !(winch_lengths_m[w] > 0.0)) return fk;
  }
  if (p_near != nullptr && !p_near->allFinite()) return fk;
  if (fk_degenerate_) {
    fk.status = FkStatus::kDegenerate;
    return fk;
  }

  // Trilateration (Eq. 11) in the frame (ex, ey, ez) of the sphere centres S_1..S_3.
  const double L1 = winch_lengths_m[fk_winches_[0]];
  const double L2 = winch_lengths_m[fk_winches_[1]];
  const double L3 = winch_lengths_m[fk_winches_[2]];
  const double x = (L1 * L1 - L2 * L2 + fk_d_ * fk_d_) / (2.0 * fk_d_);
  const double y = (L1 * L1 - L3 * L3 + fk_i_ * fk_i_ + fk_j_ * fk_j_) / (2.0 * fk_j_) -
                   (fk_i_ / fk_j_) * x;
  const double z2 = L1 * L1 - x * x - y * y;
  // The spheres may just miss each other through rounding when the platform is in
  // the plane of the S_i; a miss larger than this is a real inconsistency.
  constexpr double kTangentTol = 1e-12;   // m^2 (lengths ~1 m, a few flops of rounding)
  if (z2 < -kTangentTol) {
    fk.status = FkStatus::kInconsistent;
    fk.inconsistency_m2 = -z2;
    return fk;
  }
  const double z = std::sqrt(std::max(0.0, z2));
  const Eigen::Vector3d base = fk_centre_[0] + x * fk_ex_ + y * fk_ey_;
  const Eigen::Vector3d p_a = base + z * fk_ez_;
  const Eigen::Vector3d p_b = base - z * fk_ez_;
  if (p_near != nullptr) {
    fk.p_OM = ((p_a - *p_near).squaredNorm() <= (p_b - *p_near).squaredNorm()) ? p_a : p_b;
  } else {
    fk.p_OM = (p_a.z() <= p_b.z()) ? p_a : p_b;
  }

  if (!parallelogram_) {
    // The closed form used each FK winch's first cable as if the platform were level, so it
    // misses p by about the rotation R_OM(p) times the attachment radius (up to millimetres
    // at the box's top corners). One Newton solve over (p, phi) of six equations removes
    // that: the three FK winches' first cables (delta = 0: their lengths are the winch
    // lengths) and the three pair constraints.
    Eigen::Vector3d p = fk.p_OM;
    Eigen::Matrix3d R = solveRotation(p);
    for (int it = 0; it < kMaxFkIterations; ++it) {
      Eigen::Matrix<double, 6, 1> r;
      Eigen::Matrix<double, 6, 6> J;
      for (int i = 0; i < 3; ++i) {
        const int k = winch_cables_[static_cast<std::size_t>(fk_winches_[i])].front();
        const Eigen::Vector3d c = R * p_MB_.col(k);
        const Eigen::Vector3d l = p + c - p_OA_.col(k);
        const double L = l.norm();
        const Eigen::Vector3d E = l / L;
        r[i] = L - winch_lengths_m[fk_winches_[i]];
        J.block<1, 3>(i, 0) = E.transpose();
        J.block<1, 3>(i, 3) = c.cross(E).transpose();
        const int ka = pairs_[static_cast<std::size_t>(i)][0];
        const int kb = pairs_[static_cast<std::size_t>(i)][1];
        const Eigen::Vector3d ca = R * p_MB_.col(ka);
        const Eigen::Vector3d cb = R * p_MB_.col(kb);
        const Eigen::Vector3d la = p + ca - p_OA_.col(ka);
        const Eigen::Vector3d lb = p + cb - p_OA_.col(kb);
        const double La = la.norm(), Lb = lb.norm();
        const Eigen::Vector3d Ea = la / La, Eb = lb / Lb;
        r[3 + i] = (Lb - delta_[kb]) - (La - delta_[ka]);
        J.block<1, 3>(3 + i, 0) = (Eb - Ea).transpose();
        J.block<1, 3>(3 + i, 3) = (cb.cross(Eb) - ca.cross(Ea)).transpose();
      }
      const Eigen::Matrix<double, 6, 1> step = J.partialPivLu().solve(r);
      if (!step.allFinite()) break;
      p -= step.head<3>();
      R = smallRotation(-step.tail<3>()) * R;
      if (!(step.head<3>().norm() > kFkStepTol) && !(step.tail<3>().norm() > kRotationStepTol)) break;
    }
    if (!p.allFinite()) {
      fk.status = FkStatus::kInconsistent;
      return fk;
    }
    fk.p_OM = p;
    double residual2 = 0.0;
    for (int w = 0; w < numWinches(); ++w) {
      const double r = winch_lengths_m[w] - winchLengthAt(p, R, w);
      residual2 += r * r;
    }
    fk.residual_rms_m = std::sqrt(residual2 / static_cast<double>(numWinches()));
    fk.status = FkStatus::kOk;
    return fk;
  }

  // Winch by winch, with no temporary: the controller runs this in its 1 kHz loop.
  double residual2 = 0.0;
  for (int w = 0; w < numWinches(); ++w) {
    const double r = winch_lengths_m[w] - winchLength(fk.p_OM, w);
    residual2 += r * r;
  }
  fk.residual_rms_m = std::sqrt(residual2 / static_cast<double>(numWinches()));
  fk.status = FkStatus::kOk;
  return fk;
}

// ---- Statics -------------------------------------------------------------------------

void RobotModel::wrenchMatrix(const Eigen::Vector3d& p_OM, Matrix6Xd& W) const {
  W.resize(6, p_OA_.cols());
  if (!parallelogram_) {
    const Eigen::Matrix3d R = solveRotation(p_OM);
    for (Eigen::Index k = 0; k < p_OA_.cols(); ++k) {
      const Eigen::Vector3d c = R * p_MB_.col(k);
      const Eigen::Vector3d u = -(p_OM + c - p_OA_.col(k)).normalized();
      W.col(k).head<3>() = u;
      W.col(k).tail<3>() = c.cross(u);
    }
    return;
  }
  for (Eigen::Index k = 0; k < p_OA_.cols(); ++k) {
    const Eigen::Vector3d u = -(p_OM + p_MB_.col(k) - p_OA_.col(k)).normalized();   // u_k = -E_k
    W.col(k).head<3>() = u;
    W.col(k).tail<3>() = p_MB_.col(k).cross(u);
  }
}

Matrix6Xd RobotModel::wrenchMatrix(const Eigen::Vector3d& p_OM) const {
  Matrix6Xd W;
  wrenchMatrix(p_OM, W);
  return W;
}

Vector6d RobotModel::requiredWrench(const Eigen::Vector3d& a_OM, const Eigen::Vector3d& f_ext,
                                    const Eigen::Vector3d& tau_ext) const {
  // Newton-Euler with omega = alpha = 0 (Eq. 14-15), rearranged as Eq. 16:
  //   m a = W t + m g + f_ext,   0 = (moments of W t) + r_g x m g + tau_ext.
  Vector6d w;
  w.head<3>() = mass_kg_ * (a_OM - g_) - f_ext;
  w.tail<3>() = -p_MG_.cross(mass_kg_ * g_) - tau_ext;
  return w;
}

Vector6d RobotModel::cableWrench(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R_OM,
                                 const Eigen::VectorXd& t) const {
  Vector6d w = Vector6d::Zero();
  for (Eigen::Index k = 0; k < p_OA_.cols(); ++k) {
    const Eigen::Vector3d b = R_OM * p_MB_.col(k);   // attachment from M, in {O}
    const Eigen::Vector3d f = -t[k] * (p_OM + b - p_OA_.col(k)).normalized();
    w.head<3>() += f;
    w.tail<3>() += b.cross(f);
  }
  return w;
}

Matrix6d RobotModel::cableWrenchDerivative(const Eigen::Vector3d& p_OM,
                                           const Eigen::VectorXd& t) const {
  // For cable k with l = p + R b - a, L = |l|, u = -l/L, f = t u, moment m = (R b) x f:
  //   du/dl = -P/L with P = I - u u^T;  dl/dp = I;  dl/dphi = -[b]x  (R = I);
  //   df/dp = -t P/L,   df/dphi = t P [b]x / L,
  //   dm/dp = [b]x df/dp,   dm/dphi = [f]x [b]x + [b]x df/dphi.
  // At a rotation R_OM(p) != I the same holds with b replaced by R b (phi on top of R).
  const Eigen::Matrix3d R = platformRotation(p_OM);
  Matrix6d D = Matrix6d::Zero();
  for (Eigen::Index k = 0; k < p_OA_.cols(); ++k) {
    const Eigen::Vector3d b = parallelogram_ ? Eigen::Vector3d(p_MB_.col(k)) : Eigen::Vector3d(R * p_MB_.col(k));
    const Eigen::Vector3d l = p_OM + b - p_OA_.col(k);
    const double L = l.norm();
    const Eigen::Vector3d u = -l / L;
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - u * u.transpose();
    const Eigen::Matrix3d Sb = skew(b);
    const Eigen::Matrix3d df_dp = -t[k] * P / L;
    const Eigen::Matrix3d df_dphi = t[k] * P * Sb / L;
    D.block<3, 3>(0, 0) += df_dp;
    D.block<3, 3>(0, 3) += df_dphi;
    D.block<3, 3>(3, 0) += Sb * df_dp;
    D.block<3, 3>(3, 3) += skew(t[k] * u) * Sb + Sb * df_dphi;
  }
  return D;
}

void RobotModel::winchTensions(const Eigen::VectorXd& t, Eigen::VectorXd& winch_tensions_n) const {
  winch_tensions_n.setZero(numWinches());
  for (Eigen::Index k = 0; k < t.size() && k < p_OA_.cols(); ++k) {
    winch_tensions_n[cable_winch_[static_cast<std::size_t>(k)]] += t[k];
  }
}

}  // namespace lcdr::model
