#include "lcdr/trajectory/piecewise_polynomial.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace lcdr::trajectory {

namespace {

constexpr const char* kAxisName[3] = {"x", "y", "z"};
constexpr const char* kQuantity[3] = {"position", "velocity", "acceleration"};
constexpr const char* kUnit[3] = {"m", "m/s", "m/s^2"};

void requirePositiveFinite(const char* function, const char* name, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    std::ostringstream msg;
    msg << function << ": " << name << " must be finite and > 0, got " << value;
    throw std::invalid_argument(msg.str());
  }
}

bool allFinite(const Sample& s) {
  return s.p_OM.allFinite() && s.v_OM.allFinite() && s.a_OM.allFinite();
}

// Position, velocity and acceleration of one axis of a segment at local time tau, by Horner:
//   p = sum c_i tau^i,  v = sum i c_i tau^(i-1),  a = sum i (i-1) c_i tau^(i-2).
struct AxisState {
  double p, v, a;
};

inline AxisState evaluateAxis(const std::array<double, 6>& c, double tau) noexcept {
  AxisState s;
  s.p = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
  s.v = c[1] + tau * (2.0 * c[2] + tau * (3.0 * c[3] + tau * (4.0 * c[4] + tau * 5.0 * c[5])));
  s.a = 2.0 * c[2] + tau * (6.0 * c[3] + tau * (12.0 * c[4] + tau * 20.0 * c[5]));
  return s;
}

inline void evaluateSegment(const Segment& seg, double tau, Sample& out) noexcept {
  for (int j = 0; j < 3; ++j) {
    const AxisState s = evaluateAxis(seg.coeffs[j], tau);
    out.p_OM[j] = s.p;
    out.v_OM[j] = s.v;
    out.a_OM[j] = s.a;
  }
}

// Number of samples of u in [0, 1] on which stopFrom takes the peak of |a(u)| (plus one);
// even, so u = 1/2 (the peak for a0 = 0) is a sample. a(u) is a quadratic in u, so a sample
// lies within 1/512 of the true peak and misses it by ~|a''| / 2 (1/512)^2 ~ 2e-5 relative.
constexpr int kStopPeakSamples = 256;

// Peak over u in [0, 1] of |a(u)| for the stop segment with 1/T = x (see stopFrom):
//   a(u) = x A(u) + B(u),  A(u) = -6 u (1 - u) v0,  B(u) = (1 - u)(1 - 3u) a0.
double stopPeakAccel(double x_per_s, const Eigen::Vector3d& v0, const Eigen::Vector3d& a0) {
  double peak = 0.0;
  for (int i = 0; i <= kStopPeakSamples; ++i) {
    const double u = static_cast<double>(i) / kStopPeakSamples;
    const Eigen::Vector3d a =
        (x_per_s * (-6.0 * u * (1.0 - u))) * v0 + ((1.0 - u) * (1.0 - 3.0 * u)) * a0;
    peak = std::max(peak, a.norm());
  }
  return peak;
}

}  // namespace

Segment quinticHermiteSegment(const Sample& start, const Sample& end, double duration_s) noexcept {
  const double h = duration_s;
  const double h2 = h * h;
  const double h3 = h2 * h;
  Segment seg;
  seg.duration_s = h;
  for (int j = 0; j < 3; ++j) {
    const double p0 = start.p_OM[j], v0 = start.v_OM[j], a0 = start.a_OM[j];
    const double p1 = end.p_OM[j], v1 = end.v_OM[j], a1 = end.a_OM[j];
    const double d = p1 - p0;
    std::array<double, 6>& c = seg.coeffs[j];
    c[0] = p0;
    c[1] = v0;
    c[2] = 0.5 * a0;
    c[3] = (20.0 * d - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h2) / (2.0 * h3);
    c[4] = (-30.0 * d + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h2) / (2.0 * h3 * h);
    c[5] = (12.0 * d - 6.0 * (v1 + v0) * h + (a1 - a0) * h2) / (2.0 * h3 * h2);
  }
  return seg;
}

