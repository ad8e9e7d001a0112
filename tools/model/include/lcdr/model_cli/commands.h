// The computations behind lcdr-model's subcommands, and their JSON output.
//
// Each subcommand is a function of the immutable RobotModel (and the config limits)
// that returns a result struct, plus a function that renders that result as the JSON
// document the tool prints. main() only parses the command line and calls these, so the
// tests run exactly what the tool runs, without a process.
//
// Errors:
//   ArgumentError (args.h)  a bad argument value (e.g. --tmin >= --tmax): exit code 2;
//   ComputationError        the inputs are well formed but the computation has no
//                           answer (inconsistent FK lengths, a cable of zero length,
//                           a singular wrench matrix): exit code 1, and main() prints
//                           errorJson() on stdout and the message on stderr.
// An infeasible tension distribution is an answer, not an error: status "infeasible",
// exit code 0.
//
// Notation as in lcdr/model/robot_model.h: p_OM is the platform centre in {O} [m].
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/tension/tension_solver.h"

namespace lcdr::model_cli {

/// The inputs are valid but the computation has no answer: lcdr-model exits with code 1.
class ComputationError : public std::runtime_error {
 public:
  /// `code` is a short machine-readable identifier, e.g. "fk_inconsistent".
  ComputationError(std::string code, const std::string& message)
      : std::runtime_error(message), code_(std::move(code)) {}
  const std::string& code() const { return code_; }

