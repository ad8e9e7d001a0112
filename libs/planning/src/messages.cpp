#include "lcdr/planning/messages.h"

#include <cmath>

namespace lcdr::planning {

namespace {

Eigen::Vector3d vector3(const double (&a)[3]) { return {a[0], a[1], a[2]}; }

void copy3(const Eigen::Vector3d& v, double (&a)[3]) {
  for (int j = 0; j < 3; ++j) a[j] = v[j];
}

}  // namespace

std::string fromMessage(const mission_request_t& msg, MissionRequest& out) {
  out = MissionRequest{};
  out.request_id = msg.request_id;
  if (msg.kind < mission_request_t::KIND_MOVE_TO || msg.kind > mission_request_t::KIND_STOP) {
    return "unknown mission kind " + std::to_string(static_cast<int>(msg.kind)) +
           " (expected 1 = MOVE_TO, 2 = CIRCLE, 3 = WAYPOINTS or 4 = STOP)";
  }
  out.kind = static_cast<MissionKind>(msg.kind);
  out.target_O = vector3(msg.target_m);
  out.center_O = vector3(msg.center_m);
  out.radius_m = msg.radius_m;
  out.duration_s = msg.duration_s;
  out.max_speed_mps = msg.max_speed_mps;
  if (out.kind == MissionKind::kWaypoints) {
    if (msg.num_waypoints < 0 || static_cast<std::size_t>(msg.num_waypoints) != msg.waypoints_m.size()) {
      return "num_waypoints = " + std::to_string(msg.num_waypoints) + " does not match the " +
             std::to_string(msg.waypoints_m.size()) + " rows of waypoints_m";
    }
    out.waypoints_O.reserve(msg.waypoints_m.size());
    for (std::size_t k = 0; k < msg.waypoints_m.size(); ++k) {
      const std::vector<double>& row = msg.waypoints_m[k];
      if (row.size() != 3) {
        return "waypoint " + std::to_string(k + 1) + " has " + std::to_string(row.size()) +
               " values, expected 3 (x, y, z)";
      }
      out.waypoints_O.emplace_back(row[0], row[1], row[2]);
    }
  }
  return validateParameters(out);
}

mission_request_t toMessage(const MissionRequest& r) {
  mission_request_t msg{};
  msg.request_id = r.request_id;
  msg.kind = static_cast<std::int8_t>(r.kind);
  msg.max_speed_mps = r.kind == MissionKind::kStop ? 0.0 : r.max_speed_mps;
  if (r.kind == MissionKind::kMoveTo) copy3(r.target_O, msg.target_m);
  if (r.kind == MissionKind::kCircle) {
    copy3(r.center_O, msg.center_m);
    msg.radius_m = r.radius_m;
    msg.duration_s = r.duration_s;
  }
  msg.num_waypoints = 0;
  if (r.kind == MissionKind::kWaypoints) {
    msg.num_waypoints = static_cast<std::int16_t>(r.waypoints_O.size());
    for (const Eigen::Vector3d& w : r.waypoints_O) msg.waypoints_m.push_back({w.x(), w.y(), w.z()});
  }
  return msg;
}

std::string fromMessage(const pose_estimate_t& msg, const contract::Bounds& bounds, PoseInput& out) {
  const std::string why = contract::validatePoseEstimate(msg, bounds);
  if (!why.empty()) return why;
  out.sensor_utime = msg.sensor_utime;
  out.p_OM = vector3(msg.position_m);
  out.position_valid = msg.health != pose_estimate_t::HEALTH_LOST;
  return {};
}

trajectory_t toMessage(const ActiveTrajectory& a, std::int64_t utime) {
  return contract::trajectoryToMessage(a.path, a.trajectory_id, a.start_utime, utime);
}

}  // namespace lcdr::planning
