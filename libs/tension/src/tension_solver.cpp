#include "lcdr/tension/tension_solver.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

namespace lcdr::tension {
namespace {

// Tolerances. Tensions are O(10..1000) N, W has unit force columns and moment
// columns of O(0.1) m, so rounding in t0 and N q is ~1e-13 N.
constexpr double kFeasibleTol = 1e-9;      // N: a bound violated by less is satisfied
constexpr double kRankTol = 1e-10;         // |R_jj| below this (W is O(1)): rank < 6
constexpr double kDependentTol = 1e-20;    // |z|^2 / |n_p|^2 below this: dependent normals
constexpr double kZeroNormalTol = 1e-24;   // |n_p|^2: cable tension fixed by W alone
constexpr double kResidualTol = 1e-7;      // relative |W t - w| accepted after the solve
constexpr double kPivotTol = 1e-8;         // vertex path: |U_ii| relative to the largest
constexpr int kMaxIterations = 200;        // active-set changes; ~3..10 in practice

}  // namespace

const char* toString(Status status) {
  switch (status) {
    case Status::kOk: return "ok";
    case Status::kInfeasible: return "infeasible";
    case Status::kSingular: return "singular";
    case Status::kInvalidInput: return "invalid_input";
    case Status::kNumericalFailure: return "numerical_failure";
  }
  return "unknown";
}

TensionSolver::TensionSolver(int num_cables, double t_min_n, double t_max_n) : m_(num_cables) {
  if (num_cables <= 6 || num_cables > kMaxCables) {
    throw std::invalid_argument("TensionSolver: num_cables must be in 7.." +
                                std::to_string(kMaxCables) + ", got " +
                                std::to_string(num_cables));
  }
  if (!std::isfinite(t_min_n) || !std::isfinite(t_max_n) || t_min_n < 0.0 || !(t_max_n > t_min_n)) {
    throw std::invalid_argument("TensionSolver: need finite 0 <= t_min < t_max, got t_min = " +
                                std::to_string(t_min_n) + ", t_max = " + std::to_string(t_max_n));
  }
  n_ = m_ - 6;
  for (int k = 0; k < m_; ++k) {
    lo_[k] = t_min_n;
    hi_[k] = t_max_n;
  }
}

void TensionSolver::setBounds(const Eigen::VectorXd& lo_n, const Eigen::VectorXd& hi_n) {
  if (lo_n.size() != m_ || hi_n.size() != m_) {
    throw std::invalid_argument("TensionSolver::setBounds: need " + std::to_string(m_) + " bounds");
  }
  for (int k = 0; k < m_; ++k) {
    if (!std::isfinite(lo_n[k]) || !std::isfinite(hi_n[k]) || !(hi_n[k] > lo_n[k])) {
      throw std::invalid_argument("TensionSolver::setBounds: cable " + std::to_string(k) +
                                  " needs finite lo < hi");
    }
  }
  for (int k = 0; k < m_; ++k) {
    lo_[k] = lo_n[k];
    hi_[k] = hi_n[k];
  }
  // The warm start stays: it is only a starting point, checked or corrected by the solve.
}

// ---- Decomposition ------------------------------------------------------------------

template <int M>
bool TensionSolver::decompose(const Matrix6X& W, const Vector6& w) {
  // Householder QR of W^T (m x 6): H_5 ... H_0 W^T = [R ; 0], Q = H_0 ... H_5.
  constexpr int m = M;
  constexpr int n = M - 6;
  for (int j = 0; j < 6; ++j) {
    for (int k = 0; k < m; ++k) qr_[j][k] = W(j, k);
  }
  double r_max = 0.0;
  for (int j = 0; j < 6; ++j) {
    double* x = qr_[j];
    double norm_sq = 0.0;
    for (int k = j; k < m; ++k) norm_sq += x[k] * x[k];
    const double norm_x = std::sqrt(norm_sq);
    if (!(norm_x > 0.0)) return false;
    const double alpha = (x[j] > 0.0) ? -norm_x : norm_x;
    double* v = house_[j];
    double v_sq = 0.0;
    for (int k = j; k < m; ++k) {
      v[k] = x[k];
      if (k == j) v[k] -= alpha;
      v_sq += v[k] * v[k];
    }
    const double inv = 1.0 / std::sqrt(v_sq);
    for (int k = j; k < m; ++k) v[k] *= inv;
    // H_j = I - 2 v v^T on columns j..5.
    for (int c = j; c < 6; ++c) {
      double* col = qr_[c];
      double d = 0.0;
      for (int k = j; k < m; ++k) d += v[k] * col[k];
      d *= 2.0;
      for (int k = j; k < m; ++k) col[k] -= d * v[k];
    }
    r_max = std::max(r_max, std::abs(alpha));
  }
  for (int j = 0; j < 6; ++j) {
    if (!(std::abs(qr_[j][j]) > kRankTol * std::max(1.0, r_max))) return false;
  }

  // t0 = Q [y ; 0] with R^T y = w (forward substitution; R(i, j) = qr_[j][i]).
  for (int k = 0; k < m; ++k) t0_[k] = 0.0;
  for (int i = 0; i < 6; ++i) {
    double s = w[i];
    for (int j = 0; j < i; ++j) s -= qr_[i][j] * t0_[j];
    t0_[i] = s / qr_[i][i];
  }
  // Null-space basis Q2 = Q [0 ; I].
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < m; ++k) N_[i][k] = 0.0;
    N_[i][6 + i] = 1.0;
  }
  for (int j = 5; j >= 0; --j) {
    const double* v = house_[j];
    double d = 0.0;
    for (int k = j; k < m; ++k) d += v[k] * t0_[k];
    d *= 2.0;
    for (int k = j; k < m; ++k) t0_[k] -= d * v[k];
    for (int i = 0; i < n; ++i) {
      double* col = N_[i];
      double e = 0.0;
      for (int k = j; k < m; ++k) e += v[k] * col[k];
      e *= 2.0;
      for (int k = j; k < m; ++k) col[k] -= e * v[k];
    }
  }
  for (int k = 0; k < m; ++k) {
    b_[2 * k] = lo_[k] - t0_[k];       // N_k q >= lo_k - t0_k
    b_[2 * k + 1] = t0_[k] - hi_[k];   // -N_k q >= t0_k - hi_k
  }
  return true;
}

