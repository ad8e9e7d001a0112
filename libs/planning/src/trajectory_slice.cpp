#include "lcdr/planning/trajectory_slice.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lcdr::planning {

using trajectory::PiecewisePolynomial;
using trajectory::Segment;

std::array<double, 6> shiftPolynomial(const std::array<double, 6>& c, double tau0) {
  // Repeated synthetic division by (s - (-tau0)): after pass j, c[j] is final.
  std::array<double, 6> out = c;
  for (int j = 0; j < 5; ++j) {
    for (int i = 4; i >= j; --i) out[i] += tau0 * out[i + 1];
  }
  return out;
}

namespace {

Segment holdSegment(const Eigen::Vector3d& p_O, double duration_s) {
  Segment seg;
  seg.duration_s = duration_s;
  for (int j = 0; j < 3; ++j) seg.coeffs[j][0] = p_O[j];
  return seg;
}

}  // namespace

PiecewisePolynomial slice(const PiecewisePolynomial& path, double t0_s, double t1_s) {
  if (path.empty()) throw std::invalid_argument("slice: the trajectory is empty");
  if (!(std::isfinite(t0_s) && std::isfinite(t1_s))) {
    throw std::invalid_argument("slice: window times must be finite");
  }
  if (!(t1_s - t0_s > 2.0 * kSliceSliver_s)) {
    throw std::invalid_argument("slice: the window must be longer than 2 ns");
  }
  const double T = path.duration_s();
  const std::vector<double>& knots = path.startTimes_s();
  PiecewisePolynomial out;

  // Before the start: the start point at rest.
  if (t0_s < 0.0) {
    const double end_s = std::min(t1_s, 0.0);
    if (end_s - t0_s > kSliceSliver_s) out.append(holdSegment(path.evaluate(-1.0).p_OM, end_s - t0_s));
  }
  // The segments that overlap the window, each re-expanded about the window's start in it.
  for (std::size_t k = 0; k < path.numSegments(); ++k) {
    const double a_s = std::max(t0_s, knots[k]);
    const double b_s = std::min(t1_s, knots[k + 1]);
    if (b_s - a_s <= kSliceSliver_s) continue;
    const Segment& seg = path.segments()[k];
    Segment piece;
    piece.duration_s = b_s - a_s;
    const double tau0 = a_s - knots[k];
    for (int j = 0; j < 3; ++j) piece.coeffs[j] = shiftPolynomial(seg.coeffs[j], tau0);
    out.append(piece);
  }
  // After the end: the end point at rest.
  if (t1_s > T) {
    const double begin_s = std::max(t0_s, T);
    if (t1_s - begin_s > kSliceSliver_s) out.append(holdSegment(path.evaluate(T + 1.0).p_OM, t1_s - begin_s));
  }
  if (out.empty()) throw std::invalid_argument("slice: the window holds no segment");
  return out;
}

}  // namespace lcdr::planning
