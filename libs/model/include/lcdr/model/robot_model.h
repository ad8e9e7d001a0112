// Kinematics and statics of a translational cable robot (the LCDR by default).
//
// Notation (Drake's monogram notation, used throughout the project):
//   {O}     fixed frame: origin at the centre of the top plate, z up.
//   {m}     platform frame, origin at the platform centre M. With every drum's cables an
//           exact parallelogram the platform only translates, so {m} has the orientation
//           of {O} (R_OM = I, Eq. 2). A surveyed geometry (pairs a few mm off a
//           parallelogram) makes the platform turn by the small R_OM(p_OM) that the
//           unequal pair lengths impose (docs/model.md §15); the simulator and the
//           functions that take an explicit R_OM allow any rotation.
//   p_OM    position of M measured from O, expressed in {O} [m].
//   p_OA_k  base anchor a_k of cable k, in {O}.
//   p_MB_k  platform attachment point b_k of cable k, measured from M, in {m}.
//   l_k     cable vector from its anchor to its attachment point:
//           l_k = p_OM + R_OM p_MB_k - p_OA_k; length L_k = |l_k|.
//   E_k     unit vector l_k / L_k, pointing from the base towards the platform (Eq. 5).
//   u_k     = -E_k, the direction in which cable k pulls the platform.
//   t_k     tension of cable k [N], >= 0.
//   delta_k cable k's length minus its winch's length, L_k = s_w + delta_k (0 for the
//           first cable of each winch, and for every cable of an exact parallelogram).
//   W(p)    6 x m wrench matrix, column k = [u_k ; (R_OM(p) b_k) x u_k] (forces, then
//           moments about M), so that the cables' wrench on the platform is W t (docs/model.md §5;
//           the paper's J of Eq. 17 up to sign).
//
// RobotModel is immutable after construction. Functions that run in the control loop
// write into caller-owned outputs and allocate nothing once those have the right size.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lcdr/config/config.h"

namespace lcdr::model {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;   // wrench matrix W (6 x m)

/// The rotation of the rotation vector phi (axis phi / |phi|, angle |phi|); the identity for
/// phi = 0.
Eigen::Matrix3d rotationOf(const Eigen::Vector3d& phi);

/// Result of the inverse kinematics (Eq. 3-9) at one platform position.
struct InverseKinematics {
  Eigen::VectorXd cable_lengths_m;   ///< L_k, one per cable (m)
  Eigen::VectorXd winch_lengths_m;   ///< one per winch: the length of the cables it winds
  Eigen::Matrix3Xd unit_vectors;     ///< E_k (3 x m), base -> platform, in {O}
  Eigen::Matrix3d R_OM = Eigen::Matrix3d::Identity();   ///< the platform's rotation R_OM(p_OM)
};

enum class FkStatus {
  kOk = 0,
  kInvalidInput,   ///< a length is non-finite or not > 0, or the count is wrong
  kInconsistent,   ///< the three spheres do not meet: the lengths cannot come from one pose
  kDegenerate,     ///< the three sphere centres are (nearly) collinear
};

const char* toString(FkStatus status);

/// Result of the closed-form forward kinematics (Eq. 10-11).
struct ForwardKinematics {
  FkStatus status = FkStatus::kInvalidInput;
  Eigen::Vector3d p_OM = Eigen::Vector3d::Zero();
  /// RMS over all winches of (measured - IK(p_OM)) winch length [m]; the redundant
  /// winches (the lower ones on the LCDR) show here how consistent the lengths are.
  double residual_rms_m = 0.0;
  /// How far the three spheres miss each other when kInconsistent (>= 0) [m^2].
  double inconsistency_m2 = 0.0;
};

class RobotModel {
 public:
  explicit RobotModel(const config::RobotConfig& robot);

