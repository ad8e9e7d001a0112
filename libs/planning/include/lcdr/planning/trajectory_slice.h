// A time window of a piecewise-polynomial trajectory, as a trajectory of its own.
//
// Used by STOP: a new trajectory starts kStartLead_us after the planner's "now", so the first
// lead of the stop trajectory is an exact copy of the active trajectory (see planner.h).
//
// Each piece of the window is a segment of the input re-expanded about a new origin (Taylor
// shift): for p(tau) = sum_i c_i tau^i and a shift tau0,
//
//   p(tau0 + s) = sum_k c'_k s^k,   c'_k = sum_{i >= k} C(i, k) c_i tau0^(i - k),
//
// computed by repeated synthetic division (Horner), which is exact up to rounding. Outside
// [0, duration] a PiecewisePolynomial holds its end points at rest; the window reproduces that
// with constant segments. So slice(path, t0, t1).evaluate(t) = path.evaluate(t0 + t) to rounding
// for every t in [0, t1 - t0].
#pragma once

#include <array>

#include "lcdr/trajectory/piecewise_polynomial.h"

namespace lcdr::planning {

/// Pieces shorter than this at either end of the window are left out (a knot within 1 ns of
/// t0 or t1), so the result has no sliver segment; its duration is then t1 - t0 minus at most
/// 2 ns, and it starts up to 1 ns later on the input's axis (a position error < 1 nm at 1 m/s).
inline constexpr double kSliceSliver_s = 1e-9;

/// The window [t0_s, t1_s] of `path` (times on path's own axis, may lie outside
/// [0, path.duration_s()]), on a time axis that starts at 0 at t0_s. Throws
/// std::invalid_argument if path is empty, a time is not finite, or t1_s - t0_s <= 2 ns.
trajectory::PiecewisePolynomial slice(const trajectory::PiecewisePolynomial& path, double t0_s,
                                      double t1_s);

/// The coefficients of p(tau0 + s) in powers of s (Taylor shift of one axis of a segment).
std::array<double, 6> shiftPolynomial(const std::array<double, 6>& c, double tau0);

}  // namespace lcdr::planning
