// The pose estimator: one CABLE_STATE sample (winch lengths and tensions) in, one
// platform position estimate out (docs/architecture.md, estimator). No LCM here: the process
// (EstimatorNode), tests, tools and log replay all call this class.
//
// Per sample (notation of lcdr/model/robot_model.h):
//   0. Encoder zero: robot.winches[w].length_offset_m is subtracted from each reading l_w.
//   1. Stretch (config estimator.compensate_stretch): an elastic cable's encoder reads its
//      unstretched pay-out l0; under tension T it is L = l0 (1 + T / EA) long (stiffness
//      EA / l0). With T = the winch's measured tension / the number of cables it winds
//      (the cables of a drum share the load equally), the geometric winch length is
//          z_w = l_w (1 + c T_w / (n_w EA)),
//      c the identified compliance scale EA_model / EA_true (1 without identification;
//      step 7). The tilt correction (2b) is predicted at the stiffness EA / c too.
//   2. Initial guess: at start-up the closed-form forward kinematics (Eq. 10-11, the
//      trilateration of the fk_winches, lower mirror solution); afterwards the position
//      the Kalman filter predicts for this sample's time (the previous estimate moved by
//      its velocity). If that leads nowhere, the closed form (nearer the prediction) is
//      tried before giving up.
//   3. Refinement (Ceres): minimise sum_w rho(r_w^2), r_w = (L_w(p_OM) - z_w) / f_w,
//      over all usable winches, L_w the inverse kinematics (Eq. 3-9), Cauchy loss rho of
//      scale robust_loss_scale sigmas, sigma_w = encoder_sigma_counts * 2 pi r_w /
//      counts_per_rev_w (the encoder's resolution in metres; model_sigma_m in quadrature),
//      f_w^2 = sigma_w^2 + g_w C g_w^T with the identified model's uncertainty (step 7: C the
//      covariance of the compliance scale and the centre-of-mass offset, g_w their regressors;
//      f_w = sigma_w without identification, and once the model is known).
//   4. Fault isolation. The fit is consistent if every included winch has
//      |z_w - L_w(p_OM)| <= fault_threshold_sigma * s_w, where s_w adds to sigma_w the
//      length error the compliance scale's own uncertainty can cause:
//          (fault_threshold_sigma s_w)^2 = (fault_threshold_sigma sigma_w)^2
//                                          + kComplianceSigmas^2 sum_w g_w C g_w^T,
//      g_w = (dz/dc, dz/dr_x, dz/dr_y) (per winch: stretch minus tilt change at the model's EA,
//      the tilt's change per metre of centre-of-mass offset), C their covariance; the sum is the
//      expected squared 2-norm of the length error the model's uncertainty leaves, which bounds
//      every winch's share of a least-squares residual of it: a wrong EA or centre of mass alone
//      never reads as a fault. If the fit of all winches is
//      not, each winch j is left out in turn (leave-one-out refits from the same guess);
//      the exclusions after which the others are consistent and winch j itself is not
//      are the candidates, and the one with the lowest remaining cost wins: DEGRADED,
//      excluded_winch = j. No candidate (two or more winches disagree): LOST. A winch
//      excluded at the previous sample is tried first (one refit while it stays faulty)
//      and re-admitted as soon as all winches are consistent again. An exclusion is only
//      decided on a converged fit; a fit stopped by Ceres' iteration limit is accepted
//      as OK only if consistent and within kTrustedMoveSigma f_w of its start (Ceres'
//      Cauchy steps converge linearly near a residual at the loss scale, estimator.cpp).
//      Two faults can occasionally mimic one fault plus a displacement within the
//      threshold (an observability limit of 6 lengths for 3 unknowns): then DEGRADED
//      with a wrong estimate; see the tests for how rare. A winch whose reading
//      is marked invalid by the caller, or is not finite, not > 0 or implausibly long
//      (kPlausibleLengthFactor), is excluded without a search; two such winches: LOST.
//   5. Covariance of the fit (Gauss-Newton at the solution, included winches only):
//          Sigma_p = (J^T W J)^-1,  J = dL/dp_OM (m_w x 3, RobotModel::winchLengthJacobian),
//          W = diag(1 / f_w^2)   (= (J^T J)^-1 sigma^2 for equal encoders).
//   6. Velocity: PositionFilter (position, velocity and the unexplained acceleration d, a
//      random walk of disturbance_walk_mps2_per_sqrt_s; measurement covariance Sigma_p),
//      driven by the acceleration the sample's tensions give, a = W_F t / m + g (cable k
//      carrying T_w / n_w; over the interval the mean of two samples'), of covariance
//      (tension_sigma_n / m)^2 sum_w u_w u_w^T (u_w the mean direction of winch w's cables).
//      With the sample's tension setpoints (and tension_blend_tau_s > 0) the input is
//      a_set + LP(a_meas - a_set): the setpoints' acceleration (no load-cell noise) plus the
//      measured minus the setpoints' one, low-passed with time constant tau (what the drums'
//      dynamics and friction add); the covariance is then the measured one times
//      alpha / (2 - alpha), alpha = 1 - exp(-dt / tau), the low-pass's share of white noise.
//      A sample without usable tensions holds the last input; one without setpoints takes
//      the measured tensions alone and restarts the low-pass at the next one. Initial std
//      devs: limits.max_speed_mps for the velocity, limits.max_accel_mps2 for d. A sample older than the previous one
//      restarts the estimator (log replay from the start); a gap without fixes longer than
//      kMaxFilterGapS, or kReacquireAfterLost LOST samples in a row, re-acquire from the
//      closed form as at start-up (the estimator never stays LOST on healthy data). With compliance
//      identification the walk is disturbance_walk_mps2_per_sqrt_s / c^1.5 for c > 1:
//      softer cables have lower modes, which the velocity filter must stay below.
//   7. Compliance identification (estimator.identify_compliance, with compensate_stretch):
//      after an OK or DEGRADED fit, the residuals of the winches in the fit update the
//      scale c (ComplianceIdentifier, compliance.h): the length redundancy sees a wrong EA
//      as a residual pattern along g that no translation explains. An excluded winch does
//      not feed it, and a sample whose residuals c cannot explain (a fault not yet
//      isolated) is skipped. The next sample's stretch and tilt use the new c. reset()
//      (and time going backwards) restarts it at c = 1.
//
// LOST: the fit is not used; the filter only predicts. position and velocity repeat the
// last good ones (zero before any), covariance is the filter's predicted position
// covariance (kNoFixVariance_m2 * I before any fix). Every output is always finite.
//
// Memory: every buffer is sized in the constructor; while tracking, update() itself
// allocates nothing (the closed form, used at start-up and re-acquisition only,
// allocates one small vector inside RobotModel). ceres::Solve does allocate its work
// space on every call (~120 small allocations per fit, measured): Ceres has no
// allocation-free Solve for a reused Problem.
// Not thread-safe: one Estimator per thread.
#pragma once

