// Self-calibration of the LCDR from a recording of its own sensors (lcdr-calibrate).
//
// The robot has 6 winch lengths for 3 translational DOF and 6 measured winch tensions with a
// known mass: over many poses that identifies its own geometry (least squares over all
// samples, the auto-calibration of redundant cable robots; docs/model.md).
//
// Model of one sample s (notation of lcdr/model/robot_model.h), unknown pose p_s, and a small
// platform rotation phi_s (R_s = exp([phi_s]x): elastic pairs on one drum carry unequal
// tensions only through a tilt, estimation/estimator.h):
//   cable k of winch w:   L_k = |p_s + R_s b_k - a_k|,
//   the drum's pay-out:    l0_w = rho_w (y_w - delta_w)      y_w the encoder reading,
//                          delta_w its zero offset, rho_w = r_w / r_w,nominal (drum radius),
//   elastic stretch as the estimator uses it, per winch (n_w cables, measured tension T_w):
//     r_len = (mean_k L_k - l0_w (1 + T_w / (n_w EA))) / sigma_w          (one per winch)
//   the tensions of a drum's cables: t_k = T_w / n_w + EA (L_k - mean L) / l0_w
//   (a cable is EA (L - l0) / l0; the drum's cables share l0_w), and the static balance
//     r_F = (sum_k t_k u_k + m g - m a_s) / sigma_F,
//     r_M = (sum_k (R_s b_k) x t_k u_k + (R_s r_g) x m (g - a_s)) / sigma_M,
//   a_s the platform acceleration from the recorded estimates (central differences).
// Ideal cables (CalibrationOptions::cable_model): no stretch, no rotation, no balance.
//
// Parameters (the global ones): delta_w (every winch), the anchors of the cables that are
// alone on their winch (the lower anchors, 3 x 3 on the LCDR), EA; optionally the other
// anchors (the upper ones, on the machined top plate: they define {O}, the gauge, and are
// held fixed unless freed) and the drum radii. Everything else is the nominal config.
//
// Procedure (calibrate()): poses fitted with the nominal parameters (the residuals before);
// the information matrix of the free parameters with the poses eliminated (Schur
// complement), normalised to unit diagonal: its eigenvalues give the rank and the condition;
// directions with eigenvalue below kNullTolerance are not identified by the log: those
// mostly in optional parameters are held at their nominal value (a prior, reported), those
// mostly in the required ones make the log refused ("too little excitation", with the
// direction). Then all poses and free parameters together (Ceres, poses eliminated by the
// Schur complement), the information again at the solution, its inverse times the
// a-posteriori variance factor the covariance of every parameter.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lcdr/config/config.h"

