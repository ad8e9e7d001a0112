#include "lcdr/planning/path_check.h"

#include <algorithm>
#include <cmath>

#include "format.h"

namespace lcdr::planning {

using detail::num;
using detail::seconds;
using detail::vec;

namespace {

constexpr const char* kAxis[3] = {"x", "y", "z"};

// The tension band [t_min + margin, t_max - margin], checked before the solver is built so the
// error names the config keys.
double bandLow(const config::LcdrConfig& c) {
  const double lo = c.limits.t_min_n + c.limits.tension_margin_n;
  const double hi = c.limits.t_max_n - c.limits.tension_margin_n;
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo >= 0.0 && lo < hi)) {
    throw config::ConfigError("limits.tension_margin_n = " + num(c.limits.tension_margin_n) +
                              " leaves no tension band: [t_min_n + margin, t_max_n - margin] = [" +
                              num(lo) + ", " + num(hi) + "] N must be non-empty and >= 0");
  }
  return lo;
}

double stepOf(const config::LcdrConfig& c) {
  const double h = c.planner.check_step_s;
  if (!(std::isfinite(h) && h > 0.0)) {
    throw config::ConfigError("planner.check_step_s must be > 0, got " + num(h));
  }
  return h;
}

}  // namespace

PathChecker::PathChecker(const config::LcdrConfig& config)
    : model_(config.robot),
      box_min_m_(config.limits.workspace_min_m),
      box_max_m_(config.limits.workspace_max_m),
      step_s_(stepOf(config)),
      t_lo_n_(bandLow(config)),
      t_hi_n_(config.limits.t_max_n - config.limits.tension_margin_n),
      solver_(model_.numCables(), t_lo_n_, t_hi_n_),
      bounds_(model_.numCables(), model_.winchCables(), t_lo_n_, t_hi_n_,
              model_.massKg() * model_.gravity(), config.robot.com_uncertainty_m),
      W_(6, model_.numCables()),
      tensions_(Eigen::VectorXd::Zero(model_.numCables())) {}

std::string PathChecker::boxViolation(const Eigen::Vector3d& p) const {
  for (int j = 0; j < 3; ++j) {
    if (!(p[j] >= box_min_m_[j] - kBoxTolerance_m && p[j] <= box_max_m_[j] + kBoxTolerance_m)) {
      return std::string(kAxis[j]) + " in [" + num(box_min_m_[j]) + ", " + num(box_max_m_[j]) + "] m";
    }
  }
  return {};
}

std::string PathChecker::boxDescription() const {
  std::string out;
  for (int j = 0; j < 3; ++j) {
    if (j > 0) out += ", ";
    out += std::string(kAxis[j]) + " in [" + num(box_min_m_[j]) + ", " + num(box_max_m_[j]) + "] m";
  }
  return out;
}

PathCheckResult PathChecker::check(const trajectory::PiecewisePolynomial& path,
                                   const MotionLimits& limits) {
  PathCheckResult r;
  const double T = path.duration_s();
  const double v_max = limits.max_speed_mps * (1.0 + kLimitRelTol);
  const double a_max = limits.max_accel_mps2 * (1.0 + kLimitRelTol);
  solver_.resetWarmStart();
  const auto fail = [&r](PathProblem problem, double t_s, const Eigen::Vector3d& p, std::string why) {
    r.problem = problem;
    r.t_s = t_s;
    r.p_OM = p;
    r.reason = "at t = " + seconds(t_s) + " s " + why;
    return r;
  };
  // Samples k h while k h < T, then T itself, then the extra samples of short segments.
  times_.clear();
  for (long long k = 0;; ++k) {
    const double t_s = static_cast<double>(k) * step_s_;
    if (!(t_s < T)) break;
    times_.push_back(t_s);
  }
  times_.push_back(T);
  const std::vector<double>& knots = path.startTimes_s();
  bool extra = false;
  for (std::size_t k = 0; k < path.numSegments(); ++k) {
    const double h = knots[k + 1] - knots[k];
    if (h >= kMinSamplesPerSegment * step_s_) continue;
    for (int j = 1; j < kMinSamplesPerSegment; ++j) times_.push_back(knots[k] + h * j / kMinSamplesPerSegment);
    extra = true;
  }
  if (extra) std::sort(times_.begin(), times_.end());
  for (const double t_s : times_) {
    const trajectory::Sample s = path.evaluate(t_s);
    ++r.samples;
    if (!(s.p_OM.allFinite() && s.v_OM.allFinite() && s.a_OM.allFinite())) {
      return fail(PathProblem::kNonFinite, t_s, s.p_OM, "the path is not finite");
    }
    const std::string box = boxViolation(s.p_OM);
    if (!box.empty()) {
      return fail(PathProblem::kOutsideBox, t_s, s.p_OM,
                  "the path leaves the workspace box: p = " + vec(s.p_OM) + " m is outside " + box);
    }
    const double speed = s.v_OM.norm();
    if (!(speed <= v_max)) {
      return fail(PathProblem::kTooFast, t_s, s.p_OM,
                  "the path's speed " + num(speed) + " m/s is above the limit " +
                      num(limits.max_speed_mps) + " m/s (at p = " + vec(s.p_OM) + " m)");
    }
    const double accel = s.a_OM.norm();
    if (!(accel <= a_max)) {
      return fail(PathProblem::kAccelTooHigh, t_s, s.p_OM,
                  "the path's acceleration " + num(accel) + " m/s^2 is above the limit " +
                      num(limits.max_accel_mps2) + " m/s^2 (at p = " + vec(s.p_OM) + " m)");
    }
    model_.wrenchMatrix(s.p_OM, W_);
    bounds_.apply(W_, solver_);
    const tension::Result solved = solver_.solve(W_, model_.requiredWrench(s.a_OM), tensions_);
    if (!solved.ok()) {
      std::string why;
      if (solved.status == tension::Status::kInfeasible) {
        why = "infeasible";
      } else if (solved.status == tension::Status::kSingular) {
        why = "the wrench matrix is singular";
      } else {
        why = std::string("tension solver: ") + tension::toString(solved.status);
      }
      return fail(PathProblem::kTensionInfeasible, t_s, s.p_OM,
                  "the path needs tensions outside [" + num(t_lo_n_) + ", " + num(t_hi_n_) + "] N (" +
                      why + " at p = " + vec(s.p_OM) + " m, a = " + vec(s.a_OM) + " m/s^2)");
    }
  }
  return r;
}

}  // namespace lcdr::planning
