#include "lcdr/planning/mission.h"

#include <cmath>

#include "format.h"

namespace lcdr::planning {

using detail::num;

const char* toString(MissionKind kind) {
  switch (kind) {
    case MissionKind::kMoveTo: return "MOVE_TO";
    case MissionKind::kCircle: return "CIRCLE";
    case MissionKind::kWaypoints: return "WAYPOINTS";
    case MissionKind::kStop: return "STOP";
  }
  return "unknown";
}

namespace {

// "<name> must be > 0 and finite, got <v>" for a value that may also be 0 (the default).
std::string checkPositiveOrDefault(const char* name, double value) {
  if (std::isfinite(value) && value >= 0.0) return {};
  return std::string(name) + " must be > 0 and finite (or 0 for the default), got " + num(value);
}

std::string checkPoint(const std::string& name, const Eigen::Vector3d& p) {
  if (p.allFinite()) return {};
  return name + " must be finite, got " + detail::vec(p) + " m";
}

}  // namespace

std::string validateParameters(const MissionRequest& r) {
  if (r.request_id <= 0) return "request_id must be > 0, got " + std::to_string(r.request_id);
  std::string error;
  switch (r.kind) {
    case MissionKind::kMoveTo:
      if (!(error = checkPoint("target", r.target_O)).empty()) return error;
      return checkPositiveOrDefault("max_speed", r.max_speed_mps);
    case MissionKind::kCircle:
      if (!(error = checkPoint("center", r.center_O)).empty()) return error;
      if (!std::isfinite(r.radius_m) || r.radius_m < 0.0) {
        return "radius must be > 0 and finite, got " + num(r.radius_m);
      }
      if (!std::isfinite(r.duration_s) || r.duration_s < 0.0) {
        return "duration must be > 0 and finite, got " + num(r.duration_s);
      }
      return checkPositiveOrDefault("max_speed", r.max_speed_mps);
    case MissionKind::kWaypoints:
      if (r.waypoints_O.empty()) return "WAYPOINTS needs at least 1 waypoint, got 0";
      for (std::size_t k = 0; k < r.waypoints_O.size(); ++k) {
        error = checkPoint("waypoint " + std::to_string(k + 1) + " of " +
                               std::to_string(r.waypoints_O.size()),
                           r.waypoints_O[k]);
        if (!error.empty()) return error;
      }
      return checkPositiveOrDefault("max_speed", r.max_speed_mps);
    case MissionKind::kStop:
      return {};
  }
  return "unknown mission kind " + std::to_string(static_cast<int>(r.kind)) +
         " (expected 1 = MOVE_TO, 2 = CIRCLE, 3 = WAYPOINTS or 4 = STOP)";
}

Eigen::Vector3d circleCentreOrDefault(const MissionRequest& r) {
  if (r.center_O.isZero(0.0)) {
    return {kPaperCircleCentreX_m, kPaperCircleCentreY_m, kPaperCircleCentreZ_m};
  }
  return r.center_O;
}

double circleRadiusOrDefault(const MissionRequest& r) {
  return r.radius_m == 0.0 ? kPaperCircleRadius_m : r.radius_m;
}

double circleDurationOrDefault(const MissionRequest& r) {
  return r.duration_s == 0.0 ? kPaperCircleDuration_s : r.duration_s;
}

}  // namespace lcdr::planning
