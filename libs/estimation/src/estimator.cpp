#include "lcdr/estimation/estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "lcdr/contract/messages.h"
#include "winch_length_fit.h"

namespace lcdr::estimation {
namespace {

using Clock = std::chrono::steady_clock;

double initialSpeedSigma(const config::LcdrConfig& config) {
  // The planner never commands more than max_speed_mps: a 1-sigma prior of that size.
  return config.limits.max_speed_mps > 0.0 ? config.limits.max_speed_mps : 1.0;
}

// The unexplained acceleration d at start-up: no command exceeds max_accel_mps2, a 1-sigma prior of that size.
double initialDisturbanceSigma(const config::LcdrConfig& config) {
  return config.limits.max_accel_mps2 > 0.0 ? config.limits.max_accel_mps2 : 10.0;
}

// sigma_w per winch [m]: encoder resolution and unmodelled effects (estimator.model_sigma_m)
// in quadrature. One count is 2 pi r / counts_per_rev of cable.
Eigen::VectorXd encoderSigmas(const config::LcdrConfig& config) {
  const std::size_t n = config.robot.winches.size();
  Eigen::VectorXd sigma(static_cast<Eigen::Index>(n));
  for (std::size_t w = 0; w < n; ++w) {
    const auto& winch = config.robot.winches[w];
    if (!(winch.drum_radius_m > 0.0) || winch.encoder_counts_per_rev <= 0) {
      throw std::invalid_argument("robot.winches[" + std::to_string(w + 1) +
                                  "]: drum_radius_m and encoder_counts_per_rev must be > 0");
    }
    sigma[static_cast<Eigen::Index>(w)] =
        std::hypot(config.estimator.encoder_sigma_counts * 2.0 * M_PI * winch.drum_radius_m /
                       static_cast<double>(winch.encoder_counts_per_rev),
                   config.estimator.model_sigma_m);
  }
  return sigma;
}

ComplianceSettings complianceSettings(const config::EstimatorConfig& e, const config::RobotConfig& robot) {
  ComplianceSettings s;
  s.scale_min = e.compliance_scale_min;
  s.scale_max = e.compliance_scale_max;
  s.prior_sigma = e.compliance_prior_sigma;
  s.walk_per_sqrt_s = e.compliance_walk_per_sqrt_s;
  s.noise_m = e.compliance_noise_m;
  s.com_radius_m = e.identify_com_offset ? robot.com_uncertainty_m : 0.0;
  return s;
}

// The encoder part of sigma_w (without model_sigma_m): the identification adds its own
// noise level (estimator.compliance_noise_m) to it.
Eigen::VectorXd resolutionSigmas(const config::LcdrConfig& config) {
  config::LcdrConfig c = config;
  c.estimator.model_sigma_m = 0.0;
  return encoderSigmas(c);
}

}  // namespace

const char* toString(Health health) {
  switch (health) {
    case Health::kOk: return "ok";
    case Health::kDegraded: return "degraded";
    case Health::kLost: return "lost";
  }
  return "unknown";
}

// One least-squares fit and its consistency check.
struct Estimator::Attempt {
  Eigen::Vector3d p_OM = Eigen::Vector3d::Zero();
  int excluded = -1;            // winch left out of this fit, -1 = none
  bool consistent = false;      // every included winch within the fault threshold
  bool converged = false;       // Ceres converged (not stopped by the iteration limit)
  double moved_m = 0.0;         // |p_OM - start|
  double cost = std::numeric_limits<double>::infinity();   // sum over included of (r / sigma)^2
  double excluded_sigmas = 0.0; // |r_j| / sigma_j of the excluded winch at p_OM
};

Estimator::Estimator(const config::LcdrConfig& config)
    : settings_(config.estimator),
      model_(config.robot),
      n_w_(model_.numWinches()),
      ea_n_(config.robot.cable_axial_stiffness_n),
      initial_speed_sigma_mps_(initialSpeedSigma(config)),
      workspace_centre_(0.5 * (config.limits.workspace_min_m + config.limits.workspace_max_m)),
      filter_(config.estimator.disturbance_walk_mps2_per_sqrt_s, initial_speed_sigma_mps_,
              initialDisturbanceSigma(config)),
      tilt_(model_, config.robot.cable_axial_stiffness_n),
      identify_(config.estimator.identify_compliance && config.estimator.compensate_stretch),
      compliance_(model_.numWinches(), resolutionSigmas(config), complianceSettings(config.estimator, config.robot)) {
  if (!(settings_.encoder_sigma_counts > 0.0) || !std::isfinite(settings_.encoder_sigma_counts)) {
    throw std::invalid_argument("estimator.encoder_sigma_counts must be > 0, got " +
                                std::to_string(settings_.encoder_sigma_counts));
  }
  if (!(settings_.fault_threshold_sigma > 0.0) || !std::isfinite(settings_.fault_threshold_sigma)) {
    throw std::invalid_argument("estimator.fault_threshold_sigma must be > 0, got " +
                                std::to_string(settings_.fault_threshold_sigma));
  }
  if (settings_.compensate_stretch && !(ea_n_ > 0.0 && std::isfinite(ea_n_))) {
    throw std::invalid_argument(
        "robot.cable_axial_stiffness_n must be > 0 when estimator.compensate_stretch is on, got " +
        std::to_string(ea_n_));
  }
  if (n_w_ > 32) throw std::invalid_argument("Estimator: at most 32 winches (invalid_winches mask)");
  sigma_m_ = encoderSigmas(config);
  cables_per_winch_.resize(n_w_);
  length_offset_m_.resize(n_w_);
  for (int w = 0; w < n_w_; ++w) {
    const auto& winch = config.robot.winches[static_cast<std::size_t>(w)];
    cables_per_winch_[w] = static_cast<double>(model_.winchCables()[static_cast<std::size_t>(w)].size());
    length_offset_m_[w] = winch.length_offset_m;
  }
  // Longest plausible reading: twice the longest winch length anywhere in the workspace
  // box (a longer one is an encoder that wrapped or a garbage tension, and its square
  // would overflow the cost).
  Eigen::VectorXd corner_lengths;
  const Eigen::Vector3d& lo = config.limits.workspace_min_m;
  const Eigen::Vector3d& hi = config.limits.workspace_max_m;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                            (corner & 4) ? hi.z() : lo.z());
    model_.winchLengths(p, corner_lengths);
    max_length_m_ = std::max(max_length_m_, kPlausibleLengthFactor * corner_lengths.maxCoeff());
  }
  // The tilt and the filter's input need every winch's tension, in the bounds every reader of
  // CABLE_STATE applies.
  max_tension_n_ = contract::boundsFor(config).max_winch_tension_n;
  fit_ = std::make_unique<detail::WinchLengthFit>(model_, sigma_m_, settings_.robust_loss_scale,
                                                  settings_.max_iterations);
  z_m_ = Eigen::VectorXd::Zero(n_w_);
  active_ = Eigen::VectorXd::Ones(n_w_);
  usable_ = Eigen::VectorXd::Ones(n_w_);
  predicted_m_ = Eigen::VectorXd::Zero(n_w_);
  J_ = Eigen::MatrixX3d::Zero(n_w_, 3);
  regressors_m_ = Eigen::MatrixX3d::Zero(n_w_, 3);
  fault_sigma_m_ = sigma_m_;
  fit_sigma_m_ = sigma_m_;
  fit_weight_ = Eigen::VectorXd::Ones(n_w_);
  in_fit_ = Eigen::VectorXd::Zero(n_w_);
  out_.residual_m = Eigen::VectorXd::Zero(n_w_);
  out_.length_m = Eigen::VectorXd::Zero(n_w_);
  W_ = model::Matrix6Xd::Zero(6, model_.numCables());
  cable_t_ = Eigen::VectorXd::Zero(model_.numCables());
  reset();
}

