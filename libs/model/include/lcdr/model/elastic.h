// Elastic cables on shared drums (docs/model.md §10-11): from what the encoders and load cells
// measure to the lengths the translation-only kinematics (§3-4) expects. One rule for every
// reader of cable lengths: the estimator before its fit, the controller's own closed-form
// kinematics when it answers without an estimate.
#pragma once

#include <Eigen/Core>

#include "lcdr/model/robot_model.h"

namespace lcdr::model {

/// The geometric length of a winch's cables from its encoder reading, for elastic cables
/// (docs/model.md §10, stretch compensation): the encoder reads the unstretched pay-out l0, and under
/// tension T a cable is l0 (1 + T / EA) long; the `cables` cables of a drum share its
/// measured tension equally. A negative measured tension counts as none.
inline double geometricLength(double payout_m, double winch_tension_n, double cables, double ea_n) {
  return payout_m * (1.0 + (winch_tension_n > 0.0 ? winch_tension_n : 0.0) / (cables * ea_n));
}

/// The platform's quasi-static tilt under the measured tensions, and the change of each
/// winch's mean length it causes (docs/model.md §11). Allocation-free after construction.
class TiltCorrection {
 public:
  static constexpr double kMaxTiltRad = 0.05;   // a larger predicted tilt is not trusted
  /// Steps on the tilted platform; the first is the linear prediction, each later one
  /// solves the pair length equations on the platform tilted by the current estimate, with
  /// the split of that tilt held (a fixed-point iteration; half a step about z). The geometric
  /// stiffness is ~10 % of the elastic one about x and y (~20 % on cables half as stiff), so
  /// each step gains about a factor 5 to 10.
  static constexpr int kRefinementSteps = 3;
  /// A refinement step larger than this fraction of the linear prediction is not taken (the
  /// linear prediction is used): the refinement is trusted only while it converges fast.
  static constexpr double kMaxRefinement = 0.25;
  /// The share of the fixed-point step taken about z (elastic.cpp).
  static constexpr double kYawStep = 0.5;

  TiltCorrection(const RobotModel& model, double ea_n);   // sizes only: no reference kept

  /// Predicts the tilt of `model`'s platform at position p_OM from the measured winch tensions: each pair i carries
  /// T_w / 2 +- d_i, the moment rows of Eq. 16 (with the model's r_g) give the splits d_i, and the pairs' length
  /// differences 2 d_i L / EA the tilt phi. False (and nothing changed) if the robot does not
  /// have exactly three pairs, a system is singular, or the tilt is not finite or above
  /// kMaxTiltRad.
  bool predict(const RobotModel& model, const Eigen::Vector3d& p_OM,
               const Eigen::Ref<const Eigen::VectorXd>& winch_tension_n);
  /// The same for cables of stiffness ea_n instead of the constructor's (the estimator's
  /// identified EA); false for an ea_n that is not finite and > 0.
  bool predict(const RobotModel& model, const Eigen::Vector3d& p_OM,
               const Eigen::Ref<const Eigen::VectorXd>& winch_tension_n, double ea_n);
  /// The same with the centre of mass at r_g_m (in the platform frame) instead of the model's
  /// (the estimator's identified one).
  bool predict(const RobotModel& model, const Eigen::Vector3d& p_OM,
               const Eigen::Ref<const Eigen::VectorXd>& winch_tension_n, double ea_n, const Eigen::Vector3d& r_g_m);
  /// The last predicted tilt (small rotation vector) [rad].
  const Eigen::Vector3d& tilt() const { return phi_; }
  /// Per winch: the change of its cables' mean length due to tilt() [m]; subtract it from
  /// the stretch-compensated lengths.
  const Eigen::VectorXd& lengthChange() const { return dl_m_; }

 private:
  double ea_n_;
  InverseKinematics ik_;   // at p_OM: R_OM(p_OM), E_k, L_k; the tilt is on top of R_OM(p_OM)
  Eigen::Matrix3Xd c0_;    // R_OM(p_OM) b_k
  Eigen::Matrix3Xd c_;     // the same tilted by the current phi
  Eigen::Matrix3Xd e_;     // E_k of the tilted platform
  Eigen::VectorXd length_;   // L_k of the tilted platform
  Eigen::VectorXd length0_;  // L_k at phi = 0
  Eigen::VectorXd dl_m_;
  Eigen::Vector3d phi_ = Eigen::Vector3d::Zero();
  int pair_winch_[3] = {0, 0, 0};
};

}  // namespace lcdr::model