  int numCables() const { return static_cast<int>(cable_winch_.size()); }
  int numWinches() const { return static_cast<int>(winch_cables_.size()); }
  double massKg() const { return mass_kg_; }
  const Eigen::Vector3d& gravity() const { return g_; }
  const Eigen::Vector3d& comOffset() const { return p_MG_; }
  /// a_k, column k (3 x m), in {O}.
  const Eigen::Matrix3Xd& anchors() const { return p_OA_; }
  /// b_k, column k (3 x m), from M in {m}.
  const Eigen::Matrix3Xd& attachments() const { return p_MB_; }
  /// 0-based winch of each cable.
  const std::vector<int>& cableWinch() const { return cable_winch_; }
  /// Cables wound by each winch.
  const std::vector<std::vector<int>>& winchCables() const { return winch_cables_; }
  const config::RobotConfig& config() const { return config_; }
  /// True when every drum's cables form an exact parallelogram with delta_k = 0: then
  /// R_OM(p) = I everywhere and the closed forms of Eq. 3-11 apply unchanged.
  bool isParallelogram() const { return parallelogram_; }
  /// delta_k per cable: L_k = s_w + delta_k (docs/model.md §15).
  const Eigen::VectorXd& cableLengthOffsets() const { return delta_; }
  /// The platform's rotation R_OM(p_OM) that the drums' pair constraints impose (the
  /// identity for a parallelogram robot).
  Eigen::Matrix3d platformRotation(const Eigen::Vector3d& p_OM) const;

  // ---- Inverse kinematics (Eq. 3-9) -------------------------------------------

  /// Cable lengths, winch lengths and unit vectors E_k at p_OM.
  void inverseKinematics(const Eigen::Vector3d& p_OM, InverseKinematics& out) const;
  InverseKinematics inverseKinematics(const Eigen::Vector3d& p_OM) const;

  /// Winch lengths only (m_w): s_w = L_k - delta_k, the same for every cable k the winch
  /// winds (computed as their mean) at the platform's rotation R_OM(p_OM).
  void winchLengths(const Eigen::Vector3d& p_OM, Eigen::VectorXd& winch_lengths_m) const;

  /// Cable vectors l_k (3 x m) for a general pose (p_OM, R_OM); used by the simulator.
  void cableVectors(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R_OM,
                    Eigen::Matrix3Xd& l) const;

  /// d(winch length)/d(p_OM) (m_w x 3), including the rotation's change dR_OM/dp
  /// (implicit-function theorem, docs/model.md §15); for a parallelogram the mean of the
  /// E_k^T of each winch's cables.
  void winchLengthJacobian(const Eigen::Vector3d& p_OM, Eigen::MatrixX3d& J) const;

  // ---- Forward kinematics (Eq. 10-11) -----------------------------------------

  /// Trilateration from the lengths of the three `fk_winches`: M lies on the spheres
  /// |p_OM - S_i| = L_i with S_i = a_k - b_k (Eq. 11). Of the two mirror solutions it
  /// returns the one nearer `p_near` if given (the paper's rule), else the lower one
  /// (z below the plane of the S_i: the platform hangs below the top plate at start-up).
  /// For a robot that is not a parallelogram the closed form (from each FK winch's first
  /// cable) is the initial guess of a Newton solve over (p_OM, rotation) of the three FK
  /// winch lengths and the three pair constraints (docs/model.md §15).
  /// Never throws: problems come back as a status.
  ForwardKinematics forwardKinematics(const Eigen::VectorXd& winch_lengths_m,
                                      const Eigen::Vector3d* p_near = nullptr) const;
  /// The three winches whose lengths the closed form uses.
  const std::array<int, 3>& fkWinches() const { return fk_winches_; }

  // ---- Statics and dynamics (Eq. 12-17) ----------------------------------------

  /// The wrench matrix W(p) (6 x m), column k = [u_k ; (R_OM(p) b_k) x u_k].
  void wrenchMatrix(const Eigen::Vector3d& p_OM, Matrix6Xd& W) const;
  Matrix6Xd wrenchMatrix(const Eigen::Vector3d& p_OM) const;