namespace lcdr::calibration {

/// One recorded CABLE_STATE sample (with the estimate made from it, if recorded).
struct Sample {
  std::int64_t utime = 0;          ///< [us] sensor clock
  Eigen::VectorXd length_m;        ///< per winch, encoder reading
  Eigen::VectorXd tension_n;       ///< per winch, measured
  Eigen::Vector3d p_OM_guess = Eigen::Vector3d::Zero();   ///< initial pose (estimate or closed form)
  Eigen::Vector3d a_OM = Eigen::Vector3d::Zero();         ///< platform acceleration [m/s^2]
};

/// The usable samples of a log and why the others were left out.
struct Recording {
  std::vector<Sample> samples;
  std::int64_t cable_states = 0;        ///< CABLE_STATE messages in the log
  std::int64_t not_tension_control = 0; ///< left out: actuators disabled or braked
  std::int64_t faulty = 0;              ///< left out: a fault bit, a wrong size, a non-finite value
  std::int64_t no_pose = 0;             ///< left out: no estimate and no closed form
  std::int64_t estimates_used = 0;      ///< initial poses from POSE_ESTIMATE (the rest: closed form)
  double duration_s = 0.0;              ///< sensor time from the first to the last sample
};

/// Reads CABLE_STATE and POSE_ESTIMATE of an LCM log. Samples need tension control (HOLD or
/// TRACK) and no fault bit; the initial pose is the estimate of the same sensor_utime if it is
/// not LOST, else the closed-form FK of `nominal`; the acceleration is a central difference of
/// those poses over kAccelHalfWindowS. Throws std::runtime_error if the log cannot be read.
Recording readRecording(const std::string& log_path, const config::LcdrConfig& nominal);

/// Sets every sample's a_OM: central differences of p_OM_guess over +- kAccelHalfWindowS
/// (zero where the window leaves the recording), and duration_s.
void fillAccelerations(Recording& recording);

/// Central differences over +- this [s] (long enough that encoder quantisation does not
/// dominate: 2 um / (0.05 s)^2 is 1e-3 m/s^2).
constexpr double kAccelHalfWindowS = 0.05;

/// calibrate() leaves out a sample whose mean cable tension on some winch is below this
/// fraction of limits.t_min_n (near slack: outside the model), and every sample within
/// kSlackWindowS of one (the transient around it).
constexpr double kMinTensionFraction = 0.5;
constexpr double kSlackWindowS = 0.3;
/// Huber loss scale per sample, in sigmas: a sample the model does not fit (a dynamic
/// transient) pulls linearly, not quadratically.
constexpr double kHuberScale = 10.0;

struct CalibrationOptions {
  bool free_upper_anchors = false;   ///< also the anchors of cables that share a winch
  bool free_drum_radii = false;
  config::CableModel cable_model = config::CableModel::kElastic;   ///< what the log's robot had
  double force_sigma_n = 0.02;       ///< sigma_F of the force balance [N]
  double moment_sigma_nm = 0.002;    ///< sigma_M of the moment balance [N m]
  int max_iterations = 50;
  int threads = 1;
  bool verbose = false;              ///< Ceres' progress on stderr
};

/// A log refused for too little excitation, with the reason.
class ExcitationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Normalised eigenvalue below which a direction counts as not identified.
constexpr double kNullTolerance = 1e-9;
/// A log whose required parameters have a worse normalised condition than this is refused.
constexpr double kMaxCondition = 1e8;
/// Fewer samples than this: refused.
constexpr std::size_t kMinSamples = 500;
/// The smallest standard deviation of the poses along any axis must reach this [m]: a log
/// of one point, a line or a plane cannot identify an anchor.
constexpr double kMinPoseSpreadM = 0.01;

struct Parameter {
  std::string name;       ///< e.g. "winch 4 offset", "lower_1 anchor x", "EA"
  std::string unit;       ///< "m" or "N"
  double nominal = 0.0;
  double estimate = 0.0;
  double sigma = 0.0;     ///< 1 sigma; 0 when held fixed
  bool free = false;      ///< estimated (else held at nominal)
  bool required = false;  ///< one of the parameters every calibration estimates
};

struct ResidualStats {
  Eigen::VectorXd length_rms_m;   ///< per winch
  double force_rms_n = 0.0;
  double moment_rms_nm = 0.0;
  double cost = 0.0;              ///< Ceres cost 1/2 sum r^2 (weighted)
};

struct CalibrationResult {
  config::LcdrConfig calibrated;        ///< the nominal config with the estimates written in
  std::vector<Parameter> parameters;
  ResidualStats before, after;
  int rank = 0;                         ///< of the normalised information of the free parameters
  int free_parameters = 0;
  double condition = 0.0;               ///< normalised, of the identified part
  std::vector<std::string> fixed_directions;   ///< not identified by the log, held at nominal
  double variance_factor = 1.0;         ///< a-posteriori: cost per degree of freedom (2 cost / dof)
  std::size_t samples = 0;              ///< used
  std::size_t slack_samples = 0;        ///< left out: near slack (kMinTensionFraction, kSlackWindowS)
  int iterations = 0;
  double solve_time_s = 0.0;            ///< wall-clock time of calibrate()
  /// Per sample, per winch: the length residuals [m] before and after (for the plot).
  std::vector<double> sample_time_s;
  Eigen::MatrixXd residual_before_m, residual_after_m;   // samples x winches
};

/// Calibrates. Throws ExcitationError for a log that cannot identify the required parameters,
/// std::invalid_argument for unusable options.
CalibrationResult calibrate(const config::LcdrConfig& nominal, const Recording& recording,
                            const CalibrationOptions& options);

/// The model's residuals of one sample at pose (p_OM, rotation vector phi) with the parameters
/// of `config`, unweighted: per winch the length residual [m], then the force [N] and the
/// moment [N m] of the balance (elastic only).
Eigen::VectorXd sampleResidual(const config::LcdrConfig& config, const Sample& sample, const Eigen::Vector3d& p_OM,
                               const Eigen::Vector3d& phi, config::CableModel cable_model);

/// The complete config (every key of config/lcdr.yaml's schema) as YAML text that
/// config::parseConfig reads back to the same values (numbers at full precision).
std::string toYaml(const config::LcdrConfig& config, const std::string& header_comment = "");

/// DIR/calibration.md (residuals before/after, each parameter's change +- sigma, rank,
/// condition, fixed directions), DIR/residuals.png (gnuplot; data and script in DIR too).
/// Returns the markdown text. Throws std::runtime_error if DIR cannot be written.
std::string writeReport(const CalibrationResult& result, const Recording& recording, const std::string& dir);

}  // namespace lcdr::calibration
