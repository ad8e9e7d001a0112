// Optimal positive tension distribution (Eq. 22 of the LCDR paper):
//
//     minimise  sum_k t_k^2   subject to   W t = w,   t_min <= t_k <= t_max,
//
// for a wrench matrix W (6 x m, m > 6 cables; m = 9 on the LCDR) and a required
// wrench w (Eq. 16). The paper solves it with MATLAB's fmincon at every control step;
// here it is solved exactly.
//
// Method. W^T = Q R (Householder). With Q = [Q1 Q2], Q2 (m x n, n = m - 6) is an
// orthonormal basis of the null space N(W) and t0 = Q1 R^-T w is the minimum-norm
// solution of W t = w (Eq. 20: t = W^+ w + N(W) q). Because t0 is orthogonal to N(W)
// and Q2 is orthonormal, sum t_k^2 = |t0|^2 + |q|^2, so Eq. 22 becomes
//
//     minimise |q|^2   subject to   t_min - t0 <= Q2 q <= t_max - t0,
//
// the point of a polytope in R^n (2m half-spaces) nearest the origin. That strictly
// convex QP is solved exactly by the dual active-set method of Goldfarb and Idnani
// (Math. Programming 27, 1983), which starts from the unconstrained minimum q = 0,
// needs no feasible start and proves infeasibility when no q satisfies the bounds.
// The active set of the previous solve is used as a warm start, which is what makes
// a 1 kHz loop cheap: along a smooth trajectory the active set rarely changes. When
// the previous optimum sat on n bounds (a vertex, the usual case), that vertex is first
// tried directly: a 6 x 6 solve for the free cables plus a KKT check (primal bounds and
// non-negative multipliers), which proves optimality without the QR. Otherwise the
// previous active set seeds the dual method (a dual-feasible starting point).
//
// The solver never returns a silently wrong t: `t` is written only when the status is
// kOk, and then satisfies W t = w to rounding and the bounds exactly (final clamp of
// rounding-level violations). Nothing is allocated in solve().
#pragma once

#include <cstdint>

#include <Eigen/Core>

namespace lcdr::tension {

/// Cable counts the solver is built for (fixed-capacity storage, no allocation).
inline constexpr int kMaxCables = 12;

enum class Status {
  kOk = 0,          ///< optimal tensions found and written
  kInfeasible,      ///< no t with W t = w inside the bounds
  kSingular,        ///< W has rank < 6 (the cables cannot produce an arbitrary wrench)
  kInvalidInput,    ///< non-finite W or w, or wrong sizes
  kNumericalFailure,  ///< no convergence or a failed residual check (not expected; reported)
};

const char* toString(Status status);

struct Result {
  Status status = Status::kInvalidInput;
  std::uint32_t at_min_mask = 0;   ///< bit k set: cable k is held at its lower bound
  std::uint32_t at_max_mask = 0;   ///< bit k set: cable k is held at its upper bound
  int iterations = 0;              ///< active-set changes
  bool warm_started = false;       ///< the previous active set was used as a start

  bool ok() const { return status == Status::kOk; }
  /// An upper bound is active: the wrench is only just reachable.
  bool saturated() const { return at_max_mask != 0; }
};

class TensionSolver {
 public:
  /// Throws std::invalid_argument unless 6 < num_cables <= kMaxCables and
  /// 0 <= t_min < t_max, all finite.
  TensionSolver(int num_cables, double t_min_n, double t_max_n);

  /// Per-cable bounds (size num_cables, lo < hi, finite). Throws std::invalid_argument.
  void setBounds(const Eigen::VectorXd& lo_n, const Eigen::VectorXd& hi_n);

  /// Solves Eq. 22 for W (6 x num_cables) and w (6). Writes t (resized to num_cables
  /// if needed) only on kOk; otherwise t is left as it was.
  Result solve(const Eigen::Matrix<double, 6, Eigen::Dynamic>& W,
               const Eigen::Matrix<double, 6, 1>& w, Eigen::VectorXd& t);

