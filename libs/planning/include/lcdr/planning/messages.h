// Conversions between the planner's C++ types and its LCM messages, with the validation every
// input crossing a process boundary gets (docs/architecture.md: non-finite numbers, wrong sizes,
// unknown enums, out-of-range values -> rejected with a reason).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "lcdr/contract/messages.h"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/planning/mission.h"
#include "lcdr/planning/planner.h"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/trajectory/piecewise_polynomial.h"
#include "lcdr/trajectory_t.hpp"

namespace lcdr::planning {

/// MISSION_REQUEST -> MissionRequest. Checks a known kind, num_waypoints equal to the rows of
/// waypoints_m, each row of 3 values (for WAYPOINTS; the field is ignored for the other kinds),
/// then validateParameters(). Returns "" if usable, else the reason; out.request_id is always
/// set (the answer echoes it).
std::string fromMessage(const mission_request_t& msg, MissionRequest& out);

/// MissionRequest -> MISSION_REQUEST (utime and seq 0; waypoints only for WAYPOINTS, zeros in
/// the fields the kind does not use). The inverse of fromMessage for a valid request.
mission_request_t toMessage(const MissionRequest& request);

/// What the planner uses of a POSE_ESTIMATE.
struct PoseInput {
  std::int64_t sensor_utime = 0;   ///< [us] the sensor clock
  Eigen::Vector3d p_OM = Eigen::Vector3d::Zero();
  bool position_valid = false;     ///< false for health LOST
};

/// Validates a POSE_ESTIMATE (contract::validatePoseEstimate) and takes what the planner uses.
/// Returns "" or the reason.
std::string fromMessage(const pose_estimate_t& msg, const contract::Bounds& bounds, PoseInput& out);

/// An active trajectory as a TRAJECTORY message (utime = the publisher's clock). The caller
/// guarantees numSegments() <= kMaxMessageSegments (the planner refuses longer ones).
trajectory_t toMessage(const ActiveTrajectory& active, std::int64_t utime);

}  // namespace lcdr::planning