#include <cstdint>
#include <memory>

#include <Eigen/Core>

#include "lcdr/config/config.h"
#include "lcdr/estimation/compliance.h"
#include "lcdr/estimation/position_filter.h"
#include "lcdr/model/elastic.h"
#include "lcdr/model/robot_model.h"

namespace lcdr::estimation {

namespace detail {
class WinchLengthFit;
}

/// Values equal pose_estimate_t::HEALTH_* (checked where the message is filled in).
enum class Health : std::int8_t {
  kOk = 0,         ///< all winches consistent
  kDegraded = 1,   ///< usable; one winch excluded (Estimate::excluded_winch)
  kLost = 2,       ///< no valid estimate from this sample
};

const char* toString(Health health);

struct Estimate {
  std::int64_t sensor_utime = 0;                             ///< [us] the sample's utime
  Eigen::Vector3d p_OM = Eigen::Vector3d::Zero();            ///< position of M in {O} [m]
  Eigen::Vector3d v_OM = Eigen::Vector3d::Zero();            ///< velocity of M in {O} [m/s] (filter)
  Eigen::Vector3d tilt_rad = Eigen::Vector3d::Zero();        ///< predicted platform tilt (elastic cables) [rad]
  Eigen::Matrix3d cov_p_OM = Eigen::Matrix3d::Zero();        ///< covariance of p_OM [m^2]
  Eigen::Matrix3d cov_v_OM = Eigen::Matrix3d::Zero();        ///< covariance of v_OM [m^2/s^2] (filter)
  Health health = Health::kLost;
  int excluded_winch = -1;                                   ///< 0-based, -1 = none
  Eigen::VectorXd residual_m;   ///< per winch: z_w (compensated) - L_w(p_OM) [m]; 0 for an unusable reading
  Eigen::VectorXd length_m;     ///< per winch: z_w, the stretch-compensated lengths used [m]
  double compliance_scale = 1.0;  ///< c used for this sample's stretch and tilt (1 without identification)
  double compliance_sigma = 0.0;  ///< its std dev (0 without identification)
  bool identified = false;        ///< the scale (and the offset, if on) are identified, not the config's
  /// The identified offset of the centre of mass from the configured one, x and y, used for this
  /// sample's tilt [m] (0 without identification; docs/model.md §10, "Centre of mass").
  Eigen::Vector2d com_offset_m = Eigen::Vector2d::Zero();
  int iterations = 0;           ///< Ceres iterations, summed over this sample's fits
  int fits = 0;                 ///< least-squares solves for this sample (1 when all is well)
  double solve_time_us = 0.0;   ///< wall-clock time of update() [us]
};

class Estimator {
 public:
  /// Re-acquisition: after a gap longer than this without a fix (a stalled or restarted
  /// estimator, lost samples), the previous state says nothing useful about where the
  /// platform is now: the estimator starts over from the closed form (the start-up rule).
  static constexpr double kMaxFilterGapS = 0.02;
  /// ... and so it does after this many LOST samples in a row with usable readings: the
  /// prediction it was refining from has led it astray, the data may well be healthy.
  static constexpr int kReacquireAfterLost = 3;
  /// Position variance reported before any fix [m^2] ("unknown": 1 m std dev).
  static constexpr double kNoFixVariance_m2 = 1.0;
  /// A reading longer than this times the longest winch length in the workspace box is
  /// unusable (an encoder that wrapped, a garbage tension).
  static constexpr double kPlausibleLengthFactor = 2.0;
  /// A fit stopped by Ceres' iteration limit is used only if it moved less than this
  /// many of the fit's sigmas (the smallest f_w, step 3) from its start (see estimator.cpp,
  /// locate()).
  static constexpr double kTrustedMoveSigma = 100.0;
  /// The fault test allows this many std devs of the compliance scale's length error
  /// (step 4): the scale's Kalman variance is a Gaussian uncertainty, unlike the encoder
  /// sigma the fault threshold multiplies.
  static constexpr double kComplianceSigmas = 4.0;
  /// The step of the centre-of-mass regressors' differences [m]: small against the offsets
  /// identified (millimetres), large against rounding.
  static constexpr double kComStepM = 1e-3;

