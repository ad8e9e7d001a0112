// Independent exact reference for Eq. 22, for tests only: enumerates which cables sit
// at a bound, in tension space, and checks the KKT conditions of each candidate.
// Deliberately shares nothing with the production solver (no null-space coordinates,
// no active-set iteration): just a brute-force search over active sets.
#pragma once

#include <Eigen/Core>

namespace lcdr::tension::testing {

struct ReferenceResult {
  bool feasible = false;
  Eigen::VectorXd t;   ///< the optimum when feasible
  int candidates = 0;  ///< active sets examined
};

/// minimise sum t^2 s.t. W t = w, lo <= t <= hi, by enumerating every assignment of
/// up to m - 6 cables to their lower or upper bound. `tol` [N] is the tolerance of the
/// primal and dual feasibility checks.
ReferenceResult referenceSolve(const Eigen::MatrixXd& W, const Eigen::VectorXd& w,
                               const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                               double tol = 1e-7);

}  // namespace lcdr::tension::testing
