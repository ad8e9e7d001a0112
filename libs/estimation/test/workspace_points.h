// Random platform positions inside the config's workspace box, for the estimator's tests.
#pragma once

#include <random>

#include <Eigen/Core>

#include "lcdr/config/config.h"

namespace lcdr::estimation::test {

inline Eigen::Vector3d randomWorkspacePoint(const config::LcdrConfig& c, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::Vector3d p;
  for (int d = 0; d < 3; ++d) {
    p[d] = c.limits.workspace_min_m[d] + unit(rng) * (c.limits.workspace_max_m[d] - c.limits.workspace_min_m[d]);
  }
  return p;
}

}  // namespace lcdr::estimation::test
