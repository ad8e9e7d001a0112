#include "lcdr/model_cli/commands.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lcdr/model_cli/args.h"
#include "lcdr/model_cli/json_writer.h"
#include "lcdr/trajectory/circle.h"

namespace lcdr::model_cli {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Numbers in messages: the shortest text that reads back as the value.
std::string num(double v) { return shortestNumber(v); }

std::string vec3(const Eigen::Vector3d& v) {
  return "(" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + ")";
}

// 1-based indices of the bits set in `mask` among the first m.
std::vector<int> cablesInMask(std::uint32_t mask, int m) {
  std::vector<int> cables;
  for (int k = 0; k < m; ++k) {
    if ((mask >> k) & 1u) cables.push_back(k + 1);
  }
  return cables;
}

double smallestMargin(const Eigen::VectorXd& t, double t_min_n, double t_max_n) {
  return std::min(t.minCoeff() - t_min_n, t_max_n - t.maxCoeff());
}

}  // namespace

std::string errorJson(const std::string& code, const std::string& message) {
  JsonWriter j;
  j.beginObject().key("error").value(code).key("message").value(message).endObject();
  return j.str();
}

// ---- ik ------------------------------------------------------------------------------

model::InverseKinematics computeIk(const model::RobotModel& model, const Eigen::Vector3d& p_OM) {
  model::InverseKinematics ik = model.inverseKinematics(p_OM);
  for (Eigen::Index k = 0; k < ik.cable_lengths_m.size(); ++k) {
    if (!(ik.cable_lengths_m[k] > 0.0) || !std::isfinite(ik.cable_lengths_m[k]) ||
        !ik.unit_vectors.col(k).allFinite()) {
      throw ComputationError("ik_degenerate",
                             "cable " + std::to_string(k + 1) + " has length " +
                                 num(ik.cable_lengths_m[k]) + " m at p_OM = " + vec3(p_OM) +
                                 ": its direction is undefined");
    }
  }
  return ik;
}

std::string ikJson(const model::InverseKinematics& ik) {
  JsonWriter j;
  j.beginObject();
  j.key("cable_lengths").value(ik.cable_lengths_m);
  j.key("winch_lengths").value(ik.winch_lengths_m);
  j.key("unit_vectors").beginArray();
  for (Eigen::Index k = 0; k < ik.unit_vectors.cols(); ++k) {
    j.value(Eigen::VectorXd(ik.unit_vectors.col(k)));
  }
  j.endArray();
  j.endObject();
  return j.str();
}

// ---- fk ------------------------------------------------------------------------------

model::ForwardKinematics computeFk(const model::RobotModel& model,
                                   const Eigen::VectorXd& winch_lengths_m,
                                   const Eigen::Vector3d* p_near, double max_residual_m) {
  if (winch_lengths_m.size() != model.numWinches()) {
    throw ArgumentError("--winch-lengths: expected " + std::to_string(model.numWinches()) +
                        " lengths, got " + std::to_string(winch_lengths_m.size()));
  }
  for (Eigen::Index w = 0; w < winch_lengths_m.size(); ++w) {
    if (!(winch_lengths_m[w] > 0.0) || !std::isfinite(winch_lengths_m[w])) {
      throw ArgumentError("--winch-lengths: length " + std::to_string(w + 1) +
                          " must be finite and > 0 m, got " + num(winch_lengths_m[w]));
    }
  }
  if (!(max_residual_m >= 0.0) || !std::isfinite(max_residual_m)) {
    throw ArgumentError("--max-residual must be finite and >= 0 m, got " + num(max_residual_m));
  }

  const model::ForwardKinematics fk = model.forwardKinematics(winch_lengths_m, p_near);
  switch (fk.status) {
    case model::FkStatus::kOk: break;
    case model::FkStatus::kInconsistent:
      throw ComputationError(
          "fk_inconsistent",
          "inconsistent winch lengths: the spheres of the three FK winches do not meet "
          "(they miss by " + num(fk.inconsistency_m2) + " m^2); no platform position has these lengths");
    case model::FkStatus::kDegenerate:
      throw ComputationError("fk_degenerate", "the FK sphere centres of this config are collinear");
    case model::FkStatus::kInvalidInput:
      throw ComputationError("fk_invalid_input", "forward kinematics rejected its input");
  }
  if (!(fk.residual_rms_m <= max_residual_m)) {
    throw ComputationError(
        "fk_inconsistent",
        "inconsistent winch lengths: the closed-form solution p_OM = " + vec3(fk.p_OM) +
            " leaves an RMS winch-length residual of " + num(fk.residual_rms_m) +
            " m > --max-residual " + num(max_residual_m) +
            " m (the redundant winches disagree with the FK winches" +
            std::string(p_near != nullptr ? ", or --near picked the wrong mirror solution)" : ")"));
  }
  return fk;
}

