#include "lcdr/tension/tension_solver.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>


namespace lcdr::tension {
namespace {

// Tolerances. Tensions are O(10..1000) N, W has unit force columns and moment
// columns of O(0.1) m, so rounding in t0 and N q is ~1e-13 N.
constexpr double kFeasibleTol = 1e-9;      // N: a bound violated by less is satisfied
constexpr double kRankTol = 1e-10;         // |R_jj| below this (W is O(1)): rank < 6
constexpr double kDependentTol = 1e-20;    // |z|^2 / |n_p|^2 below this: dependent normals
constexpr double kZeroNormalTol = 1e-24;   // |n_p|^2: cable tension fixed by W alone
constexpr double kResidualTol = 1e-7;      // relative |W t - w| accepted after the solve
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
  lo_.setConstant(m_, t_min_n);
  hi_.setConstant(m_, t_max_n);
  qr_.resize(m_, 6);
  house_.resize(m_, 6);
  t0_.resize(m_);
  N_.resize(m_, n_);
  b_.resize(2 * m_);
  q_.resize(n_);
  N_A_.resize(n_, n_);
  Qa_.resize(n_, n_);
  Ra_.resize(n_, n_);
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
  lo_ = lo_n;
  hi_ = hi_n;
  // The warm start stays: it is only a starting active set, corrected by the solve.
}

bool TensionSolver::decompose(const Eigen::Matrix<double, 6, Eigen::Dynamic>& W,
                              const Eigen::Matrix<double, 6, 1>& w) {
  // Householder QR of W^T (m x 6): H_5 ... H_0 W^T = [R ; 0], Q = H_0 ... H_5.
  qr_ = W.transpose();
  house_.setZero();
  double r_max = 0.0;
  for (int j = 0; j < 6; ++j) {
    const auto x = qr_.col(j).segment(j, m_ - j);
    const double norm_x = x.norm();
    if (!(norm_x > 0.0)) return false;
    const double alpha = (x[0] > 0.0) ? -norm_x : norm_x;
    auto v = house_.col(j).segment(j, m_ - j);
    v = x;
    v[0] -= alpha;
    v.normalize();
    // Apply H_j = I - 2 v v^T to the remaining columns.
    for (int c = j; c < 6; ++c) {
      auto col = qr_.col(c).segment(j, m_ - j);
      col -= (2.0 * v.dot(col)) * v;
    }
    r_max = std::max(r_max, std::abs(alpha));
  }
  for (int j = 0; j < 6; ++j) {
    if (!(std::abs(qr_(j, j)) > kRankTol * std::max(1.0, r_max))) return false;
  }

  // t0 = Q [y ; 0] with R^T y = w (forward substitution): the minimum-norm solution.
  t0_.setZero();
  for (int i = 0; i < 6; ++i) {
    double s = w[i];
    for (int j = 0; j < i; ++j) s -= qr_(j, i) * t0_[j];
    t0_[i] = s / qr_(i, i);
  }
  // Null-space basis Q2 = Q [0 ; I].
  N_.setZero();
  for (int i = 0; i < n_; ++i) N_(6 + i, i) = 1.0;
  for (int j = 5; j >= 0; --j) {
    const auto v = house_.col(j).segment(j, m_ - j);
    auto t_seg = t0_.segment(j, m_ - j);
    t_seg -= (2.0 * v.dot(t_seg)) * v;
    for (int i = 0; i < n_; ++i) {
      auto n_seg = N_.col(i).segment(j, m_ - j);
      n_seg -= (2.0 * v.dot(n_seg)) * v;
    }
  }
  for (int k = 0; k < m_; ++k) {
    b_[2 * k] = lo_[k] - t0_[k];       // N_k q >= lo_k - t0_k
    b_[2 * k + 1] = t0_[k] - hi_[k];   // -N_k q >= t0_k - hi_k
  }
  return true;
}

void TensionSolver::normal(int c, VecN& n) const {
  const int k = c / 2;
  n = N_.row(k).transpose();
  if (c % 2 == 1) n = -n;
}

void TensionSolver::refactor() {
  // N_A = Q_A R_A by classical Gram-Schmidt with reorthogonalisation (CGS2), which
  // keeps Q_A orthonormal to rounding even when two normals are nearly parallel
  // (a Gram-matrix inverse would lose the square of their condition number).
  const int a = active_count_;
  Ra_.setZero(n_, n_);
  for (int j = 0; j < a; ++j) {
    VecN v = N_A_.col(j);
    for (int pass = 0; pass < 2; ++pass) {
      for (int i = 0; i < j; ++i) {
        const double c = Qa_.col(i).dot(v);
        Ra_(i, j) += c;
        v -= c * Qa_.col(i);
      }
    }
    Ra_(j, j) = v.norm();
    Qa_.col(j) = v / Ra_(j, j);
  }
}

void TensionSolver::project(const VecN& n_p, VecN& r, VecN& z) const {
  // z = n_p - Q_A Q_A^T n_p (twice, for orthogonality), r = R_A^-1 Q_A^T n_p.
  const int a = active_count_;
  z = n_p;
  VecN c = VecN::Zero(a);
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < a; ++i) {
      const double ci = Qa_.col(i).dot(z);
      c[i] += ci;
      z -= ci * Qa_.col(i);
    }
  }
  r.resize(a);
  for (int i = a - 1; i >= 0; --i) {
    double v = c[i];
    for (int j = i + 1; j < a; ++j) v -= Ra_(i, j) * r[j];
    r[i] = v / Ra_(i, i);
  }
}