PiecewisePolynomial::PiecewisePolynomial(std::vector<Segment> segments)
    : segments_(std::move(segments)) {
  if (segments_.empty()) return;
  start_times_s_.reserve(segments_.size() + 1);
  start_times_s_.push_back(0.0);
  for (const Segment& seg : segments_) {
    start_times_s_.push_back(start_times_s_.back() + seg.duration_s);   // as appendUnchecked
  }
  const Segment& first = segments_.front();
  p_O_start_ = Eigen::Vector3d(first.coeffs[0][0], first.coeffs[1][0], first.coeffs[2][0]);
  Sample end;
  evaluateSegment(segments_.back(), segments_.back().duration_s, end);
  p_O_end_ = end.p_OM;
}

void PiecewisePolynomial::appendUnchecked(const Segment& segment) {
  if (segments_.empty()) {
    start_times_s_.assign(1, 0.0);
    p_O_start_ = Eigen::Vector3d(segment.coeffs[0][0], segment.coeffs[1][0], segment.coeffs[2][0]);
  }
  segments_.push_back(segment);
  // T_(k+1) = T_k + h_k, summed in order (hermiteFit relies on this to end exactly).
  start_times_s_.push_back(start_times_s_.back() + segment.duration_s);
  Sample end;
  evaluateSegment(segment, segment.duration_s, end);
  p_O_end_ = end.p_OM;
}

void PiecewisePolynomial::append(const Segment& segment) { appendUnchecked(segment); }

void PiecewisePolynomial::append(const PiecewisePolynomial& other) {
  // Copy first: `other` may be *this.
  const std::vector<Segment> tail = other.segments_;
  segments_.reserve(segments_.size() + tail.size());
  start_times_s_.reserve(segments_.size() + tail.size() + 1);
  for (const Segment& seg : tail) appendUnchecked(seg);
}

PiecewisePolynomial PiecewisePolynomial::concatenate(const PiecewisePolynomial& a,
                                                     const PiecewisePolynomial& b) {
  PiecewisePolynomial out = a;
  out.append(b);
  return out;
}

Sample PiecewisePolynomial::evaluate(double t_s) const noexcept {
  Sample out;   // all zero
  const std::size_t n = segments_.size();
  if (n == 0) return out;
  if (t_s < 0.0) {   // before the start: hold the start point at rest
    out.p_OM = p_O_start_;
    return out;
  }
  if (t_s > start_times_s_[n]) {   // after the end: hold the end point at rest
    out.p_OM = p_O_end_;
    return out;
  }
  // Binary search for the last k in [0, n) with T_k <= t_s (T_0 = 0 <= t_s). Written out,
  // rather than std::upper_bound, so that it is well defined even on unsorted start times
  // of an invalid trajectory; a NaN t_s ends in the last segment and yields NaN.
  std::size_t lo = 0;
  std::size_t hi = n;
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (start_times_s_[mid] <= t_s) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const Segment& seg = segments_[lo];
  // Local time, clamped against rounding of the cumulative start times.
  const double tau = std::min(std::max(t_s - start_times_s_[lo], 0.0), seg.duration_s);
  evaluateSegment(seg, tau, out);
  return out;
}

