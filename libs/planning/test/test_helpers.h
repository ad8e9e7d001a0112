// Helpers shared by the planning tests.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "lcdr/config/config.h"
#include "lcdr/planning/mission.h"
#include "lcdr/trajectory/sample.h"

namespace lcdr::planning::test {

inline bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

inline config::LcdrConfig defaultConfig() { return config::loadConfig(LCDR_DEFAULT_CONFIG); }

/// P_m = (0, 0, -0.4) m: the paper's start point, where the sim starts.
inline Eigen::Vector3d home() { return {0.0, 0.0, -0.4}; }

inline MissionRequest moveTo(std::int64_t id, const Eigen::Vector3d& target, double max_speed = 0.0) {
  MissionRequest r;
  r.request_id = id;
  r.kind = MissionKind::kMoveTo;
  r.target_O = target;
  r.max_speed_mps = max_speed;
  return r;
}

inline MissionRequest circle(std::int64_t id, const Eigen::Vector3d& centre = Eigen::Vector3d::Zero(),
                             double radius = 0.0, double duration = 0.0) {
  MissionRequest r;
  r.request_id = id;
  r.kind = MissionKind::kCircle;
  r.center_O = centre;
  r.radius_m = radius;
  r.duration_s = duration;
  return r;
}

inline MissionRequest stop(std::int64_t id) {
  MissionRequest r;
  r.request_id = id;
  r.kind = MissionKind::kStop;
  return r;
}

/// The platform at rest at p (Sample{p, {}, {}} would leave v and a uninitialised: Eigen's
/// value-initialisation does not zero).
inline trajectory::Sample atRest(const Eigen::Vector3d& p) {
  trajectory::Sample s;
  s.p_OM = p;
  return s;
}

/// Largest component-wise difference of p, v, a of two samples.
inline double maxDiff(const trajectory::Sample& a, const trajectory::Sample& b) {
  return std::max({(a.p_OM - b.p_OM).cwiseAbs().maxCoeff(), (a.v_OM - b.v_OM).cwiseAbs().maxCoeff(),
                   (a.a_OM - b.a_OM).cwiseAbs().maxCoeff()});
}

}  // namespace lcdr::planning::test