  /// The wrench the cables must supply (Eq. 16): W t = w with
  ///   w = [ m (a_OM - g) - f_ext ;  -r_g x m g - tau_ext ]
  /// for platform acceleration a_OM, external force f_ext and external moment tau_ext
  /// about M (both in {O}).
  Vector6d requiredWrench(const Eigen::Vector3d& a_OM,
                          const Eigen::Vector3d& f_ext = Eigen::Vector3d::Zero(),
                          const Eigen::Vector3d& tau_ext = Eigen::Vector3d::Zero()) const;

  /// The wrench [force ; moment about M] that tensions t apply at a general pose
  /// (p_OM, R_OM), each cable pulling its attachment point towards its anchor.
  /// Tensions are used as given (the caller clamps negative ones if it must).
  Vector6d cableWrench(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R_OM,
                       const Eigen::VectorXd& t) const;

  /// d(cable wrench)/d(pose) at (p_OM, R_OM(p_OM)) with the tensions t held fixed (6 x 6):
  /// columns are d/dp (3) and d/dphi (3), phi a small rotation vector applied on top of
  /// R_OM(p_OM) (R = exp([phi]x) R_OM(p_OM)).
  /// Its negative is the cables' geometric stiffness (docs/model.md §5).
  Matrix6d cableWrenchDerivative(const Eigen::Vector3d& p_OM, const Eigen::VectorXd& t) const;

  /// Winch tension setpoints from cable tensions: each winch gets the sum of the
  /// tensions of the cables it winds (docs/architecture.md, CABLE_CMD).
  void winchTensions(const Eigen::VectorXd& t, Eigen::VectorXd& winch_tensions_n) const;

 private:
  double winchLength(const Eigen::Vector3d& p_OM, int w) const;   // one winch of winchLengths()
  // General (non-parallelogram) model, docs/model.md §15. All allocation-free.
  Eigen::Matrix3d solveRotation(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R0) const;
  Eigen::Matrix3d solveRotation(const Eigen::Vector3d& p_OM) const;   // from the linear guess
  double winchLengthAt(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R, int w) const;
  Eigen::Matrix3d rotationJacobian(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R) const;
  Eigen::RowVector3d winchJacobianRow(const Eigen::Vector3d& p_OM, const Eigen::Matrix3d& R,
                                      const Eigen::Matrix3d& dphi_dp, int w) const;
  config::RobotConfig config_;
  double mass_kg_ = 0.0;
  Eigen::Vector3d g_;
  Eigen::Vector3d p_MG_;
  Eigen::Matrix3Xd p_OA_;   // a_k (3 x m)
  Eigen::Matrix3Xd p_MB_;   // b_k (3 x m)
  std::vector<int> cable_winch_;
  std::vector<std::vector<int>> winch_cables_;
  Eigen::VectorXd delta_;   // delta_k (m)
  bool parallelogram_ = true;
  // The three pair constraints (first cable, other cable) of the general model.
  std::array<std::array<int, 2>, 3> pairs_{};
  // Newton's initial guess R(p) ~ exp([dphi_dp (p - p_guess)]x) R(p_guess), about p_level.
  Eigen::Vector3d p_guess_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_guess_ = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d dphi_dp_guess_ = Eigen::Matrix3d::Zero();
  // Closed-form FK: sphere centres S_i = a_k - b_k of the three FK winches, and the
  // orthonormal frame of their plane, precomputed.
  std::array<int, 3> fk_winches_{};
  std::array<Eigen::Vector3d, 3> fk_centre_;
  Eigen::Vector3d fk_ex_, fk_ey_, fk_ez_;
  double fk_d_ = 0.0, fk_i_ = 0.0, fk_j_ = 0.0;
  bool fk_degenerate_ = false;
};

}  // namespace lcdr::model
