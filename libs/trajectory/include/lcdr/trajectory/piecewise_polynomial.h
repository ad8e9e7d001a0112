// Piecewise-polynomial trajectory of the platform centre M: what the LCM message
// trajectory_t (channel TRAJECTORY) carries from the planner to the controller, which
// samples it on its own clock at 1 kHz (docs/architecture.md).
//
// Segment k has a duration h_k > 0 and, per axis j in {x, y, z} of {O}, the coefficients
// c_j0..c_j5 of the position as a polynomial of the segment's local time tau in [0, h_k]
// (in seconds, not normalised, so c_ji is in m/s^i):
//
//   p_j(tau) = sum_i c_ji tau^i,
//   v_j(tau) = sum_i i c_ji tau^(i-1),
//   a_j(tau) = sum_i i (i-1) c_ji tau^(i-2).
//
// Segment k starts at T_k = h_0 + ... + h_(k-1) on the trajectory's time axis (t = 0 at the
// trajectory's start utime). Consecutive segments are meant to join with continuous position,
// velocity and acceleration (C^2); validate() checks that, and everything else a message from
// another process could get wrong.
//
// Builders: fromQuintic (exact), hermiteFit (quintic Hermite interpolation of any p, v, a
// trajectory, e.g. the paper's circle), waypoints (rest-to-rest quintic moves) and stopFrom
// (a smooth stop from the current state).
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lcdr/trajectory/quintic.h"
#include "lcdr/trajectory/sample.h"

namespace lcdr::trajectory {

/// One polynomial piece: coeffs[j][i] = c_ji, axis j = 0, 1, 2 for x, y, z of {O},
/// power i = 0..5 of the local time tau in [0, duration_s] [s]; c_ji in m/s^i.
struct Segment {
  double duration_s = 0.0;
  std::array<std::array<double, 6>, 3> coeffs{};
};

/// Quintic Hermite segment of duration h: the unique quintic with p, v, a equal to those of
/// `start` at tau = 0 and of `end` at tau = h. Per axis, with D = p1 - p0:
///   c0 = p0,  c1 = v0,  c2 = a0 / 2,
///   c3 = ( 20 D - (8 v1 + 12 v0) h - (3 a0 -   a1) h^2) / (2 h^3),
///   c4 = (-30 D + (14 v1 + 16 v0) h + (3 a0 - 2 a1) h^2) / (2 h^4),
///   c5 = ( 12 D -  6 (v1 + v0) h    + (a1 -    a0) h^2) / (2 h^5).
/// The start state is reproduced exactly (c0, c1, 2 c2); the end state to rounding.
/// No argument checks (h must be > 0): use validate() on the result if inputs are untrusted.
Segment quinticHermiteSegment(const Sample& start, const Sample& end, double duration_s) noexcept;

class PiecewisePolynomial {
 public:
  using Segment = ::lcdr::trajectory::Segment;

  /// Default relative tolerance of validate()'s continuity check, see validate().
  static constexpr double kDefaultContinuityRelTol = 1e-9;
  /// Upper bound on the segment count of hermiteFit: guards against a segment_s typo
  /// (1e6 segments are 150 MB, and an LCM message far larger than any real mission needs).
  static constexpr std::size_t kMaxSegments = 1000000;
  /// Default floor of stopFrom's duration [s], see stopFrom().
  static constexpr double kDefaultMinStopDuration_s = 0.1;

  /// An empty trajectory: duration 0; evaluate() returns an all-zero Sample and validate()
  /// reports it. Only useful as the start of append().
  PiecewisePolynomial() = default;

  /// Takes the segments as they are (e.g. from a received message); never throws on their
  /// content: call validate() before using it.
  explicit PiecewisePolynomial(std::vector<Segment> segments);

  // ---- Builders (set-up time; they allocate and throw std::invalid_argument on bad input).

  /// The quintic move as one segment, exactly (p = p0 + D s(tau/T): c3 = 10 D/T^3,
  /// c4 = -15 D/T^4, c5 = 6 D/T^5, the others 0 besides c0 = p0).
  static PiecewisePolynomial fromQuintic(const PointToPoint& move);

  /// Quintic Hermite interpolation of f (p, v, a of M at time t in [0, duration_s]) with
  /// knots t_k = k segment_s and a last, shorter segment ending exactly at duration_s (a
  /// remainder below 1e-9 segment_s is merged into the previous segment instead of making a
  /// sliver). Each segment matches p, v, a of f at both of its knots (quinticHermiteSegment),
  /// so the result is C^2 by construction. The interpolation error is
  /// |f^(6)| h^6 / (720 * 64) per axis for segments of length h (for the paper's circle with
  /// h = 10 ms: ~1e-15 m). duration_s() of the result equals duration_s exactly. Rounding
  /// leaves jumps of ~60 eps |v| / h at the knots, within validate()'s default tolerance
  /// for segment_s >= 0.1 ms at LCDR speeds (see validate()).
  /// Throws if duration_s or segment_s is not finite and > 0, if more than kMaxSegments would
  /// be needed, or if f returns a non-finite sample.
  static PiecewisePolynomial hermiteFit(const std::function<Sample(double)>& f,
                                        double duration_s, double segment_s);

  /// Rest-to-rest quintic moves through points_O in order, one segment each, each with the
  /// duration minimumQuinticDuration(|p_(k+1) - p_k|, max_speed, max_accel). The platform is
  /// at rest at every point and passes through it exactly (c0 of each segment). Consecutive
  /// points that coincide are skipped (a zero-length move has no duration). Throws for fewer
  /// than two points, a non-finite point, bad limits, or if all points coincide.
  static PiecewisePolynomial waypoints(const std::vector<Eigen::Vector3d>& points_O,
                                       double max_speed_mps, double max_accel_mps2);