  /// Uses config.robot, config.estimator and config.limits (max_speed_mps, workspace box:
  /// its centre is the guess of last resort). Throws std::invalid_argument for unusable
  /// settings (e.g. a winch with no encoder resolution).
  explicit Estimator(const config::LcdrConfig& config);
  ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  /// Estimates from one sample. length_m, tension_n: one entry per winch (encoder length
  /// [m], measured winch tension [N]); a wrong size gives LOST. Bit w of invalid_winches
  /// marks winch w's reading as invalid (e.g. the drive's FAULT_ENCODER bit).
  /// setpoint_tension_n: the tension setpoints applied over the period that ends at this
  /// sample (CABLE_STATE.setpoint_tension_n), one per winch, when the sample has usable ones
  /// (contract::CableStateCheck::setpoint_usable); empty otherwise (step 6). Never throws;
  /// the result (valid until the next call) is always finite.
  const Estimate& update(std::int64_t utime, const Eigen::Ref<const Eigen::VectorXd>& length_m,
                         const Eigen::Ref<const Eigen::VectorXd>& tension_n, std::uint32_t invalid_winches = 0,
                         const Eigen::Ref<const Eigen::VectorXd>& setpoint_tension_n = Eigen::VectorXd());

  /// Forgets the past: the next sample starts from the closed form again.
  void reset();

  const Estimate& last() const { return out_; }
  /// True once a fix has been made (and no reset since).
  bool hasFix() const { return has_fix_; }
  const model::RobotModel& model() const { return model_; }
  /// sigma_w per winch [m].
  const Eigen::VectorXd& sigma() const { return sigma_m_; }
  const PositionFilter& filter() const { return filter_; }
  const config::EstimatorConfig& settings() const { return settings_; }
  /// The compliance identification (its scale stays 1 when it is off).
  const ComplianceIdentifier& compliance() const { return compliance_; }
  bool identifiesCompliance() const { return identify_; }