std::string fkJson(const model::ForwardKinematics& fk) {
  JsonWriter j;
  j.beginObject();
  j.key("position").value(Eigen::VectorXd(fk.p_OM));
  j.key("residual_rms").value(fk.residual_rms_m);
  j.endObject();
  return j.str();
}

// ---- tensions ------------------------------------------------------------------------

void validateTensionBounds(double t_min_n, double t_max_n) {
  if (!std::isfinite(t_min_n) || t_min_n < 0.0) {
    throw ArgumentError("--tmin must be finite and >= 0 N, got " + num(t_min_n));
  }
  if (!std::isfinite(t_max_n) || !(t_max_n > t_min_n)) {
    throw ArgumentError("--tmax must be finite and > --tmin (" + num(t_min_n) + " N), got " +
                        num(t_max_n));
  }
}

TensionsResult computeTensions(const model::RobotModel& model, const Eigen::Vector3d& p_OM,
                               const Eigen::Vector3d& a_OM, const Eigen::Vector3d& f_ext,
                               double t_min_n, double t_max_n) {
  validateTensionBounds(t_min_n, t_max_n);
  computeIk(model, p_OM);   // throws for a zero-length cable, whose direction is undefined

  const model::Matrix6Xd W = model.wrenchMatrix(p_OM);
  const model::Vector6d w = model.requiredWrench(a_OM, f_ext);   // Eq. 16
  tension::TensionSolver solver(model.numCables(), t_min_n, t_max_n);
  Eigen::VectorXd t;
  const tension::Result r = solver.solve(W, w, t);   // Eq. 22

  TensionsResult out;
  out.status = r.status;
  out.t_min_n = t_min_n;
  out.t_max_n = t_max_n;
  if (r.status == tension::Status::kInfeasible) return out;
  if (r.status != tension::Status::kOk) {
    throw ComputationError(std::string("tensions_") + tension::toString(r.status),
                           std::string("the tension solver failed at p_OM = ") + vec3(p_OM) +
                               ": " + tension::toString(r.status));
  }
  out.tensions_n = t;
  model.winchTensions(t, out.winch_tensions_n);
  out.at_min = cablesInMask(r.at_min_mask, model.numCables());
  out.at_max = cablesInMask(r.at_max_mask, model.numCables());
  return out;
}

std::string tensionsJson(const TensionsResult& result) {
  const bool ok = result.status == tension::Status::kOk;
  JsonWriter j;
  j.beginObject();
  j.key("status").value(ok ? "ok" : "infeasible");
  j.key("tensions");
  ok ? j.value(result.tensions_n) : j.null();
  j.key("winch_tensions");
  ok ? j.value(result.winch_tensions_n) : j.null();
  j.key("at_min");
  ok ? j.value(result.at_min) : j.null();
  j.key("at_max");
  ok ? j.value(result.at_max) : j.null();
  j.key("t_min").value(result.t_min_n);
  j.key("t_max").value(result.t_max_n);
  j.endObject();
  return j.str();
}

// ---- workspace -----------------------------------------------------------------------