 private:
  std::string code_;
};

/// {"error": code, "message": message}.
std::string errorJson(const std::string& code, const std::string& message);

// ---- ik ------------------------------------------------------------------------------

/// Inverse kinematics (Eq. 3-9) at p_OM. Throws ComputationError if a cable has zero
/// length there (its direction E_k is undefined).
model::InverseKinematics computeIk(const model::RobotModel& model, const Eigen::Vector3d& p_OM);

/// {"cable_lengths": [m], "winch_lengths": [m_w], "unit_vectors": [[E_k] x m]} [m, -].
std::string ikJson(const model::InverseKinematics& ik);

// ---- fk ------------------------------------------------------------------------------

/// Default of fk --max-residual: the lengths of one pose, printed by `ik` at full
/// precision, give a residual of ~1e-16 m; lengths rounded to 0.1 mm give ~5e-5 m.
inline constexpr double kDefaultMaxResidualM = 1e-4;

/// Closed-form forward kinematics (Eq. 10-11) from all winch lengths [m]; of the two
/// mirror solutions the one nearer p_near if given, else the lower one. Throws
/// ArgumentError for a wrong count or a length that is not > 0, and ComputationError
/// ("fk_inconsistent") when the three FK spheres do not meet or when the RMS residual
/// over all winches (the redundant lower lengths included) exceeds max_residual_m.
model::ForwardKinematics computeFk(const model::RobotModel& model,
                                   const Eigen::VectorXd& winch_lengths_m,
                                   const Eigen::Vector3d* p_near, double max_residual_m);

/// {"position": [x, y, z], "residual_rms": r} [m].
std::string fkJson(const model::ForwardKinematics& fk);

// ---- tensions ------------------------------------------------------------------------

/// Throws ArgumentError unless 0 <= t_min < t_max (finite; lcdr::tension's contract).
void validateTensionBounds(double t_min_n, double t_max_n);

struct TensionsResult {
  tension::Status status = tension::Status::kInvalidInput;   ///< kOk or kInfeasible
  Eigen::VectorXd tensions_n;         ///< t_k (m), only when kOk
  Eigen::VectorXd winch_tensions_n;   ///< per winch, sum of its cables (m_w), only when kOk
  std::vector<int> at_min;            ///< 1-based cables at t_min, only when kOk
  std::vector<int> at_max;            ///< 1-based cables at t_max, only when kOk
  double t_min_n = 0.0;
  double t_max_n = 0.0;
};

/// Optimal tensions (Eq. 22) at p_OM for the wrench w = requiredWrench(a_OM, f_ext)
/// = [m (a_OM - g) - f_ext ; 0] (Eq. 16, no external moment), bounds [t_min, t_max].
/// Returns kOk or kInfeasible; throws ArgumentError for bad bounds and ComputationError
/// for any other solver status (a singular W, a zero-length cable).
TensionsResult computeTensions(const model::RobotModel& model, const Eigen::Vector3d& p_OM,
                               const Eigen::Vector3d& a_OM, const Eigen::Vector3d& f_ext,
                               double t_min_n, double t_max_n);

/// {"status": "ok"|"infeasible", "tensions": [...]|null, "winch_tensions": [...]|null,
///  "at_min": [...]|null, "at_max": [...]|null, "t_min": N, "t_max": N}.
std::string tensionsJson(const TensionsResult& result);

// ---- workspace -----------------------------------------------------------------------

/// Tension feasibility of one pose for a given wrench, with two margins [N]:
///  - tension_margin: of the optimal (minimum-norm, Eq. 22) tensions t*,
///    min(min_k t*_k - t_min, t_max - max_k t*_k). Because Eq. 22 pulls tensions down
///    to t_min, this is 0 wherever the pretension is needed, i.e. almost everywhere;
///  - capacity_margin: the largest m such that some t with W t = w lies in
///    [t_min + m, t_max - m] (what limits.tension_margin_n asks of the planner). It is
///    >= tension_margin, > 0 inside the feasible region and 0 on its border; found by
///    bisection with the same solver to kCapacityTolN.
struct PointFeasibility {
  bool feasible = false;
  double tension_margin_n = 0.0;    ///< only when feasible
  double capacity_margin_n = 0.0;   ///< only when feasible
};

inline constexpr double kCapacityTolN = 1e-6;

/// Evaluates p_OM for wrench w. The solvers are the caller's (reused across points);
/// `optimal` has bounds [t_min, t_max] and `shifted` any bounds (they are reset here).
PointFeasibility evaluateFeasibility(const model::RobotModel& model, const Eigen::Vector3d& p_OM,
                                     const model::Vector6d& w, double t_min_n, double t_max_n,
                                     tension::TensionSolver& optimal,
                                     tension::TensionSolver& shifted);

struct WorkspaceRequest {
  double z_m = 0.0;        ///< height of the slice; must lie in the workspace box
  double step_m = 0.01;    ///< grid step in x and y
  double t_min_n = 0.0;
  double t_max_n = 0.0;
};

/// Largest grid accepted (a step of ~0.3 mm over the LCDR's 0.6 m box).
inline constexpr long kMaxGridPoints = 4'000'000;

struct GridPoint {
  double x_m = 0.0;
  double y_m = 0.0;
  PointFeasibility f;
};

/// Axis-aligned bounds of a set of points in the slice.
struct Box2 {
  double x_min = 0.0, x_max = 0.0, y_min = 0.0, y_max = 0.0;
};

/// The paper's circle (docs/model.md §7) checked point by point in the slice.
struct CircleCheck {
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
  int samples = 0;            ///< points at beta = 2 pi i / samples
  int feasible_samples = 0;
  double min_capacity_margin_n = 0.0;   ///< over the samples (0 if any is infeasible)
};

struct WorkspaceSlice {
  double z_m = 0.0;
  double step_m = 0.0;
  double t_min_n = 0.0, t_max_n = 0.0;
  int nx = 0, ny = 0;               ///< grid x_i = x_min + i step, i < nx (same for y)
  Box2 grid;                        ///< first and last grid coordinates
  std::vector<GridPoint> points;    ///< nx * ny, x fastest
  int feasible = 0;
  std::optional<Box2> feasible_box;            ///< of the feasible points
  std::optional<double> min_tension_margin_n;  ///< over feasible points
  std::optional<double> min_capacity_margin_n;
  std::optional<double> max_capacity_margin_n;
  Eigen::Vector2d min_capacity_at = Eigen::Vector2d::Zero();   ///< (x, y) of the minimum
  Eigen::Vector2d max_capacity_at = Eigen::Vector2d::Zero();
  std::optional<CircleCheck> circle;   ///< when the slice is within kCircleSliceTolM of it
};

/// The paper's circle is checked when |z - (-0.4)| <= this.
inline constexpr double kCircleSliceTolM = 1e-3;
inline constexpr int kCircleSamples = 360;

/// The tension-feasible region at rest (w = requiredWrench(0)) of the horizontal slice
/// z = request.z_m of the box [limits.workspace_min_m, workspace_max_m], on a grid of
/// step request.step_m. Throws ArgumentError for a z outside the box, a step that is
/// not > 0 or gives more than kMaxGridPoints, or bad tension bounds.
WorkspaceSlice computeWorkspace(const model::RobotModel& model, const config::LimitsConfig& limits,
                                const WorkspaceRequest& request);

/// The JSON summary (no per-point data); "png" is the plot's path when one was written.
std::string workspaceJson(const WorkspaceSlice& slice, const std::string* png_path = nullptr);

}  // namespace lcdr::model_cli
