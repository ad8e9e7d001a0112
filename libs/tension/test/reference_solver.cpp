#include "reference_solver.h"

#include <functional>
#include <vector>

#include <Eigen/Cholesky>

namespace lcdr::tension::testing {
namespace {

// Tries one candidate: cables in `fixed` held at lo (state 1) or hi (state 2), the rest
// free. The free tensions are the minimum-norm solution of W_F t_F = w - W_S t_S;
// with nu = 2 (W_F W_F^T)^-1 rhs the stationarity 2 t_F = W_F^T nu holds, and the bound
// multipliers are mu_lo = 2 lo - (W^T nu)_k, mu_hi = (W^T nu)_k - 2 hi, which must be >= 0.
bool tryCandidate(const Eigen::MatrixXd& W, const Eigen::VectorXd& w, const Eigen::VectorXd& lo,
                  const Eigen::VectorXd& hi, const std::vector<int>& state, double tol,
                  Eigen::VectorXd& t_out) {
  const int m = static_cast<int>(W.cols());
  std::vector<int> free_idx;
  Eigen::VectorXd rhs = w;
  Eigen::VectorXd t = Eigen::VectorXd::Zero(m);
  for (int k = 0; k < m; ++k) {
    if (state[k] == 0) {
      free_idx.push_back(k);
    } else {
      t[k] = (state[k] == 1) ? lo[k] : hi[k];
      rhs -= W.col(k) * t[k];
    }
  }
  Eigen::MatrixXd WF(6, free_idx.size());
  for (std::size_t i = 0; i < free_idx.size(); ++i) WF.col(static_cast<Eigen::Index>(i)) = W.col(free_idx[i]);
  const Eigen::Matrix<double, 6, 6> G = WF * WF.transpose();
  // W_F must have full row rank for this candidate to define a point: a Cholesky
  // factor with a pivot above 1e-5 (G's entries are O(1)).
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(G);
  if (llt.info() != Eigen::Success) return false;
  if (!(llt.matrixL().toDenseMatrix().diagonal().minCoeff() > 1e-5)) return false;
  const Eigen::Matrix<double, 6, 1> y = llt.solve(Eigen::Matrix<double, 6, 1>(rhs));
  const Eigen::VectorXd tF = WF.transpose() * y;
  for (std::size_t i = 0; i < free_idx.size(); ++i) {
    const int k = free_idx[i];
    t[k] = tF[static_cast<Eigen::Index>(i)];
    if (t[k] < lo[k] - tol || t[k] > hi[k] + tol) return false;   // primal infeasible
  }
  const Eigen::VectorXd Wt_nu = W.transpose() * (2.0 * y);
  for (int k = 0; k < m; ++k) {
    if (state[k] == 1 && 2.0 * lo[k] - Wt_nu[k] < -tol) return false;   // dual infeasible
    if (state[k] == 2 && Wt_nu[k] - 2.0 * hi[k] < -tol) return false;
  }
  t_out = t;
  return true;
}

}  // namespace

ReferenceResult referenceSolve(const Eigen::MatrixXd& W, const Eigen::VectorXd& w,
                               const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, double tol) {
  ReferenceResult result;
  const int m = static_cast<int>(W.cols());
  const int max_fixed = m - 6;
  // Enumerate subsets of size 0..max_fixed, and for each a lo/hi assignment.
  std::vector<int> chosen;
  std::vector<int> state(m, 0);
  bool found = false;
  // Recursive enumeration with an explicit lambda.
  std::function<void(int, int)> rec = [&](int start, int remaining) {
    if (found) return;
    // Evaluate the current subset (every subset is visited exactly once).
    ++result.candidates;
    Eigen::VectorXd t;
    if (tryCandidate(W, w, lo, hi, state, tol, t)) {
      found = true;
      result.feasible = true;
      result.t = t;
      return;
    }
    if (remaining == 0) return;
    for (int k = start; k < m && !found; ++k) {
      for (int s = 1; s <= 2 && !found; ++s) {
        state[k] = s;
        rec(k + 1, remaining - 1);
        state[k] = 0;
      }
    }
  };
  rec(0, max_fixed);
  return result;
}

}  // namespace lcdr::tension::testing