Estimator::~Estimator() = default;

void Estimator::reset() {
  filter_.reset();
  has_fix_ = false;
  lost_streak_ = 0;
  has_sample_ = false;
  last_utime_ = 0;
  last_fix_utime_ = 0;
  last_excluded_ = -1;
  last_p_OM_.setZero();
  last_v_OM_.setZero();
  has_accel_ = false;
  accel_.setZero();
  accel_cov_.setZero();
  has_blend_ = false;
  blend_utime_ = 0;
  blend_diff_.setZero();
  blend_input_.setZero();
  blend_input_cov_.setZero();
  compliance_.reset();
  has_compliance_utime_ = false;
  compliance_utime_ = 0;
}

bool Estimator::fitAndCheck(const Eigen::Vector3d& start, int excluded, Attempt& a) {
  a = Attempt{};
  a.excluded = excluded;
  // Weights: the fit's residual of winch w is (L_w - z_w) / sigma_w * active_w, so
  // active_w = sigma_w / f_w weighs it by the length's whole uncertainty f_w (step 3).
  active_ = usable_.cwiseProduct(fit_weight_);
  if (excluded >= 0) active_[excluded] = 0.0;
  Eigen::Vector3d p = start;
  const detail::FitResult r = fit_->solve(z_m_, active_, p);
  out_.iterations += r.iterations;
  ++out_.fits;
  if (!r.usable) return false;
  a.converged = r.converged;
  a.moved_m = (p - start).norm();
  a.p_OM = p;
  model_.winchLengths(p, predicted_m_);
  const double threshold = settings_.fault_threshold_sigma;
  a.consistent = true;
  a.cost = 0.0;
  for (int w = 0; w < n_w_; ++w) {
    if (usable_[w] == 0.0) continue;
    const double sigmas = std::abs(z_m_[w] - predicted_m_[w]) / fault_sigma_m_[w];
    if (w == excluded) {
      a.excluded_sigmas = sigmas;
      continue;
    }
    a.cost += sigmas * sigmas;
    if (!(sigmas <= threshold)) a.consistent = false;   // also catches NaN
  }
  return a.consistent;
}