  /// Forget the warm start (e.g. after a jump in the operating point).
  void resetWarmStart() { warm_count_ = 0; }
  void setWarmStartEnabled(bool enabled) { warm_enabled_ = enabled; }

  int numCables() const { return m_; }
  double lowerBound(int k) const { return lo_[k]; }
  double upperBound(int k) const { return hi_[k]; }

 private:
  static constexpr int kMaxNull = kMaxCables - 6;
  static constexpr int kMaxConstraints = 2 * kMaxCables;
  using Matrix6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;
  using Vector6 = Eigen::Matrix<double, 6, 1>;

  // Fast path: the previous optimum's vertex, checked by the KKT conditions.
  bool solveAtWarmVertex(const Matrix6X& W, const Vector6& w, Eigen::VectorXd& t, Result& result);
  // Full path: QR of W^T and the dual active-set method.
  template <int N>
  Result solveFull(const Matrix6X& W, const Vector6& w, Eigen::VectorXd& t);
  // Puts near-bound cables on their bound, checks W t = w, writes t; false on failure.
  bool accept(const Matrix6X& W, const Vector6& w, double* t_new, Eigen::VectorXd& t, Result& result) const;
  // W^T = Q R; fills t0_, N_, b_. Returns false if rank(W) < 6.
  template <int M>
  bool decompose(const Matrix6X& W, const Vector6& w);
  // Constraint c reads n_c^T q >= b_c, with n_c = +N_k^T (c = 2k: t_k >= lo_k) or
  // -N_k^T (c = 2k + 1: t_k <= hi_k), N_k the k-th row of the null-space basis.
  template <int N>
  void normal(int c, double* n) const;
  // Rebuilds the QR factors N_A = Q_A R_A of the active normals.
  template <int N>
  void refactor();
  // Column j of the QR factors from column j of N_A and the columns before it (CGS2).
  template <int N>
  void orthogonalise(int j);
  // For a constraint normal n_p: r = (N_A^T N_A)^-1 N_A^T n_p and z = n_p - N_A r (the
  // part of n_p orthogonal to the active normals); returns |z|^2.
  template <int N>
  double project(const double* n_p, double* r, double* z) const;
  template <int N>
  void appendActive(int c, const double* n_c, double u_c);
  template <int N>
  void removeActive(int index);

  int m_ = 0;   // cables
  int n_ = 0;   // null-space dimension m - 6
  double lo_[kMaxCables] = {};
  double hi_[kMaxCables] = {};

  // Workspace (fixed capacity, never allocates). Arrays of columns: a[j][i] is row i
  // of column j.
  double qr_[6][kMaxCables] = {};       // columns of W^T, reduced to R (upper part)
  double house_[6][kMaxCables] = {};    // unit Householder vectors v_j (rows j..m-1)
  double t0_[kMaxCables] = {};          // minimum-norm solution of W t = w
  double N_[kMaxNull][kMaxCables] = {}; // orthonormal null-space basis Q2 (n columns)
  double b_[kMaxConstraints] = {};      // constraint right-hand sides
  double q_[kMaxNull] = {};             // null-space coordinates

  // Active set (constraint indices), multipliers, normals and their QR factors.
  int active_[kMaxNull] = {};
  double u_[kMaxNull] = {};
  int active_count_ = 0;
  std::uint32_t active_mask_ = 0;       // bit c set: constraint c is active
  double Na_[kMaxNull][kMaxNull] = {};  // active normals (columns)
  double Qa_[kMaxNull][kMaxNull] = {};  // orthonormal basis of their span (columns)
  double Ra_[kMaxNull][kMaxNull] = {};  // N_A = Q_A R_A; Ra_[j][i] = R(i, j)

  // Warm start: the active set of the last successful solve.
  int warm_[kMaxNull] = {};
  int warm_count_ = 0;
  bool warm_enabled_ = true;
};

}  // namespace lcdr::tension
