// The planner's safety check of a whole path (docs/architecture.md, "Safety chain": the planner
// refuses any mission whose path leaves the tension-feasible workspace).
//
// The path p(t), v(t), a(t) of the platform centre M is sampled at t = 0, h, 2h, ... and at its
// end t = T (h = planner.check_step_s), and a segment shorter than kMinSamplesPerSegment h also
// at kMinSamplesPerSegment - 1 evenly spaced inner points (so a very short, violent move cannot
// fall between two samples). At each sample, in time order:
//   1. p, v, a are finite;
//   2. p lies in the workspace box limits.workspace_min_m .. workspace_max_m (inclusive, with
//      kBoxTolerance_m for rounding);
//   3. |v| <= the speed limit and |a| <= the acceleration limit (relative tolerance
//      kLimitRelTol);
//   4. there are cable tensions t with W(p) t = w(a) and
//        t_min + margin <= t_k <= t_max - margin      (Eq. 22 of the LCDR paper)
//      for the wrench the path itself needs, w = requiredWrench(a) (Eq. 16: m (a - g), no
//      external load; docs/model.md §5), solved by lcdr::tension::TensionSolver, warm-started
//      from the previous sample (the samples are close, so the active set rarely changes).
// The first failing sample is reported with its time and position.
//
// Assumptions: between samples the path is as feasible as at them. With the default 2 ms step a
// path at 1 m/s moves 2 mm between samples; the margin on the tensions (limits.tension_margin_n)
// is what absorbs the change of the tensions over that distance. The check is only as good as
// the ideal-cable model of lcdr::model (massless, inextensible cables).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/tension/cable_bounds.h"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/trajectory/piecewise_polynomial.h"

namespace lcdr::planning {

/// Rounding allowance of the box test [m]: a path that runs along a face of the box (e.g. a
/// circle touching it) is not rejected for a last-bit excursion.
inline constexpr double kBoxTolerance_m = 1e-9;
/// Relative allowance of the speed and acceleration tests. The limits are planning limits, not
/// physical ones (the tension test is the physical one); 1e-4 covers rounding and the sampled
/// peak of PiecewisePolynomial::stopFrom (which may exceed its target by ~2e-5 relative).
inline constexpr double kLimitRelTol = 1e-4;

/// A segment shorter than this many check steps gets this many samples per segment.
inline constexpr int kMinSamplesPerSegment = 4;

/// Speed and acceleration limits of one path [m/s, m/s^2].
struct MotionLimits {
  double max_speed_mps = 0.0;
  double max_accel_mps2 = 0.0;
};

enum class PathProblem {
  kNone = 0,
  kNonFinite,
  kOutsideBox,
  kTooFast,
  kAccelTooHigh,
  kTensionInfeasible,   ///< no tensions within the bounds (or a singular wrench matrix)
};

struct PathCheckResult {
  PathProblem problem = PathProblem::kNone;
  std::string reason;     ///< "" when ok, else e.g. "at t = 1.234 s the path needs tensions ..."
  double t_s = 0.0;       ///< time of the failing sample, from the path's start [s]
  Eigen::Vector3d p_OM = Eigen::Vector3d::Zero();   ///< position there [m]
  int samples = 0;        ///< samples checked
  bool ok() const { return problem == PathProblem::kNone; }
};

class PathChecker {
 public:
  /// Throws config::ConfigError if planner.check_step_s is not > 0 or if
  /// t_min + margin >= t_max - margin (the tension band is empty).
  explicit PathChecker(const config::LcdrConfig& config);

  /// Checks `path` (a valid trajectory; validate() is the caller's) against the box, `limits`
  /// and the tension band. Never throws.
  PathCheckResult check(const trajectory::PiecewisePolynomial& path, const MotionLimits& limits);

  /// "" if p lies in the box, else e.g. "x in [-0.3, 0.3] m" for the first axis outside.
  std::string boxViolation(const Eigen::Vector3d& p_OM) const;
  /// "x in [-0.3, 0.3] m, y in [...] m, z in [...] m".
  std::string boxDescription() const;

  double tensionLow_n() const { return t_lo_n_; }
  double tensionHigh_n() const { return t_hi_n_; }
  const model::RobotModel& model() const { return model_; }

 private:
  model::RobotModel model_;
  Eigen::Vector3d box_min_m_;
  Eigen::Vector3d box_max_m_;
  double step_s_ = 0.0;
  double t_lo_n_ = 0.0;
  double t_hi_n_ = 0.0;
  tension::TensionSolver solver_;
  tension::CableBounds bounds_;   // the controller's band, the pair cables raised alike
  model::Matrix6Xd W_;        // wrench matrix W (6 x m), scratch
  Eigen::VectorXd tensions_;  // t (m), scratch
  std::vector<double> times_; // sample times, scratch
};

}  // namespace lcdr::planning