  /// A smooth stop from `current` (p0, v0, a0): one quintic segment of duration T that starts
  /// exactly at the current p, v, a and ends at rest (v = a = 0) at
  ///
  ///   p_end = p0 + v0 T / 2 + a0 T^2 / 12.
  ///
  /// Choice: this p_end makes c5 = 0 and the velocity the cubic Hermite from (v0, a0) to
  /// (0, 0): v(u) = (1 - u)^2 [ v0 (1 + 2u) + a0 T u ], u = tau / T, so the stop does not
  /// reverse along v0 while |a0| T <= 3 |v0|. For a0 = 0 it is p0 + v0 T / 2 (the average
  /// speed is v0 / 2) and the acceleration a(u) = -6 v0 u (1 - u) / T peaks at 1.5 |v0| / T,
  /// at u = 1/2.
  ///
  /// T is the shortest duration whose peak |a(u)| over the segment does not exceed
  /// max(max_accel_mps2, |a0|) (the segment starts at |a0|, so it cannot peak lower); for
  /// a0 = 0 that is T = 1.5 |v0| / max_accel, and for |a0| <= max_accel it is at most
  /// 3 |v0| / max_accel, so the stop does not reverse. The peak of the quadratic a(u) is
  /// taken on 257 samples of u (so the true peak may exceed the target by ~2e-5 relative),
  /// and T is found by bisection on 1/T (the peak is a convex function of 1/T).
  /// T is at least min_duration_s, which keeps the segment well posed when the platform is
  /// (nearly) at rest; the default 0.1 s is ~4 time constants of the default tracking loop
  /// (triple pole at 40 rad/s, docs/model.md §6). (When this floor is what sets T, a platform
  /// that is braking hard at very low speed may move back by up to |a0| T^2 / 12.)
  /// Throws for a non-finite `current`, or a max_accel_mps2 or min_duration_s that is not
  /// finite and > 0.
  static PiecewisePolynomial stopFrom(const Sample& current, double max_accel_mps2,
                                      double min_duration_s = kDefaultMinStopDuration_s);

  /// a's segments followed by b's. Segments are in local time, so nothing is shifted; the
  /// caller makes sure b starts where a ends (validate() checks it).
  static PiecewisePolynomial concatenate(const PiecewisePolynomial& a,
                                         const PiecewisePolynomial& b);

  /// Appends at the end (same contract as concatenate()).
  void append(const Segment& segment);
  void append(const PiecewisePolynomial& other);

  // ---- Queries.

  /// Sum of the segment durations [s]; 0 when empty.
  double duration_s() const noexcept {
    return start_times_s_.empty() ? 0.0 : start_times_s_.back();
  }
  std::size_t numSegments() const noexcept { return segments_.size(); }
  bool empty() const noexcept { return segments_.empty(); }
  const std::vector<Segment>& segments() const noexcept { return segments_; }
  /// T_0..T_n: start time of each segment and, last, the total duration [s] (n + 1 values).
  const std::vector<double>& startTimes_s() const noexcept { return start_times_s_; }

  /// p, v, a of M at time t_s from the trajectory start. For t_s < 0 it holds the first
  /// segment's start position at rest, for t_s > duration_s() the last segment's end
  /// position at rest; in between it evaluates segment k with T_k <= t_s < T_(k+1) (found by
  /// binary search over the precomputed T_k) at tau = t_s - T_k. At t_s = duration_s() it
  /// evaluates the end of the last segment.
  /// Real-time safe: allocates nothing, never throws, O(log n). On an invalid trajectory
  /// (see validate()) it still returns without crashing, but the values are meaningless;
  /// a NaN t_s gives a NaN sample; an empty trajectory gives an all-zero sample.
  Sample evaluate(double t_s) const noexcept;

  /// Empty string if the trajectory is usable, otherwise a message naming the first problem:
  /// no segments; a duration that is not finite and > 0; a non-finite coefficient; a total
  /// duration that is not finite; a segment whose end values overflow; or a jump in position,
  /// velocity or acceleration q between the end of segment k and the start of segment k+1
  /// with, on some axis,
  ///
  ///   |q_k(h_k) - q_(k+1)(0)|  >  rel_tol * max(1, |q_k(h_k)|, |q_(k+1)(0)|)
  ///
  /// (in the quantity's unit: the floor 1 is 1 m, 1 m/s or 1 m/s^2, so the test is relative
  /// for large values and absolute near zero, e.g. at a rest point). The default 1e-9 catches
  /// a jump of a nanometre (nm/s, nm/s^2) on the LCDR's scale and allows for rounding: the
  /// monomial coefficients of a Hermite segment of length h come out of sums of terms of size
  /// ~20 |v| h that cancel, which leaves the end acceleration off by a few times 60 eps |v| / h
  /// (for the paper's circle, measured: 1e-12 m/s^2 for h = 10 ms and 1 ms). At speeds up to
  /// 1 m/s that stays below 1e-10 for h >= 1 ms, ten times under the tolerance; segments much
  /// shorter than 0.1 ms would need a larger rel_tol.
  std::string validate(double rel_tol = kDefaultContinuityRelTol) const;

 private:
  void appendUnchecked(const Segment& segment);

  std::vector<Segment> segments_;
  std::vector<double> start_times_s_;               // T_0 = 0, ..., T_n = duration
  Eigen::Vector3d p_O_start_ = Eigen::Vector3d::Zero();   // held before t = 0
  Eigen::Vector3d p_O_end_ = Eigen::Vector3d::Zero();     // held after the end
};

}  // namespace lcdr::trajectory