// ---- Active-set algebra (dimension n <= 6) ---------------------------------------------

template <int N>
void TensionSolver::normal(int c, double* n) const {
  const int k = c / 2;
  const double sign = (c % 2 == 0) ? 1.0 : -1.0;
  for (int i = 0; i < N; ++i) n[i] = sign * N_[i][k];
}

template <int N>
void TensionSolver::orthogonalise(int j) {
  // Classical Gram-Schmidt with reorthogonalisation (CGS2) keeps Q_A orthonormal to
  // rounding even for nearly parallel normals (a Gram-matrix inverse would lose the
  // square of their condition number).
  double v[kMaxNull];
  for (int i = 0; i < N; ++i) v[i] = Na_[j][i];
  for (int i = 0; i < j; ++i) Ra_[j][i] = 0.0;
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < j; ++i) {
      double c = 0.0;
      for (int d = 0; d < N; ++d) c += Qa_[i][d] * v[d];
      Ra_[j][i] += c;
      for (int d = 0; d < N; ++d) v[d] -= c * Qa_[i][d];
    }
  }
  double norm_sq = 0.0;
  for (int d = 0; d < N; ++d) norm_sq += v[d] * v[d];
  const double norm = std::sqrt(norm_sq);
  Ra_[j][j] = norm;
  for (int d = 0; d < N; ++d) Qa_[j][d] = v[d] / norm;
}

template <int N>
void TensionSolver::refactor() {
  for (int j = 0; j < active_count_; ++j) orthogonalise<N>(j);
}

template <int N>
double TensionSolver::project(const double* n_p, double* r, double* z) const {
  const int a = active_count_;
  double c[kMaxNull] = {};
  for (int d = 0; d < N; ++d) z[d] = n_p[d];
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < a; ++i) {
      double ci = 0.0;
      for (int d = 0; d < N; ++d) ci += Qa_[i][d] * z[d];
      c[i] += ci;
      for (int d = 0; d < N; ++d) z[d] -= ci * Qa_[i][d];
    }
  }
  for (int i = a - 1; i >= 0; --i) {   // R r = c
    double v = c[i];
    for (int j = i + 1; j < a; ++j) v -= Ra_[j][i] * r[j];
    r[i] = v / Ra_[i][i];
  }
  double zz = 0.0;
  for (int d = 0; d < N; ++d) zz += z[d] * z[d];
  return zz;
}