bool Estimator::locate(const Eigen::Vector3d& guess, int forced_exclusion, Attempt& a) {
  const double threshold = settings_.fault_threshold_sigma;
  // Ceres drops the curvature correction of a loss with rho'' < 0 (Cauchy's), so near an
  // optimum where a residual sits at or beyond the loss scale it converges only linearly
  // and may stop at the iteration limit. Such a fit is trusted only if it stayed near
  // its start (the prediction, itself consistent with the last lengths): then the
  // remaining error is a fraction of that small move. One that travelled far may sit
  // anywhere between a bad guess and the solution, where a wrong exclusion can look
  // consistent: exclusions are decided on converged fits only.
  const double trusted_move_m = kTrustedMoveSigma * fit_sigma_m_.minCoeff();   // = sigma_w once c is known
  const auto acceptable = [trusted_move_m](const Attempt& t) {
    return t.consistent && (t.converged || t.moved_m <= trusted_move_m);
  };
  const auto justifiedExclusion = [threshold](const Attempt& t) {
    return t.consistent && t.converged && t.excluded_sigmas > threshold;
  };

  // A reading the caller marked invalid is left out without a search; with it gone there
  // is no redundancy left to isolate a second fault with any confidence.
  if (forced_exclusion >= 0) {
    fitAndCheck(guess, forced_exclusion, a);
    return acceptable(a);
  }

  // The winch excluded at the last fix first: one refit while it stays faulty.
  if (last_excluded_ >= 0) {
    fitAndCheck(guess, last_excluded_, a);
    if (justifiedExclusion(a)) return true;
    if (acceptable(a)) {
      Attempt all;
      fitAndCheck(a.p_OM, -1, all);
      if (acceptable(all)) {   // consistent again: re-admitted
        a = all;
        return true;
      }
    }
  }

  fitAndCheck(guess, -1, a);
  if (acceptable(a)) return true;

  // Leave-one-out: the exclusion that makes the other winches consistent, while the
  // excluded one is not; the lowest remaining cost if several do.
  Attempt best, trial;
  for (int j = 0; j < n_w_; ++j) {
    fitAndCheck(guess, j, trial);
    if (!justifiedExclusion(trial)) continue;
    if (trial.cost < best.cost) best = trial;
  }
  if (best.excluded < 0) return false;
  a = best;
  return true;
}

