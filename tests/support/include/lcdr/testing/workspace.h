// Random platform positions in the config's workspace box, for the tests that sample the
// workspace (model, tension, estimator, tools). Header only.
#pragma once

#include <random>

#include <Eigen/Core>

#include "lcdr/config/config.h"

namespace lcdr::testing {

/// A point drawn uniformly from the workspace box (limits.workspace_*_m), grown by `grow` [m]
/// on every side (negative: shrunk).
inline Eigen::Vector3d randomWorkspacePoint(const config::LcdrConfig& c, std::mt19937_64& rng, double grow = 0.0) {
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    std::uniform_real_distribution<double> d(c.limits.workspace_min_m[i] - grow, c.limits.workspace_max_m[i] + grow);
    p[i] = d(rng);
  }
  return p;
}

}  // namespace lcdr::testing