template <int N>
void TensionSolver::appendActive(int c, const double* n_c, double u_c) {
  const int j = active_count_;
  for (int d = 0; d < N; ++d) Na_[j][d] = n_c[d];
  active_[j] = c;
  u_[j] = u_c;
  active_mask_ |= (1u << c);
  ++active_count_;
  orthogonalise<N>(j);   // adding a column only extends the factors
}

template <int N>
void TensionSolver::removeActive(int index) {
  active_mask_ &= ~(1u << active_[index]);
  for (int j = index; j + 1 < active_count_; ++j) {
    active_[j] = active_[j + 1];
    u_[j] = u_[j + 1];
    for (int d = 0; d < N; ++d) Na_[j][d] = Na_[j + 1][d];
  }
  --active_count_;
  refactor<N>();
}

// ---- Solve -----------------------------------------------------------------------------

template <int N>
Result TensionSolver::solveFull(const Matrix6X& W, const Vector6& w, Eigen::VectorXd& t) {
  Result result;
  bool full_rank = false;
  switch (m_) {   // compiled for each cable count
    case 7: full_rank = decompose<7>(W, w); break;
    case 8: full_rank = decompose<8>(W, w); break;
    case 9: full_rank = decompose<9>(W, w); break;
    case 10: full_rank = decompose<10>(W, w); break;
    case 11: full_rank = decompose<11>(W, w); break;
    default: full_rank = decompose<12>(W, w); break;
  }
  if (!full_rank) {
    result.status = Status::kSingular;
    return result;
  }
  double n_p[kMaxNull], r[kMaxNull], z[kMaxNull];
  for (int i = 0; i < N; ++i) q_[i] = 0.0;
  active_count_ = 0;
  active_mask_ = 0;

  // Warm start: take the previous active set (those of its normals that are still
  // independent), solve the equality-constrained problem on it, and drop constraints
  // with negative multipliers until the point is dual feasible: q = N_A u, u >= 0.
  if (warm_enabled_ && warm_count_ > 0) {
    for (int i = 0; i < warm_count_; ++i) {
      normal<N>(warm_[i], n_p);
      double n_sq = 0.0;
      for (int d = 0; d < N; ++d) n_sq += n_p[d] * n_p[d];
      const double zz = project<N>(n_p, r, z);
      if (active_count_ < N && zz > kDependentTol * std::max(n_sq, kZeroNormalTol)) {
        appendActive<N>(warm_[i], n_p, 0.0);
      }
    }
    while (active_count_ > 0) {
      // N_A^T N_A u = b_A with N_A = Q R:  R^T R u = b_A.
      const int a = active_count_;
      double y[kMaxNull], u[kMaxNull];
      for (int i = 0; i < a; ++i) {   // R^T y = b_A
        double v = b_[active_[i]];
        for (int j = 0; j < i; ++j) v -= Ra_[i][j] * y[j];
        y[i] = v / Ra_[i][i];
      }
      for (int i = a - 1; i >= 0; --i) {   // R u = y
        double v = y[i];
        for (int j = i + 1; j < a; ++j) v -= Ra_[j][i] * u[j];
        u[i] = v / Ra_[i][i];
      }
      int most_negative = -1;
      for (int j = 0; j < a; ++j) {
        u_[j] = u[j];
        if (u[j] < 0.0 && (most_negative < 0 || u[j] < u[most_negative])) most_negative = j;
      }
      if (most_negative < 0) {
        for (int d = 0; d < N; ++d) {
          double s = 0.0;
          for (int j = 0; j < a; ++j) s += Na_[j][d] * u[j];
          q_[d] = s;
        }
        result.warm_started = true;
        break;
      }
      removeActive<N>(most_negative);
    }
  }

  // Goldfarb-Idnani with H = I: add the most violated constraint, taking partial steps
  // (dropping an active constraint whose multiplier reaches 0) until it is satisfied.
  for (;;) {
    // Step 1: the most violated constraint, in newtons of tension: with
    // t = t0 + N q, constraint 2k has slack t_k - lo_k and 2k+1 has hi_k - t_k.
    int p = -1;
    double s_min = -kFeasibleTol;
    for (int k = 0; k < m_; ++k) {
      double tk = t0_[k];
      for (int i = 0; i < N; ++i) tk += N_[i][k] * q_[i];
      const double s_lo = tk - lo_[k], s_hi = hi_[k] - tk;
      if (s_lo < s_min && !(active_mask_ & (1u << (2 * k)))) {
        s_min = s_lo;
        p = 2 * k;
      }
      if (s_hi < s_min && !(active_mask_ & (1u << (2 * k + 1)))) {
        s_min = s_hi;
        p = 2 * k + 1;
      }
    }
    if (p < 0) break;   // all satisfied: optimal

    normal<N>(p, n_p);
    double n_p_sq = 0.0;
    for (int d = 0; d < N; ++d) n_p_sq += n_p[d] * n_p[d];
    if (n_p_sq < kZeroNormalTol) {   // t_p is fixed by W alone and violates its bound
      result.status = Status::kInfeasible;
      return result;
    }
    double u_p = 0.0;
    // Step 2: move towards satisfying p.
    for (;;) {
      if (++result.iterations > kMaxIterations) {
        result.status = Status::kNumericalFailure;
        return result;
      }
      const double zz = project<N>(n_p, r, z);
      // Largest dual step keeping the active multipliers >= 0.
      double t1 = std::numeric_limits<double>::infinity();
      int drop = -1;
      for (int j = 0; j < active_count_; ++j) {
        if (r[j] > 0.0 && u_[j] / r[j] < t1) {
          t1 = u_[j] / r[j];
          drop = j;
        }
      }
      if (active_count_ == N || zz <= kDependentTol * n_p_sq) {
        // n_p is a combination of the active normals: only a dual step is possible.
        if (drop < 0) {
          result.status = Status::kInfeasible;   // the dual is unbounded: no feasible q
          return result;
        }
        for (int j = 0; j < active_count_; ++j) u_[j] -= t1 * r[j];
        u_p += t1;
        removeActive<N>(drop);
        continue;
      }
      double s_p = -b_[p];
      for (int d = 0; d < N; ++d) s_p += n_p[d] * q_[d];
      const double t2 = -s_p / zz;   // full step: makes constraint p active
      const double step = std::min(t1, t2);
      for (int d = 0; d < N; ++d) q_[d] += step * z[d];
      for (int j = 0; j < active_count_; ++j) u_[j] -= step * r[j];
      u_p += step;
      if (t2 <= t1) {
        appendActive<N>(p, n_p, u_p);
        break;
      }
      removeActive<N>(drop);   // partial step: constraint `drop` leaves the active set
    }
  }

  // t = t0 + Q2 q (Eq. 20), the active cables exactly on their bounds.
  double t_new[kMaxCables];
  for (int k = 0; k < m_; ++k) {
    double tk = t0_[k];
    for (int i = 0; i < N; ++i) tk += N_[i][k] * q_[i];
    t_new[k] = tk;
  }
  for (int j = 0; j < active_count_; ++j) {
    const int k = active_[j] / 2;
    t_new[k] = (active_[j] % 2 == 0) ? lo_[k] : hi_[k];
  }
  if (!accept(W, w, t_new, t, result)) return result;
  for (int j = 0; j < active_count_; ++j) warm_[j] = active_[j];
  warm_count_ = active_count_;
  return result;
}