std::string PiecewisePolynomial::validate(double rel_tol) const {
  std::ostringstream msg;
  msg.precision(10);
  if (!(std::isfinite(rel_tol) && rel_tol >= 0.0)) {
    msg << "validate: rel_tol must be finite and >= 0, got " << rel_tol;
    return msg.str();
  }
  const std::size_t n = segments_.size();
  if (n == 0) return "trajectory has no segments";

  for (std::size_t k = 0; k < n; ++k) {
    const Segment& seg = segments_[k];
    if (!(std::isfinite(seg.duration_s) && seg.duration_s > 0.0)) {
      msg << "segment " << k << " of " << n << ": duration_s must be finite and > 0, got "
          << seg.duration_s;
      return msg.str();
    }
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 6; ++i) {
        if (!std::isfinite(seg.coeffs[j][i])) {
          msg << "segment " << k << " of " << n << ": coefficient c" << i << " of axis "
              << kAxisName[j] << " is not finite (" << seg.coeffs[j][i] << ")";
          return msg.str();
        }
      }
    }
    for (int j = 0; j < 3; ++j) {
      const AxisState e = evaluateAxis(seg.coeffs[j], seg.duration_s);
      if (!(std::isfinite(e.p) && std::isfinite(e.v) && std::isfinite(e.a))) {
        msg << "segment " << k << " of " << n << ": position, velocity or acceleration on axis "
            << kAxisName[j] << " overflows at the end of the segment";
        return msg.str();
      }
    }
    if (!(start_times_s_[k + 1] > start_times_s_[k]) || !std::isfinite(start_times_s_[k + 1])) {
      msg << "segment " << k << " of " << n << ": start time " << start_times_s_[k]
          << " s plus duration " << seg.duration_s
          << " s is not a finite, later time (total duration overflows or the segment is "
             "below the time resolution)";
      return msg.str();
    }
  }

  // Continuity of p, v, a at each interior knot, per axis (tolerance: see the header).
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const Segment& seg = segments_[k];
    const Segment& next = segments_[k + 1];
    for (int j = 0; j < 3; ++j) {
      const AxisState e = evaluateAxis(seg.coeffs[j], seg.duration_s);
      const AxisState s = evaluateAxis(next.coeffs[j], 0.0);
      const double end_q[3] = {e.p, e.v, e.a};
      const double start_q[3] = {s.p, s.v, s.a};
      for (int q = 0; q < 3; ++q) {
        const double jump = std::abs(end_q[q] - start_q[q]);
        const double tol = rel_tol * std::max({1.0, std::abs(end_q[q]), std::abs(start_q[q])});
        if (!(jump <= tol)) {
          msg << kQuantity[q] << " jump of " << jump << " " << kUnit[q] << " on axis "
              << kAxisName[j] << " between segment " << k << " (ends at " << end_q[q]
              << ") and segment " << k + 1 << " (starts at " << start_q[q] << ") at t = "
              << start_times_s_[k + 1] << " s; tolerance " << tol << " " << kUnit[q];
          return msg.str();
        }
      }
    }
  }
  return {};
}

PiecewisePolynomial PiecewisePolynomial::fromQuintic(const PointToPoint& move) {
  // p(tau) = p0 + D s(tau / T), s(u) = 10 u^3 - 15 u^4 + 6 u^5 (Eq. 23 of the LCDR paper).
  const double T = move.duration_s();
  const double T3 = T * T * T;
  const Eigen::Vector3d d_O = move.end_O() - move.start_O();
  Segment seg;
  seg.duration_s = T;
  for (int j = 0; j < 3; ++j) {
    std::array<double, 6>& c = seg.coeffs[j];
    c = {move.start_O()[j], 0.0, 0.0, 10.0 * d_O[j] / T3, -15.0 * d_O[j] / (T3 * T),
         6.0 * d_O[j] / (T3 * T * T)};
  }
  PiecewisePolynomial out;
  out.append(seg);
  return out;
}

PiecewisePolynomial PiecewisePolynomial::hermiteFit(const std::function<Sample(double)>& f,
                                                    double duration_s, double segment_s) {
  requirePositiveFinite("hermiteFit", "duration_s", duration_s);
  requirePositiveFinite("hermiteFit", "segment_s", segment_s);
  if (!f) throw std::invalid_argument("hermiteFit: f is empty");
  const double ratio = duration_s / segment_s;
  if (!(ratio <= static_cast<double>(kMaxSegments))) {
    std::ostringstream msg;
    msg << "hermiteFit: duration_s / segment_s = " << duration_s << " / " << segment_s
        << " needs more than " << kMaxSegments << " segments; use a longer segment_s";
    throw std::invalid_argument(msg.str());
  }
  // n segments; knots t_k = k segment_s (k < n) and t_n = duration_s. The 1e-9 merges a
  // remainder shorter than 1e-9 segment_s into the last full segment.
  const std::size_t n = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(ratio - 1e-9)));

  const auto sampleAt = [&f](double t_s) {
    const Sample s = f(t_s);
    if (!allFinite(s)) {
      std::ostringstream msg;
      msg << "hermiteFit: f(" << t_s << ") is not finite";
      throw std::invalid_argument(msg.str());
    }
    return s;
  };

  PiecewisePolynomial out;
  out.segments_.reserve(n);
  out.start_times_s_.reserve(n + 1);
  double t_prev_s = 0.0;
  Sample prev = sampleAt(0.0);
  for (std::size_t k = 1; k <= n; ++k) {
    const double t_s = (k == n) ? duration_s : static_cast<double>(k) * segment_s;
    const Sample next = sampleAt(t_s);
    // h_k = t_(k+1) - t_k is exact here (Sterbenz: t_k <= t_(k+1) <= 2 t_k for k >= 1), so
    // the running sum of the durations in appendUnchecked reproduces every knot and ends at
    // duration_s exactly.
    out.appendUnchecked(quinticHermiteSegment(prev, next, t_s - t_prev_s));
    prev = next;
    t_prev_s = t_s;
  }
  return out;
}