void TensionSolver::removeActive(int index) {
  for (int j = index; j + 1 < active_count_; ++j) {
    active_[j] = active_[j + 1];
    u_[j] = u_[j + 1];
    N_A_.col(j) = N_A_.col(j + 1);
  }
  --active_count_;
  refactor();
}

Result TensionSolver::solve(const Eigen::Matrix<double, 6, Eigen::Dynamic>& W,
                            const Eigen::Matrix<double, 6, 1>& w, Eigen::VectorXd& t) {
  Result result;
  if (W.cols() != m_ || !W.allFinite() || !w.allFinite()) {
    result.status = Status::kInvalidInput;
    return result;
  }
  if (!decompose(W, w)) {
    result.status = Status::kSingular;
    return result;
  }

  VecN n_p(n_), r(n_), z(n_);
  q_.setZero(n_);
  active_count_ = 0;

  // Warm start: take the previous active set (those of its normals that are still
  // independent), solve the equality-constrained problem on it, and drop constraints
  // with negative multipliers until the point is dual feasible: q = N_A u, u >= 0.
  if (warm_enabled_ && warm_count_ > 0) {
    for (int i = 0; i < warm_count_; ++i) {
      normal(warm_[i], n_p);
      project(n_p, r, z);
      if (active_count_ < n_ &&
          z.squaredNorm() > kDependentTol * std::max(n_p.squaredNorm(), kZeroNormalTol)) {
        N_A_.col(active_count_) = n_p;
        active_[active_count_] = warm_[i];
        ++active_count_;
        refactor();
      }
    }
    while (active_count_ > 0) {
      // N_A^T N_A u = b_A with N_A = Q R:  R^T R u = b_A.
      const int a = active_count_;
      VecN y(a), u(a);
      for (int i = 0; i < a; ++i) {   // R^T y = b_A
        double v = b_[active_[i]];
        for (int j = 0; j < i; ++j) v -= Ra_(j, i) * y[j];
        y[i] = v / Ra_(i, i);
      }
      for (int i = a - 1; i >= 0; --i) {   // R u = y
        double v = y[i];
        for (int j = i + 1; j < a; ++j) v -= Ra_(i, j) * u[j];
        u[i] = v / Ra_(i, i);
      }
      int most_negative = -1;
      for (int j = 0; j < active_count_; ++j) {
        u_[j] = u[j];
        if (u[j] < 0.0 && (most_negative < 0 || u[j] < u[most_negative])) most_negative = j;
      }
      if (most_negative < 0) {
        q_ = N_A_.leftCols(active_count_) * u;
        result.warm_started = true;
        break;
      }
      removeActive(most_negative);
    }
  }

  // Goldfarb-Idnani with H = I: add the most violated constraint, taking partial steps
  // (dropping an active constraint whose multiplier reaches 0) until it is satisfied.
  for (;;) {
    // Step 1: the most violated constraint, in newtons of tension.
    int p = -1;
    double s_min = -kFeasibleTol;
    for (int c = 0; c < 2 * m_; ++c) {
      bool is_active = false;
      for (int j = 0; j < active_count_; ++j) is_active = is_active || active_[j] == c;
      if (is_active) continue;
      const int k = c / 2;
      const double nq = N_.row(k).dot(q_);
      const double s = ((c % 2 == 0) ? nq : -nq) - b_[c];
      if (s < s_min) {
        s_min = s;
        p = c;
      }
    }
    if (p < 0) break;   // all satisfied: optimal

    normal(p, n_p);
    const double n_p_sq = n_p.squaredNorm();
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
      project(n_p, r, z);
      // Largest dual step keeping the active multipliers >= 0.
      double t1 = std::numeric_limits<double>::infinity();
      int drop = -1;
      for (int j = 0; j < active_count_; ++j) {
        if (r[j] > 0.0 && u_[j] / r[j] < t1) {
          t1 = u_[j] / r[j];
          drop = j;
        }
      }
      const double zz = z.squaredNorm();
      if (active_count_ == n_ || zz <= kDependentTol * n_p_sq) {
        // n_p is a combination of the active normals: only a dual step is possible.
        if (drop < 0) {
          result.status = Status::kInfeasible;   // the dual is unbounded: no feasible q
          return result;
        }
        for (int j = 0; j < active_count_; ++j) u_[j] -= t1 * r[j];
        u_p += t1;
        removeActive(drop);
        continue;
      }
      const double s_p = n_p.dot(q_) - b_[p];
      const double t2 = -s_p / zz;   // full step: makes constraint p active
      if (t2 <= t1) {
        q_ += t2 * z;
        for (int j = 0; j < active_count_; ++j) u_[j] -= t2 * r[j];
        u_p += t2;
        N_A_.col(active_count_) = n_p;
        active_[active_count_] = p;
        u_[active_count_] = u_p;
        ++active_count_;
        refactor();
        break;
      }
      q_ += t1 * z;   // partial step: constraint `drop` leaves the active set
      for (int j = 0; j < active_count_; ++j) u_[j] -= t1 * r[j];
      u_p += t1;
      removeActive(drop);
    }
  }

  // t = t0 + Q2 q (Eq. 20). Cables within kFeasibleTol of a bound (the active ones and
  // any that sit there degenerately) are put exactly on it and reported in the masks.
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxCables, 1> t_new = t0_ + N_ * q_;
  for (int j = 0; j < active_count_; ++j) {
    const int k = active_[j] / 2;
    t_new[k] = (active_[j] % 2 == 0) ? lo_[k] : hi_[k];
  }
  for (int k = 0; k < m_; ++k) {
    if (t_new[k] <= lo_[k] + kFeasibleTol) {
      t_new[k] = lo_[k];
      result.at_min_mask |= (1u << k);
    } else if (t_new[k] >= hi_[k] - kFeasibleTol) {
      t_new[k] = hi_[k];
      result.at_max_mask |= (1u << k);
    }
  }
  const double residual = (W * t_new - w).cwiseAbs().maxCoeff();
  if (!(residual <= kResidualTol * (1.0 + w.cwiseAbs().maxCoeff() + t_new.cwiseAbs().maxCoeff()))) {
    result.status = Status::kNumericalFailure;
    return result;
  }
  t = t_new;
  for (int j = 0; j < active_count_; ++j) warm_[j] = active_[j];
  warm_count_ = active_count_;
  result.status = Status::kOk;
  return result;
}

}  // namespace lcdr::tension
