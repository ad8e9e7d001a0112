#include "lcdr/dds_bridge/logic.h"

#include <cctype>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace lcdr::dds_bridge {
namespace {

std::string num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string vec(const Eigen::Vector3d& v) { return "(" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + ")"; }

// "" if p is inside the configured box, else why not (first axis outside).
std::string checkInBox(const char* what, const Eigen::Vector3d& p, const config::LimitsConfig& limits) {
  static const char* kAxis[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if (p[a] < limits.workspace_min_m[a] || p[a] > limits.workspace_max_m[a]) {
      return std::string(what) + " " + vec(p) + " is outside the workspace box: " + kAxis[a] + " must be in [" +
             num(limits.workspace_min_m[a]) + ", " + num(limits.workspace_max_m[a]) + "] m";
    }
  }
  return {};
}

}  // namespace

std::string validateMission(const MissionCommand& command, const config::LcdrConfig& config) {
  const planning::MissionRequest& r = command.request;
  if (r.request_id <= 0) return "request_id missing: must be > 0, got " + std::to_string(r.request_id);
  if (command.kind < 1 || command.kind > 4) {
    return "unknown kind " + std::to_string(command.kind) + " (known: 1 MOVE_TO, 2 CIRCLE, 3 WAYPOINTS, 4 STOP)";
  }
  if (static_cast<int>(r.kind) != command.kind) return "internal: kind not copied";
  if (command.requester.size() > kMaxTextLength) {
    return "requester longer than " + std::to_string(kMaxTextLength) + " characters";
  }
  if (r.kind == planning::MissionKind::kWaypoints &&
      r.waypoints_O.size() > static_cast<std::size_t>(config.planner.max_waypoints)) {
    return std::to_string(r.waypoints_O.size()) + " waypoints exceed planner.max_waypoints " +
           std::to_string(config.planner.max_waypoints);
  }
  // Finite numbers, radius / duration / max_speed >= 0 (0 = default), at least 1 waypoint.
  if (std::string e = planning::validateParameters(r); !e.empty()) return e;
  const config::LimitsConfig& limits = config.limits;
  if (r.kind != planning::MissionKind::kStop && r.max_speed_mps > limits.max_speed_mps) {
    return "max_speed " + num(r.max_speed_mps) + " m/s exceeds limits.max_speed_mps " + num(limits.max_speed_mps) + " m/s";
  }
  switch (r.kind) {
    case planning::MissionKind::kMoveTo:
      return checkInBox("target", r.target_O, limits);
    case planning::MissionKind::kCircle: {
      const Eigen::Vector3d c = planning::circleCentreOrDefault(r);
      const double radius = planning::circleRadiusOrDefault(r);
      const double duration = planning::circleDurationOrDefault(r);
      if (radius <= 0.0) return "radius must be > 0, got " + num(radius);
      if (duration <= 0.0) return "duration must be > 0, got " + num(duration);
      if (duration > config.planner.max_duration_s) {
        return "duration " + num(duration) + " s exceeds planner.max_duration_s " + num(config.planner.max_duration_s) + " s";
      }
      // The circle lies in z = c_z and spans c +- r in x and y (Eq. 23-26).
      for (const Eigen::Vector3d& p : {Eigen::Vector3d(c + Eigen::Vector3d(radius, 0, 0)),
                                       Eigen::Vector3d(c - Eigen::Vector3d(radius, 0, 0)),
                                       Eigen::Vector3d(c + Eigen::Vector3d(0, radius, 0)),
                                       Eigen::Vector3d(c - Eigen::Vector3d(0, radius, 0))}) {
        if (std::string e = checkInBox("circle point", p, limits); !e.empty()) return e;
      }
      const double mean_speed = 2.0 * M_PI * radius / duration;
      const double speed_limit = r.max_speed_mps > 0.0 ? r.max_speed_mps : limits.max_speed_mps;
      if (mean_speed > speed_limit) {
        return "circle speed 2 pi r / T = " + num(mean_speed) + " m/s exceeds the speed limit " + num(speed_limit) + " m/s";
      }
      return {};
    }
    case planning::MissionKind::kWaypoints: {
      for (std::size_t i = 0; i < r.waypoints_O.size(); ++i) {
        const std::string what = "waypoint " + std::to_string(i + 1);
        if (std::string e = checkInBox(what.c_str(), r.waypoints_O[i], limits); !e.empty()) return e;
      }
      return {};
    }
    case planning::MissionKind::kStop:
      return {};
  }
  return "unknown kind";
}

std::string validateMode(const ModeCommand& command) {
  if (command.request_id <= 0) return "request_id missing: must be > 0, got " + std::to_string(command.request_id);
  if (command.mode < 0 || command.mode > 2) {
    return "unknown mode " + std::to_string(command.mode) + " (known: 0 DISABLED, 1 HOLD, 2 TRACK)";
  }
  if (command.requester.size() > kMaxTextLength) {
    return "requester longer than " + std::to_string(kMaxTextLength) + " characters";
  }
  return {};
}

const char* modeName(int mode) {
  switch (mode) {
    case 0: return "DISABLED";
    case 1: return "HOLD";
    case 2: return "TRACK";
  }
  return "unknown";
}

int parseModeName(const std::string& text) {
  std::string t;
  for (const char c : text) t += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (t == "disable" || t == "disabled") return 0;
  if (t == "hold") return 1;
  if (t == "track") return 2;
  return -1;
}

TokenBucket::TokenBucket(double rate_per_s, int burst)
    : rate_per_us_(rate_per_s * 1e-6), burst_(std::max(1, burst)), tokens_(burst_) {}

bool TokenBucket::take(std::int64_t now_us) {
  if (last_us_ >= 0 && now_us > last_us_) {
    tokens_ = std::min(burst_, tokens_ + static_cast<double>(now_us - last_us_) * rate_per_us_);
  }
  if (last_us_ < 0 || now_us > last_us_) last_us_ = now_us;
  if (tokens_ < 1.0) return false;
  tokens_ -= 1.0;
  return true;
}

Decimator::Decimator(double rate_hz)
    : period_us_(std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(1e6 / rate_hz)))) {}

bool Decimator::due(std::int64_t now_us) {
  if (next_us_ < 0) {
    next_us_ = now_us + period_us_;
    return true;
  }
  if (now_us < next_us_) return false;
  next_us_ += period_us_;
  if (next_us_ <= now_us) next_us_ = now_us + period_us_;   // stalled: restart, no burst
  return true;
}

std::int64_t Decimator::untilDue(std::int64_t now_us) const {
  if (next_us_ < 0) return 0;
  return std::max<std::int64_t>(0, next_us_ - now_us);
}

}  // namespace lcdr::dds_bridge