PointFeasibility evaluateFeasibility(const model::RobotModel& model, const Eigen::Vector3d& p_OM,
                                     const model::Vector6d& w, double t_min_n, double t_max_n,
                                     tension::TensionSolver& optimal,
                                     tension::TensionSolver& shifted) {
  PointFeasibility f;
  const model::Matrix6Xd W = model.wrenchMatrix(p_OM);
  Eigen::VectorXd t;
  const tension::Result r = optimal.solve(W, w, t);
  if (r.status == tension::Status::kInfeasible) return f;
  if (r.status != tension::Status::kOk) {
    throw ComputationError(std::string("tensions_") + tension::toString(r.status),
                           std::string("the tension solver failed at p_OM = ") + vec3(p_OM) +
                               ": " + tension::toString(r.status));
  }
  f.feasible = true;
  f.tension_margin_n = std::max(0.0, smallestMargin(t, t_min_n, t_max_n));

  // Capacity margin: bisection on m for "some t in [t_min + m, t_max - m] has W t = w".
  // m = tension_margin is feasible (t itself); m = (t_max - t_min) / 2 is not (the bounds
  // close up: all tensions equal, which balances no wrench of a generic W).
  const int m = model.numCables();
  double lo = f.tension_margin_n;
  double hi = 0.5 * (t_max_n - t_min_n);
  Eigen::VectorXd t_shifted;
  while (hi - lo > kCapacityTolN) {
    const double mid = 0.5 * (lo + hi);
    shifted.setBounds(Eigen::VectorXd::Constant(m, t_min_n + mid),
                      Eigen::VectorXd::Constant(m, t_max_n - mid));
    (shifted.solve(W, w, t_shifted).ok() ? lo : hi) = mid;
  }
  f.capacity_margin_n = lo;
  return f;
}