void Estimator::predictWithTensions(std::int64_t utime, const Eigen::Ref<const Eigen::VectorXd>& tension_n,
                                    bool tensions_ok, const Eigen::Ref<const Eigen::VectorXd>& setpoint_tension_n) {
  // The acceleration of this sample's tensions, a = W t / m + g, cable k carrying its winch's
  // tension / n_w (docs/model.md §10, step 6), at the filter's last position (the platform
  // moves < 1 mm in a sample; W hardly changes). Its covariance: each winch's measurement
  // independent, of std dev tension_sigma_n, along the mean direction u_w of its cables:
  // Q_a = (sigma_T / m)^2 sum_w u_w u_w^T.
  // Over the interval since the last sample the tensions went from the last sample's to this
  // one's: the input is their mean (and, the two independent, a quarter of the summed
  // covariance). A sample without a usable tension holds the last sample's acceleration (the
  // tensions change little in a sample; what they do change, d and the fixes take up).
  // With setpoints the load cells only correct the setpoints' acceleration, through a
  // low-pass: their noise is white and the setpoints' error (the drums' dynamics) slow
  // (docs/model.md §10, step 7; docs/stability.md, "Where that noise comes from").
  Eigen::Vector3d input = has_blend_ ? blend_input_ : accel_;
  Eigen::Matrix3d input_cov = has_blend_ ? blend_input_cov_ : accel_cov_;
  if (tensions_ok) {
    const Eigen::Vector3d p = filter_.initialised() ? filter_.position() : last_p_OM_;
    model_.wrenchMatrix(p, W_);
    for (int k = 0; k < model_.numCables(); ++k) {
      const int w = model_.cableWinch()[static_cast<std::size_t>(k)];
      cable_t_[k] = tension_n[w] / cables_per_winch_[w];
    }
    const double m = model_.massKg();
    const Eigen::Vector3d a_now = W_.topRows<3>() * cable_t_ / m + model_.gravity();
    Eigen::Matrix3d cov_now = Eigen::Matrix3d::Zero();
    for (int w = 0; w < n_w_; ++w) {
      Eigen::Vector3d u = Eigen::Vector3d::Zero();
      for (int k : model_.winchCables()[static_cast<std::size_t>(w)]) u += W_.col(k).head<3>();
      u /= cables_per_winch_[w];
      cov_now.noalias() += u * u.transpose();
    }
    cov_now *= (settings_.tension_sigma_n / m) * (settings_.tension_sigma_n / m);
    const double tau = settings_.tension_blend_tau_s;
    // contract::checkCableState's setpoint_usable: every winch's set, none implausible.
    bool setpoints_ok = tau > 0.0 && setpoint_tension_n.size() == n_w_;
    for (int w = 0; setpoints_ok && w < n_w_; ++w) {
      setpoints_ok = contract::usableWinchSetpoint(setpoint_tension_n[w], max_tension_n_[w]);
    }
    if (setpoints_ok) {
      for (int k = 0; k < model_.numCables(); ++k) {
        const int w = model_.cableWinch()[static_cast<std::size_t>(k)];
        cable_t_[k] = setpoint_tension_n[w] / cables_per_winch_[w];
      }
      const Eigen::Vector3d a_set = W_.topRows<3>() * cable_t_ / m + model_.gravity();
      double alpha = 1.0;
      if (has_blend_ && utime > blend_utime_) {
        alpha = 1.0 - std::exp(-static_cast<double>(utime - blend_utime_) * 1e-6 / tau);
      }
      const Eigen::Vector3d diff = a_now - a_set;
      blend_diff_ = has_blend_ ? Eigen::Vector3d(blend_diff_ + alpha * (diff - blend_diff_)) : diff;
      has_blend_ = true;
      blend_utime_ = utime;
      input = blend_input_ = a_set + blend_diff_;
      input_cov = blend_input_cov_ = cov_now * (alpha / (2.0 - alpha));
    } else {
      has_blend_ = false;
      input = has_accel_ ? Eigen::Vector3d(0.5 * (accel_ + a_now)) : a_now;
      input_cov = has_accel_ ? Eigen::Matrix3d(0.25 * (accel_cov_ + cov_now)) : cov_now;
    }
    accel_ = a_now;
    accel_cov_ = cov_now;
    has_accel_ = true;
  }
  if (!filter_.initialised()) return;
  if (has_accel_) {
    filter_.predict(utime, input, input_cov);
  } else {
    filter_.predict(utime);
  }
}