PiecewisePolynomial PiecewisePolynomial::waypoints(const std::vector<Eigen::Vector3d>& points_O,
                                                   double max_speed_mps, double max_accel_mps2) {
  requirePositiveFinite("waypoints", "max_speed_mps", max_speed_mps);
  requirePositiveFinite("waypoints", "max_accel_mps2", max_accel_mps2);
  if (points_O.size() < 2) {
    std::ostringstream msg;
    msg << "waypoints: need at least 2 points, got " << points_O.size();
    throw std::invalid_argument(msg.str());
  }
  for (std::size_t k = 0; k < points_O.size(); ++k) {
    if (!points_O[k].allFinite()) {
      std::ostringstream msg;
      msg << "waypoints: point " << k << " is not finite";
      throw std::invalid_argument(msg.str());
    }
  }
  PiecewisePolynomial out;
  for (std::size_t k = 0; k + 1 < points_O.size(); ++k) {
    const double distance_m = (points_O[k + 1] - points_O[k]).norm();
    if (distance_m == 0.0) continue;   // coincident points: nothing to move
    const double T = minimumQuinticDuration(distance_m, max_speed_mps, max_accel_mps2);
    out.append(fromQuintic(PointToPoint(points_O[k], points_O[k + 1], T)));
  }
  if (out.empty()) {
    throw std::invalid_argument("waypoints: all points coincide, there is no move to make");
  }
  return out;
}

PiecewisePolynomial PiecewisePolynomial::stopFrom(const Sample& current, double max_accel_mps2,
                                                  double min_duration_s) {
  if (!allFinite(current)) throw std::invalid_argument("stopFrom: current sample is not finite");
  requirePositiveFinite("stopFrom", "max_accel_mps2", max_accel_mps2);
  requirePositiveFinite("stopFrom", "min_duration_s", min_duration_s);

  const Eigen::Vector3d& v0 = current.v_OM;
  const Eigen::Vector3d& a0 = current.a_OM;
  const double speed_mps = v0.norm();
  const double accel0_mps2 = a0.norm();
  // The segment starts at |a0|, so its peak cannot be below it.
  const double peak_target_mps2 = std::max(max_accel_mps2, accel0_mps2);

  double T = min_duration_s;
  if (speed_mps > 0.0) {
    // Bisection on x = 1/T. The peak f(x) = max_u |x A(u) + B(u)| is convex in x with
    // f(0) = |a0| <= target, so {x >= 0 : f(x) <= target} is an interval [0, x*]. At u = 1/2,
    // |x A + B| >= 1.5 |v0| x - |a0| / 4, so x_hi = (target + |a0|) / (1.5 |v0|) is past x*.
    double x_lo = 0.0;   // feasible
    double x_hi = (peak_target_mps2 + accel0_mps2) / (1.5 * speed_mps);
    for (int iter = 0; iter < 200 && x_hi - x_lo > 1e-12 * x_hi; ++iter) {
      const double x_mid = 0.5 * (x_lo + x_hi);
      if (stopPeakAccel(x_mid, v0, a0) <= peak_target_mps2) {
        x_lo = x_mid;
      } else {
        x_hi = x_mid;
      }
    }
    T = std::max(min_duration_s, 1.0 / x_lo);
    if (!std::isfinite(T)) {
      throw std::runtime_error("stopFrom: found no finite duration for the stop");
    }
  }

  // p_end = p0 + v0 T / 2 + a0 T^2 / 12: the integral of the cubic Hermite velocity profile
  // from (v0, a0) to (0, 0) over T (see the header).
  Sample end;
  end.p_OM = current.p_OM + (0.5 * T) * v0 + (T * T / 12.0) * a0;
  PiecewisePolynomial out;
  out.append(quinticHermiteSegment(current, end, T));
  return out;
}

}  // namespace lcdr::trajectory