Result TensionSolver::solve(const Matrix6X& W, const Vector6& w, Eigen::VectorXd& t) {
  Result result;
  if (W.cols() != m_ || !W.allFinite() || !w.allFinite()) {
    result.status = Status::kInvalidInput;
    return result;
  }
  if (warm_enabled_ && warm_count_ == n_ && solveAtWarmVertex(W, w, t, result)) return result;
  switch (n_) {   // the active-set algebra is compiled for each null-space dimension
    case 1: return solveFull<1>(W, w, t);
    case 2: return solveFull<2>(W, w, t);
    case 3: return solveFull<3>(W, w, t);
    case 4: return solveFull<4>(W, w, t);
    case 5: return solveFull<5>(W, w, t);
    default: return solveFull<6>(W, w, t);
  }
}

bool TensionSolver::solveAtWarmVertex(const Matrix6X& W, const Vector6& w, Eigen::VectorXd& t,
                                      Result& result) {
  // The previous optimum sat on n = m - 6 bounds (a vertex of the feasible set). Fix
  // those cables at their bounds, solve the 6 x 6 system W_F t_F = w - W_S t_S for the
  // others, and accept the point if it satisfies the KKT conditions of Eq. 22:
  //   primal  lo <= t_F <= hi;
  //   dual    with W_F^T nu = 2 t_F, each fixed cable's multiplier
  //           2 lo_k - (W^T nu)_k (at lo) or (W^T nu)_k - 2 hi_k (at hi) is > 0.
  // For a strictly convex problem that point is the unique optimum. Anything doubtful
  // (a poorly conditioned W_F, a multiplier at 0) falls back to the full method.
  std::uint32_t fixed = 0;
  double t_new[kMaxCables];
  for (int j = 0; j < warm_count_; ++j) {
    const int k = warm_[j] / 2;
    if (fixed & (1u << k)) return false;
    fixed |= (1u << k);
    t_new[k] = (warm_[j] % 2 == 0) ? lo_[k] : hi_[k];
  }
  Eigen::Matrix<double, 6, 6> WF;
  Vector6 rhs = w;
  int free_index[6];
  int f = 0;
  for (int k = 0; k < m_; ++k) {
    if (fixed & (1u << k)) {
      rhs.noalias() -= W.col(k) * t_new[k];
    } else {
      if (f == 6) return false;
      WF.col(f) = W.col(k);
      free_index[f++] = k;
    }
  }
  if (f != 6) return false;
  const Eigen::PartialPivLU<Eigen::Matrix<double, 6, 6>> lu(WF);
  const Vector6 diag = lu.matrixLU().diagonal().cwiseAbs();
  if (!(diag.minCoeff() > kPivotTol * diag.maxCoeff())) return false;
  const Vector6 tF = lu.solve(rhs);
  for (int i = 0; i < 6; ++i) {
    const int k = free_index[i];
    if (!(tF[i] >= lo_[k] - kFeasibleTol && tF[i] <= hi_[k] + kFeasibleTol)) return false;
    t_new[k] = tF[i];
  }
  const Vector6 nu = lu.transpose().solve(2.0 * tF);
  for (int j = 0; j < warm_count_; ++j) {
    const int k = warm_[j] / 2;
    const double g = W.col(k).dot(nu);
    const double mu = (warm_[j] % 2 == 0) ? 2.0 * lo_[k] - g : g - 2.0 * hi_[k];
    if (!(mu > 0.0)) return false;
  }
  result.warm_started = true;
  return accept(W, w, t_new, t, result);
}