void Estimator::writeResiduals(const Eigen::Vector3d& p_OM) {
  model_.winchLengths(p_OM, predicted_m_);
  for (int w = 0; w < n_w_; ++w) {
    out_.residual_m[w] = usable_[w] != 0.0 ? z_m_[w] - predicted_m_[w] : 0.0;
  }
}

const Estimate& Estimator::update(std::int64_t utime, const Eigen::Ref<const Eigen::VectorXd>& length_m,
                                  const Eigen::Ref<const Eigen::VectorXd>& tension_n, std::uint32_t invalid_winches,
                                  const Eigen::Ref<const Eigen::VectorXd>& setpoint_tension_n) {
  const Clock::time_point t0 = Clock::now();
  out_.sensor_utime = utime;
  out_.iterations = 0;
  out_.fits = 0;
  out_.excluded_winch = -1;
  out_.tilt_rad.setZero();

  if (has_sample_ && utime < last_utime_) reset();   // time went backwards: a new run
  has_sample_ = true;
  last_utime_ = utime;

  // 1. Usable readings and stretch compensation: z_w = l_w (1 + c T_w / (n_w EA)), with the
  // stretch at the model's EA kept as the regressor g_w = dz_w/dc of the identification.
  const bool sizes_ok = length_m.size() == n_w_ && tension_n.size() == n_w_;
  const double c = identify_ ? compliance_.scale() : 1.0;
  out_.compliance_scale = c;
  out_.compliance_sigma = identify_ ? compliance_.sigma() : 0.0;
  out_.identified = identify_;
  const Eigen::Vector2d com = identify_ ? compliance_.comOffset() : Eigen::Vector2d::Zero();
  out_.com_offset_m = com;
  regressors_m_.setZero();
  int unusable = 0, forced = -1;
  for (int w = 0; w < n_w_; ++w) {
    // The encoder's zero error (robot.winches[*].length_offset_m, calibrated) first.
    double z = sizes_ok ? length_m[w] - length_offset_m_[w] : std::numeric_limits<double>::quiet_NaN();
    double g = 0.0;
    if (sizes_ok && settings_.compensate_stretch) {
      const double t_n = tension_n[w];   // a non-finite tension makes the reading unusable
      if (std::isfinite(t_n)) {
        g = model::geometricLength(z, t_n, cables_per_winch_[w], ea_n_) - z;
        // The stiffness EA / c: at c = 1 exactly the model's stretch, bit for bit.
        z = model::geometricLength(z, t_n, cables_per_winch_[w], ea_n_ / c);
      } else {
        z = g = std::numeric_limits<double>::quiet_NaN();
      }
    }
    const bool ok = ((invalid_winches >> w) & 1u) == 0u && std::isfinite(z) && z > 0.0 && z <= max_length_m_;
    usable_[w] = ok ? 1.0 : 0.0;
    z_m_[w] = ok ? z : 0.0;   // an excluded winch's length never reaches the arithmetic
    regressors_m_(w, 0) = ok ? g : 0.0;
    out_.length_m[w] = z_m_[w];
    if (!ok) {
      ++unusable;
      forced = w;
    }
  }

  // 2. Initial guess.
  if (has_fix_ && (static_cast<double>(utime - last_fix_utime_) * 1e-6 > kMaxFilterGapS ||
                   lost_streak_ >= kReacquireAfterLost)) {
    filter_.reset();
    has_fix_ = false;   // start over from the closed form
    lost_streak_ = 0;
  }
  // The tilt (2b) and the filter's input need every winch's tension, in the bounds every
  // reader of CABLE_STATE applies.
  bool tensions_ok = sizes_ok;
  for (int w = 0; sizes_ok && w < n_w_; ++w) {
    tensions_ok = tensions_ok && contract::plausibleWinchTension(tension_n[w], max_tension_n_[w]);
  }
  // With a softer robot than modelled (c > 1) the cable modes are lower, by sqrt(c). The
  // filter's bandwidth is ~ (sigma_d^2 / R)^(1/6), so sigma_d / c^1.5 lowers it with them and
  // keeps the margin to those modes the config's walk was chosen for (docs/stability.md). A
  // stiffer robot keeps the config's.
  if (identify_) {
    filter_.setDisturbanceWalk(settings_.disturbance_walk_mps2_per_sqrt_s / std::pow(std::max(1.0, c), 1.5));
  }
  predictWithTensions(utime, tension_n, tensions_ok, setpoint_tension_n);
  Eigen::Vector3d guess = workspace_centre_;
  bool tracking = false;
  if (has_fix_) {
    guess = filter_.initialised() ? filter_.position() : last_p_OM_;
    tracking = true;
  } else {
    const model::ForwardKinematics fk = model_.forwardKinematics(z_m_);   // lower solution
    if (fk.status == model::FkStatus::kOk) guess = fk.p_OM;
  }

  // 2b. Elastic cables: remove the length change of the platform's tilt (docs/model.md §11).
  // The tilt comes from the tensions, so a winch left out for its encoder keeps it for the
  // others (without it the five-winch estimate of the elastic circle, the loop closed on it, was
  // 0.6 mm off); it is lost only with a tension that cannot be used. The tilt is the pairs'
  // differential stretch, predicted at the identified stiffness EA / c. To first order it is
  // proportional to c, so its share of the regressor g = dz/dc is -(length change) / c.
  if (settings_.compensate_stretch && settings_.compensate_tilt && tensions_ok && unusable <= 1 && guess.allFinite()) {
    // With the centre of mass identified, its regressors first: the tilt's length change per
    // metre of offset in x and y, by differences of kComStepM (the tilt is linear in the
    // offset's gravity moment to first order); the prediction at the identified point last, so
    // that tilt_ holds it. The balance says something about the centre of mass only while the
    // cables carry the platform: with less than its weight in them the tensions are not the
    // robot's (a drive off, a test without tensions).
    const Eigen::Vector3d r_g = model_.comOffset() + Eigen::Vector3d(com.x(), com.y(), 0.0);
    bool com_ok = identify_ && compliance_.identifiesCom() &&
                  tension_n.sum() > model_.massKg() * model_.gravity().norm();
    for (int axis = 0; com_ok && axis < 2; ++axis) {
      com_ok = tilt_.predict(model_, guess, tension_n, ea_n_ / c, r_g + kComStepM * Eigen::Vector3d::Unit(axis));
      if (com_ok) regressors_m_.col(1 + axis) = tilt_.lengthChange();
    }
    const bool tilted = tilt_.predict(model_, guess, tension_n, ea_n_ / c, r_g);
    com_ok = com_ok && tilted;   // without the prediction at r_g no difference can be taken
    if (tilted) {
      const Eigen::VectorXd& dl = tilt_.lengthChange();
      for (int w = 0; w < n_w_; ++w) {
        z_m_[w] -= dl[w];
        regressors_m_(w, 0) -= dl[w] / c;
        out_.length_m[w] = z_m_[w];
      }
      out_.tilt_rad = tilt_.tilt();
      if (com_ok) {
        for (int axis = 0; axis < 2; ++axis) regressors_m_.col(1 + axis) = (dl - regressors_m_.col(1 + axis)) / kComStepM;
      }
    }
    if (!com_ok) regressors_m_.rightCols<2>().setZero();
    for (int w = 0; w < n_w_; ++w) {
      if (usable_[w] == 0.0) regressors_m_.row(w).setZero();
    }
  }

  // 2c. The identified model's uncertainty, g_w C g_w^T per winch (C the covariance of the scale
  // and the offset). In the fit's weights, per winch (f_w, 1 sigma of each length). In the fault
  // test, per winch s_w: kComplianceSigmas times its square root summed over the usable winches
  // against fault_threshold_sigma encoder sigmas: a fit spreads a common error of the lengths over
  // all of them, and a least-squares residual (a projection) is never longer than what it
  // projects (estimator.h, steps 3-4).
  if (identify_) {
    const Eigen::Matrix3d& cov = compliance_.covariance();
    double total_var = 0.0;
    for (int w = 0; w < n_w_; ++w) {
      const Eigen::RowVector3d g = regressors_m_.row(w);
      const double var = std::max(0.0, g.dot(cov * g.transpose()));
      total_var += var;
      fit_sigma_m_[w] = std::sqrt(sigma_m_[w] * sigma_m_[w] + var);
      fit_weight_[w] = sigma_m_[w] / fit_sigma_m_[w];
    }
    const double k = kComplianceSigmas * std::sqrt(total_var) / settings_.fault_threshold_sigma;
    for (int w = 0; w < n_w_; ++w) fault_sigma_m_[w] = std::hypot(sigma_m_[w], k);
  }

  // 3-4. Refinement and fault isolation.
  Attempt a;
  bool ok = unusable <= 1 && locate(guess, unusable == 1 ? forced : -1, a);
  if (!ok && tracking && unusable <= 1) {
    // Re-acquire from the closed form: the mirror solution nearer the prediction, then
    // (if that was not it) the lower one, the start-up rule.
    Eigen::Vector3d tried = guess;
    const Eigen::Vector3d* const nears[2] = {&guess, nullptr};
    for (const Eigen::Vector3d* p_near : nears) {
      const model::ForwardKinematics fk = model_.forwardKinematics(z_m_, p_near);
      if (fk.status != model::FkStatus::kOk || fk.p_OM == tried) continue;
      tried = fk.p_OM;
      ok = locate(fk.p_OM, unusable == 1 ? forced : -1, a);
      if (ok) break;
    }
  }

  // 5. Covariance of the fit: (J^T W J)^-1 over the included winches.
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  if (ok) {
    model_.winchLengthJacobian(a.p_OM, J_);
    Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
    for (int w = 0; w < n_w_; ++w) {
      if (usable_[w] == 0.0 || w == a.excluded) continue;
      const Eigen::RowVector3d row = J_.row(w);
      info.noalias() += row.transpose() * row / (fit_sigma_m_[w] * fit_sigma_m_[w]);
    }
    const Eigen::LLT<Eigen::Matrix3d> llt(info);
    if (llt.info() == Eigen::Success) {
      cov = llt.solve(Eigen::Matrix3d::Identity());
      cov = 0.5 * (cov + cov.transpose()).eval();
    }
    ok = llt.info() == Eigen::Success && cov.allFinite() && a.p_OM.allFinite();
  }

  // 6. Filter and output.
  if (ok) {
    if (!filter_.initialised() || !filter_.update(a.p_OM, cov)) filter_.initialise(utime, a.p_OM, cov);
    out_.p_OM = a.p_OM;
    out_.cov_p_OM = cov;
    out_.v_OM = filter_.velocity();
    out_.cov_v_OM = filter_.velocityCovariance();
    out_.excluded_winch = a.excluded;
    out_.health = a.excluded >= 0 ? Health::kDegraded : Health::kOk;
    has_fix_ = true;
    last_fix_utime_ = utime;
    lost_streak_ = 0;
    last_excluded_ = unusable == 0 ? a.excluded : -1;
  }
  if (!ok || !out_.v_OM.allFinite() || !out_.cov_v_OM.allFinite()) {
    if (unusable <= 1) ++lost_streak_;
    out_.health = Health::kLost;
    out_.excluded_winch = -1;
    out_.p_OM = last_p_OM_;
    out_.v_OM = last_v_OM_;
    if (filter_.initialised() && filter_.covariance().allFinite()) {
      out_.cov_p_OM = filter_.positionCovariance();
      out_.cov_v_OM = filter_.velocityCovariance();
    } else {
      out_.cov_p_OM = Eigen::Matrix3d::Identity() * kNoFixVariance_m2;
      const double s = initial_speed_sigma_mps_;
      out_.cov_v_OM = Eigen::Matrix3d::Identity() * (s * s);
    }
  } else {
    last_p_OM_ = out_.p_OM;
    last_v_OM_ = out_.v_OM;
  }
  writeResiduals(out_.p_OM);
  if (!out_.residual_m.allFinite()) out_.residual_m.setZero();

  // 7. Compliance identification from this fit's residuals (J_ is dL/dp at a.p_OM, step 5).
  if (identify_ && ok && out_.health != Health::kLost) {
    for (int w = 0; w < n_w_; ++w) in_fit_[w] = (usable_[w] != 0.0 && w != a.excluded) ? 1.0 : 0.0;
    const double dt_s = has_compliance_utime_ ? static_cast<double>(utime - compliance_utime_) * 1e-6 : 0.0;
    compliance_.updateWithCom(dt_s, out_.residual_m, regressors_m_, J_, in_fit_);
    has_compliance_utime_ = true;
    compliance_utime_ = utime;
  }
  out_.solve_time_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  return out_;
}

}  // namespace lcdr::estimation
