// A mission for the planner as plain C++: the content of a MISSION_REQUEST message
// (lcmtypes/mission_request_t.lcm) without LCM, and the checks that need no configuration.
//
// Notation as in lcdr/model/robot_model.h: positions are of the platform centre M, measured
// from O and expressed in {O} (origin at the centre of the top plate, z up) [m].
//
// Defaults (a zero means "the default", as the message's "send zeros" convention suggests):
//   CIRCLE   radius_m = 0 -> 0.1 m, duration_s = 0 -> 5 s, center_O = (0, 0, 0) -> (-0.1, 0, -0.4) m:
//            the paper's circle (docs/model.md §7). O lies on the top plate, far outside the
//            workspace, so (0, 0, 0) can never be a real centre; with all three left at zero the
//            request is exactly the paper's experiment.
//   all      max_speed_mps = 0 -> limits.max_speed_mps of the config.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace lcdr::planning {

/// The mission kinds; the values are those of mission_request_t::KIND_*.
enum class MissionKind : std::int8_t { kMoveTo = 1, kCircle = 2, kWaypoints = 3, kStop = 4 };

/// "MOVE_TO", "CIRCLE", "WAYPOINTS", "STOP", or "unknown".
const char* toString(MissionKind kind);

/// The paper's circle (docs/model.md §7), used for the CIRCLE parameters left at 0.
inline constexpr double kPaperCircleCentreX_m = -0.1;
inline constexpr double kPaperCircleCentreY_m = 0.0;
inline constexpr double kPaperCircleCentreZ_m = -0.4;
inline constexpr double kPaperCircleRadius_m = 0.1;
inline constexpr double kPaperCircleDuration_s = 5.0;

struct MissionRequest {
  std::int64_t request_id = 0;   ///< > 0, chosen by the requester; echoed in PLANNER_STATUS
  MissionKind kind = MissionKind::kStop;
  Eigen::Vector3d target_O = Eigen::Vector3d::Zero();   ///< MOVE_TO: goal p_OM [m]
  Eigen::Vector3d center_O = Eigen::Vector3d::Zero();   ///< CIRCLE: centre C [m]; (0, 0, 0) = the paper's
  double radius_m = 0.0;     ///< CIRCLE: radius [m], > 0; 0 = the paper's 0.1 m
  double duration_s = 0.0;   ///< CIRCLE: time for the full turn [s], > 0; 0 = the paper's 5 s
  std::vector<Eigen::Vector3d> waypoints_O;   ///< WAYPOINTS: positions in order [m], at least 1
  double max_speed_mps = 0.0;   ///< speed limit along the path [m/s]; 0 = limits.max_speed_mps
};

/// The checks of a request that need no configuration: request_id > 0, a known kind, and, for
/// the fields the kind uses, finite numbers, radius_m, duration_s and max_speed_mps >= 0 (0 =
/// the default) and at least one waypoint. Fields the kind does not use are ignored, as the
/// message contract says. Returns "" if usable, else a reason a person understands, e.g.
/// "radius must be > 0 and finite, got nan" or "request_id must be > 0, got 0".
std::string validateParameters(const MissionRequest& request);

/// CIRCLE parameters with the defaults applied (see the file comment). No checks.
Eigen::Vector3d circleCentreOrDefault(const MissionRequest& request);
double circleRadiusOrDefault(const MissionRequest& request);
double circleDurationOrDefault(const MissionRequest& request);

}  // namespace lcdr::planning