bool TensionSolver::accept(const Matrix6X& W, const Vector6& w, double* t_new, Eigen::VectorXd& t,
                           Result& result) const {
  // Cables within kFeasibleTol of a bound (the active ones and any that sit there
  // degenerately) are put exactly on it and reported in the masks; then W t = w is
  // checked once more, so that no numerical accident goes out as a solution.
  std::uint32_t at_min = 0, at_max = 0;
  double t_abs_max = 0.0;
  for (int k = 0; k < m_; ++k) {
    if (t_new[k] <= lo_[k] + kFeasibleTol) {
      t_new[k] = lo_[k];
      at_min |= (1u << k);
    } else if (t_new[k] >= hi_[k] - kFeasibleTol) {
      t_new[k] = hi_[k];
      at_max |= (1u << k);
    }
    t_abs_max = std::max(t_abs_max, std::abs(t_new[k]));
  }
  const Eigen::Map<const Eigen::VectorXd> tv(t_new, m_);
  const double residual = (W * tv - w).cwiseAbs().maxCoeff();
  if (!(residual <= kResidualTol * (1.0 + w.cwiseAbs().maxCoeff() + t_abs_max))) {
    result.status = Status::kNumericalFailure;
    return false;
  }
  t = tv;
  result.at_min_mask = at_min;
  result.at_max_mask = at_max;
  result.status = Status::kOk;
  return true;
}

}  // namespace lcdr::tension