 private:
  struct Attempt;
  bool locate(const Eigen::Vector3d& guess, int forced_exclusion, Attempt& out);
  bool fitAndCheck(const Eigen::Vector3d& start, int excluded, Attempt& a);
  void writeResiduals(const Eigen::Vector3d& p_OM);
  // Step 6's prediction to utime, with the acceleration of the tensions as input.
  void predictWithTensions(std::int64_t utime, const Eigen::Ref<const Eigen::VectorXd>& tension_n, bool tensions_ok,
                           const Eigen::Ref<const Eigen::VectorXd>& setpoint_tension_n);

  config::EstimatorConfig settings_;
  model::RobotModel model_;
  int n_w_ = 0;
  double ea_n_ = 0.0;
  double initial_speed_sigma_mps_ = 1.0;
  double max_length_m_ = 0.0;       // longest plausible reading
  Eigen::Vector3d workspace_centre_ = Eigen::Vector3d::Zero();
  Eigen::VectorXd sigma_m_;         // sigma_w [m]
  Eigen::VectorXd cables_per_winch_;
  Eigen::VectorXd length_offset_m_; // robot.winches[*].length_offset_m
  Eigen::VectorXd max_tension_n_;   // contract::Bounds::max_winch_tension_n: the tilt's tensions
  std::unique_ptr<detail::WinchLengthFit> fit_;
  PositionFilter filter_;

  // Pre-allocated work space.
  Eigen::VectorXd z_m_;             // compensated lengths
  // Tilt compensation (elastic cables, docs/model.md §11).
  model::TiltCorrection tilt_;
  Eigen::VectorXd active_;          // weights of the current fit
  Eigen::VectorXd predicted_m_;     // L_w(p)
  Eigen::MatrixX3d J_;              // dL/dp (m_w x 3)
  Eigen::VectorXd usable_;          // 1 = the winch's reading is usable, 0 = not
  // Per winch dz_w/dc (stretch minus tilt change at the model's EA), dz_w/dr_x, dz_w/dr_y
  // (the tilt's length change per metre of centre-of-mass offset).
  Eigen::MatrixX3d regressors_m_;
  Eigen::VectorXd fault_sigma_m_;   // s_w of the fault test (step 4)
  Eigen::VectorXd fit_sigma_m_;     // f_w, the fit's per-winch sigma (step 3)
  Eigen::VectorXd fit_weight_;      // sigma_w / f_w
  Eigen::VectorXd in_fit_;          // winches in the chosen fit (identification input)
  model::Matrix6Xd W_;              // wrench matrix at the filter's position (step 6)
  Eigen::VectorXd cable_t_;         // per-cable tensions of the sample (step 6)
  bool identify_ = false;
  ComplianceIdentifier compliance_;
  bool has_compliance_utime_ = false;
  std::int64_t compliance_utime_ = 0;

  // State between samples.
  bool has_fix_ = false;
  int lost_streak_ = 0;   // LOST samples in a row with at most one unusable reading
  bool has_sample_ = false;
  std::int64_t last_utime_ = 0;
  std::int64_t last_fix_utime_ = 0;
  int last_excluded_ = -1;          // winch excluded by the residual test at the last fix
  Eigen::Vector3d last_p_OM_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_v_OM_ = Eigen::Vector3d::Zero();
  bool has_accel_ = false;          // a usable tension sample has been seen
  Eigen::Vector3d accel_ = Eigen::Vector3d::Zero();        // the last usable sample's acceleration [m/s^2]
  Eigen::Matrix3d accel_cov_ = Eigen::Matrix3d::Zero();    // and its covariance
  // The blend of step 6: the low-passed difference measured - setpoint acceleration, and the
  // blended input with its covariance (what a sample without usable tensions holds; without
  // the blend it holds accel_).
  bool has_blend_ = false;
  std::int64_t blend_utime_ = 0;
  Eigen::Vector3d blend_diff_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d blend_input_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d blend_input_cov_ = Eigen::Matrix3d::Zero();
  Estimate out_;
};

}  // namespace lcdr::estimation