WorkspaceSlice computeWorkspace(const model::RobotModel& model, const config::LimitsConfig& limits,
                                const WorkspaceRequest& request) {
  validateTensionBounds(request.t_min_n, request.t_max_n);
  const Eigen::Vector3d& lo = limits.workspace_min_m;
  const Eigen::Vector3d& hi = limits.workspace_max_m;
  if (!std::isfinite(request.z_m) || request.z_m < lo.z() || request.z_m > hi.z()) {
    throw ArgumentError("--z must lie in the workspace box, " + num(lo.z()) + " <= z <= " +
                        num(hi.z()) + " m (limits.workspace_min_m/max_m), got " + num(request.z_m));
  }
  if (!std::isfinite(request.step_m) || !(request.step_m > 0.0)) {
    throw ArgumentError("--step must be finite and > 0 m, got " + num(request.step_m));
  }
  // A grid coordinate within 1e-9 steps of the box's far edge counts as on it (so that a
  // step of 0.01 m over 0.6 m gives 61 points, not 60, despite rounding of 0.6 / 0.01).
  constexpr double kEdgeTolSteps = 1e-9;
  const double steps_x = (hi.x() - lo.x()) / request.step_m;
  const double steps_y = (hi.y() - lo.y()) / request.step_m;
  if (!((steps_x + 1.0) * (steps_y + 1.0) <= static_cast<double>(kMaxGridPoints))) {
    throw ArgumentError("--step " + num(request.step_m) + " m gives more than " +
                        std::to_string(kMaxGridPoints) + " grid points; use a larger step");
  }

  WorkspaceSlice s;
  s.z_m = request.z_m;
  s.step_m = request.step_m;
  s.t_min_n = request.t_min_n;
  s.t_max_n = request.t_max_n;
  s.nx = static_cast<int>(std::floor(steps_x + kEdgeTolSteps)) + 1;
  s.ny = static_cast<int>(std::floor(steps_y + kEdgeTolSteps)) + 1;
  s.grid = Box2{lo.x(), lo.x() + (s.nx - 1) * s.step_m, lo.y(), lo.y() + (s.ny - 1) * s.step_m};

  const model::Vector6d w = model.requiredWrench(Eigen::Vector3d::Zero());   // at rest
  tension::TensionSolver optimal(model.numCables(), s.t_min_n, s.t_max_n);
  tension::TensionSolver shifted(model.numCables(), s.t_min_n, s.t_max_n);

  s.points.reserve(static_cast<std::size_t>(s.nx) * static_cast<std::size_t>(s.ny));
  Box2 box{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
           std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (int iy = 0; iy < s.ny; ++iy) {
    for (int ix = 0; ix < s.nx; ++ix) {
      GridPoint g;
      g.x_m = lo.x() + ix * s.step_m;
      g.y_m = lo.y() + iy * s.step_m;
      g.f = evaluateFeasibility(model, Eigen::Vector3d(g.x_m, g.y_m, s.z_m), w, s.t_min_n,
                                s.t_max_n, optimal, shifted);
      if (g.f.feasible) {
        ++s.feasible;
        box = Box2{std::min(box.x_min, g.x_m), std::max(box.x_max, g.x_m),
                   std::min(box.y_min, g.y_m), std::max(box.y_max, g.y_m)};
        if (!s.min_tension_margin_n || g.f.tension_margin_n < *s.min_tension_margin_n) {
          s.min_tension_margin_n = g.f.tension_margin_n;
        }
        if (!s.min_capacity_margin_n || g.f.capacity_margin_n < *s.min_capacity_margin_n) {
          s.min_capacity_margin_n = g.f.capacity_margin_n;
          s.min_capacity_at = Eigen::Vector2d(g.x_m, g.y_m);
        }
        if (!s.max_capacity_margin_n || g.f.capacity_margin_n > *s.max_capacity_margin_n) {
          s.max_capacity_margin_n = g.f.capacity_margin_n;
          s.max_capacity_at = Eigen::Vector2d(g.x_m, g.y_m);
        }
      }
      s.points.push_back(g);
    }
  }
  if (s.feasible > 0) s.feasible_box = box;

  const trajectory::CircleTrajectory circle = trajectory::paperCircle();
  if (std::abs(s.z_m - circle.centre_O().z()) <= kCircleSliceTolM) {
    CircleCheck c;
    c.centre_m = circle.centre_O();
    c.radius_m = circle.radius_m();
    c.samples = kCircleSamples;
    c.min_capacity_margin_n = std::numeric_limits<double>::infinity();
    for (int i = 0; i < c.samples; ++i) {
      const double beta = 2.0 * kPi * i / c.samples;
      const Eigen::Vector3d p(c.centre_m.x() + c.radius_m * std::cos(beta),
                              c.centre_m.y() + c.radius_m * std::sin(beta), s.z_m);
      const PointFeasibility f =
          evaluateFeasibility(model, p, w, s.t_min_n, s.t_max_n, optimal, shifted);
      if (f.feasible) ++c.feasible_samples;
      c.min_capacity_margin_n = std::min(c.min_capacity_margin_n, f.feasible ? f.capacity_margin_n : 0.0);
    }
    s.circle = c;
  }
  return s;
}

std::string workspaceJson(const WorkspaceSlice& s, const std::string* png_path) {
  const int points = static_cast<int>(s.points.size());
  JsonWriter j;
  j.beginObject();
  j.key("z").value(s.z_m);
  j.key("grid").beginObject();
  j.key("x").beginArray().value(s.grid.x_min).value(s.grid.x_max).endArray();
  j.key("y").beginArray().value(s.grid.y_min).value(s.grid.y_max).endArray();
  j.key("step").value(s.step_m);
  j.key("nx").value(s.nx);
  j.key("ny").value(s.ny);
  j.endObject();
  j.key("t_min").value(s.t_min_n);
  j.key("t_max").value(s.t_max_n);
  j.key("points").value(points);
  j.key("feasible").value(s.feasible);
  j.key("feasible_fraction").value(points > 0 ? static_cast<double>(s.feasible) / points : 0.0);
  j.key("feasible_box");
  if (s.feasible_box) {
    j.beginObject();
    j.key("x").beginArray().value(s.feasible_box->x_min).value(s.feasible_box->x_max).endArray();
    j.key("y").beginArray().value(s.feasible_box->y_min).value(s.feasible_box->y_max).endArray();
    j.endObject();
  } else {
    j.null();
  }
  j.key("min_tension_margin");
  s.min_tension_margin_n ? j.value(*s.min_tension_margin_n) : j.null();
  j.key("capacity_margin");
  if (s.min_capacity_margin_n) {
    j.beginObject();
    j.key("min").value(*s.min_capacity_margin_n);
    j.key("min_at").value(Eigen::VectorXd(s.min_capacity_at));
    j.key("max").value(*s.max_capacity_margin_n);
    j.key("max_at").value(Eigen::VectorXd(s.max_capacity_at));
    j.endObject();
  } else {
    j.null();
  }
  if (s.circle) {
    j.key("circle").beginObject();
    j.key("centre").value(Eigen::VectorXd(s.circle->centre_m));
    j.key("radius").value(s.circle->radius_m);
    j.key("samples").value(s.circle->samples);
    j.key("feasible_samples").value(s.circle->feasible_samples);
    j.key("min_capacity_margin").value(s.circle->min_capacity_margin_n);
    j.endObject();
  }
  if (png_path != nullptr) j.key("png").value(*png_path);
  j.endObject();
  return j.str();
}

}  // namespace lcdr::model_cli
