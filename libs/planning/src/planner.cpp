#include "lcdr/planning/planner.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <utility>
#include <vector>

#include "format.h"
#include "lcdr/planning/trajectory_slice.h"
#include "lcdr/trajectory/circle.h"
#include "lcdr/trajectory/quintic.h"

namespace lcdr::planning {

using detail::num;
using detail::seconds;
using detail::vec;
using trajectory::PiecewisePolynomial;
using trajectory::Sample;

namespace {

constexpr double kTwoPi = 6.283185307179586476925;
constexpr const char* kAxis[3] = {"x", "y", "z"};

void requirePositive(const char* key, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw config::ConfigError(std::string(key) + " must be > 0, got " + num(value));
  }
}

const config::LcdrConfig& checked(const config::LcdrConfig& c) {
  requirePositive("planner.segment_s", c.planner.segment_s);
  requirePositive("planner.max_duration_s", c.planner.max_duration_s);
  requirePositive("planner.max_waypoints", c.planner.max_waypoints);
  requirePositive("limits.max_speed_mps", c.limits.max_speed_mps);
  requirePositive("limits.max_accel_mps2", c.limits.max_accel_mps2);
  return c;
}

// Segments hermiteFit makes for duration T and segment length h (its own rule).
double hermiteSegmentCount(double T, double h) { return std::max(1.0, std::ceil(T / h - 1e-9)); }

}  // namespace

// ---- ActiveTrajectory ------------------------------------------------------------------------

std::int64_t ActiveTrajectory::endUtime() const {
  return start_utime + static_cast<std::int64_t>(std::ceil(path.duration_s() * 1e6));
}

double ActiveTrajectory::elapsed_s(std::int64_t utime) const {
  return static_cast<double>(utime - start_utime) * 1e-6;
}

double ActiveTrajectory::progress(std::int64_t utime) const {
  const double T = path.duration_s();
  if (!(T > 0.0)) return 1.0;
  return std::min(1.0, std::max(0.0, elapsed_s(utime) / T));
}

// ---- Planner: inputs and state ---------------------------------------------------------------

Planner::Planner(const config::LcdrConfig& config, std::int64_t first_trajectory_id)
    : config_(checked(config)), checker_(config_), next_trajectory_id_(first_trajectory_id) {
  if (first_trajectory_id <= 0) {
    throw std::invalid_argument("Planner: first_trajectory_id must be > 0, got " +
                                std::to_string(first_trajectory_id));
  }
}

ClockEvent Planner::observe(std::int64_t sensor_utime, const Eigen::Vector3d& p_OM, bool position_valid) {
  ClockEvent event = ClockEvent::kOk;
  if (have_clock_ && sensor_utime < now_utime_) {
    if (now_utime_ - sensor_utime <= kClockResetThreshold_us) return ClockEvent::kLate;
    // The sensor clock restarted: a trajectory on the old clock means nothing on the new one.
    active_.reset();
    event = ClockEvent::kReset;
  }
  have_clock_ = true;
  now_utime_ = sensor_utime;
  position_valid_ = position_valid && p_OM.allFinite();
  if (position_valid_) {
    have_position_ = true;
    estimate_p_OM_ = p_OM;
  }
  return event;
}

bool Planner::running() const { return active_ && now_utime_ < active_->endUtime(); }

std::optional<Sample> Planner::reference() const {
  if (active_) return active_->path.evaluate(active_->elapsed_s(now_utime_));
  if (have_position_ && position_valid_) {
    Sample s;
    s.p_OM = estimate_p_OM_;
    return s;
  }
  return std::nullopt;
}

// ---- Planner: planning -----------------------------------------------------------------------

Plan Planner::reject(const MissionRequest& r, std::string reason) const {
  Plan p;
  p.request_id = r.request_id;
  p.kind = r.kind;
  p.accepted = false;
  p.reason = std::move(reason);
  return p;
}

std::string Planner::speedLimitProblem(const MissionRequest& r, double* v_lim) const {
  const double v_cfg = config_.limits.max_speed_mps;
  if (r.max_speed_mps == 0.0) {
    *v_lim = v_cfg;
    return {};
  }
  if (r.max_speed_mps > v_cfg) {
    return "max_speed " + num(r.max_speed_mps) + " m/s is above the speed limit limits.max_speed_mps = " +
           num(v_cfg) + " m/s";
  }
  *v_lim = r.max_speed_mps;
  return {};
}

Plan Planner::plan(const MissionRequest& r) {
  try {
    const std::string invalid = validateParameters(r);
    if (!invalid.empty()) return reject(r, invalid);
    if (!have_clock_) {
      return reject(r, "no POSE_ESTIMATE received yet: the planner has no clock and no current position");
    }
    if (r.kind == MissionKind::kStop) return planStop(r);
    if (running()) {
      return reject(r, "busy: send STOP first (trajectory " + std::to_string(active_->trajectory_id) +
                           " for request " + std::to_string(active_->request_id) + " runs for another " +
                           seconds(static_cast<double>(active_->endUtime() - now_utime_) * 1e-6) + " s)");
    }
    const std::optional<Sample> ref = reference();
    if (!ref) {
      return reject(r, have_position_
                           ? "no current position: the latest POSE_ESTIMATE is LOST"
                           : "no current position: no POSE_ESTIMATE with a valid position received yet");
    }
    double v_lim = 0.0;
    const std::string speed = speedLimitProblem(r, &v_lim);
    if (!speed.empty()) return reject(r, speed);
    switch (r.kind) {
      case MissionKind::kMoveTo: return planMoveTo(r, *ref, v_lim);
      case MissionKind::kCircle: return planCircle(r, *ref, v_lim);
      case MissionKind::kWaypoints: return planWaypoints(r, *ref, v_lim);
      case MissionKind::kStop: break;   // handled above
    }
    return reject(r, "unknown mission kind " + std::to_string(static_cast<int>(r.kind)));
  } catch (const std::exception& e) {
    // The builders throw only on inputs the checks above exclude; never let it escape.
    return reject(r, std::string("cannot build the trajectory: ") + e.what());
  }
}

Plan Planner::planMoveTo(const MissionRequest& r, const Sample& ref, double v_lim) {
  const std::string box = checker_.boxViolation(r.target_O);
  if (!box.empty()) {
    return reject(r, "target " + vec(r.target_O) + " m is outside the workspace box " + box);
  }
  const double d = (r.target_O - ref.p_OM).norm();
  if (d < kMinMoveDistance_m) {
    Plan p;
    p.request_id = r.request_id;
    p.kind = r.kind;
    p.accepted = true;
    p.reason = "already at the target " + vec(r.target_O) + " m: nothing to do";
    return p;
  }
  const double a_max = config_.limits.max_accel_mps2;
  const double T = trajectory::minimumQuinticDuration(d, v_lim, a_max);
  if (!(T <= config_.planner.max_duration_s)) {
    return reject(r, "the move of " + num(d) + " m at up to " + num(v_lim) + " m/s would take " + num(T) +
                         " s, above planner.max_duration_s = " + num(config_.planner.max_duration_s) + " s");
  }
  PiecewisePolynomial path =
      PiecewisePolynomial::fromQuintic(trajectory::PointToPoint(ref.p_OM, r.target_O, T));
  return finish(r, std::move(path), {v_lim, a_max},
                "MOVE_TO " + vec(r.target_O) + " m: " + num(d) + " m from " + vec(ref.p_OM) + " m");
}

Plan Planner::planCircle(const MissionRequest& r, const Sample& ref, double v_lim) {
  const Eigen::Vector3d C = circleCentreOrDefault(r);
  const double radius = circleRadiusOrDefault(r);
  const double T = circleDurationOrDefault(r);
  const double T_max = config_.planner.max_duration_s;
  if (T > T_max) {
    return reject(r, "duration " + num(T) + " s is above planner.max_duration_s = " + num(T_max) + " s");
  }
  const std::string what = "the circle (centre " + vec(C) + " m, radius " + num(radius) + " m)";
  // Its extent: [cx - r, cx + r] x [cy - r, cy + r] at z = cz.
  const Eigen::Vector3d half(radius, radius, 0.0);
  const Eigen::Vector3d lo = C - half, hi = C + half;
  for (int j = 0; j < 3; ++j) {
    const double mn = config_.limits.workspace_min_m[j], mx = config_.limits.workspace_max_m[j];
    if (lo[j] < mn - kBoxTolerance_m || hi[j] > mx + kBoxTolerance_m) {
      return reject(r, what + " leaves the workspace box: its " + kAxis[j] + " spans [" + num(lo[j]) + ", " +
                           num(hi[j]) + "] m, outside " + kAxis[j] + " in [" + num(mn) + ", " + num(mx) +
                           "] m");
    }
  }
  // Peak speed: r beta' peaks at r 2 pi (15/8) / T (quintic.h).
  const double peak_speed = radius * kTwoPi * trajectory::kQuinticPeakSpeedFactor / T;
  if (peak_speed > v_lim * (1.0 + kLimitRelTol)) {
    return reject(r, what + " in " + num(T) + " s peaks at " + num(peak_speed) +
                         " m/s, above the speed limit " + num(v_lim) + " m/s (it needs a duration >= " +
                         num(peak_speed * T / v_lim) + " s)");
  }
  // Segments of planner.segment_s, but at least kMinCircleSegments of them (a short circle
  // fitted with few segments would not be the circle).
  const double h = std::min(config_.planner.segment_s, T / kMinCircleSegments);
  const double n_segments = hermiteSegmentCount(T, h) + 1.0;   // + a move to the start
  if (n_segments > static_cast<double>(kMaxMessageSegments)) {
    return reject(r, what + " in " + num(T) + " s needs " + num(n_segments - 1.0) +
                         " segments of planner.segment_s = " + num(h) + " s, more than a TRAJECTORY carries (" +
                         std::to_string(kMaxMessageSegments) + ")");
  }

  const trajectory::CircleTrajectory circle(C, radius, T);
  PiecewisePolynomial turn = PiecewisePolynomial::hermiteFit(
      [&circle](double t_s) { return circle.evaluate(t_s); }, T, h);
  // The fit's error is largest mid-segment: check it there.
  for (std::size_t k = 0; k < turn.numSegments(); ++k) {
    const double t_mid = 0.5 * (turn.startTimes_s()[k] + turn.startTimes_s()[k + 1]);
    const double error = (turn.evaluate(t_mid).p_OM - circle.evaluate(t_mid).p_OM).norm();
    if (!(error <= kCircleFitTolerance_m)) {
      return reject(r, what + " in " + num(T) + " s: its piecewise-polynomial fit is off by " + num(error) +
                           " m at t = " + seconds(t_mid) + " s (planner.segment_s = " + num(h) + " s is too long)");
    }
  }
  std::string description = "CIRCLE centre " + vec(C) + " m, radius " + num(radius) + " m, " + num(T) + " s";

  const Eigen::Vector3d start = circle.evaluate(0.0).p_OM;   // C + (r, 0, 0)
  const double d = (start - ref.p_OM).norm();
  if (d > kCircleStartTolerance_m) {
    const double a_max = config_.limits.max_accel_mps2;
    const double T_move = trajectory::minimumQuinticDuration(d, v_lim, a_max);
    PiecewisePolynomial path =
        PiecewisePolynomial::fromQuintic(trajectory::PointToPoint(ref.p_OM, start, T_move));
    path.append(turn);
    description += ", after a " + seconds(T_move) + " s move from " + vec(ref.p_OM) + " m to its start " +
                   vec(start) + " m";
    return finish(r, std::move(path), {v_lim, config_.limits.max_accel_mps2}, description);
  }
  return finish(r, std::move(turn), {v_lim, config_.limits.max_accel_mps2}, description);
}

Plan Planner::planWaypoints(const MissionRequest& r, const Sample& ref, double v_lim) {
  const std::size_t n = r.waypoints_O.size();
  const int max_n = config_.planner.max_waypoints;
  if (n > static_cast<std::size_t>(max_n)) {
    return reject(r, "too many waypoints: " + std::to_string(n) + ", planner.max_waypoints is " +
                         std::to_string(max_n));
  }
  std::vector<Eigen::Vector3d> points{ref.p_OM};
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d& w = r.waypoints_O[k];
    const std::string box = checker_.boxViolation(w);
    if (!box.empty()) {
      return reject(r, "waypoint " + std::to_string(k + 1) + " of " + std::to_string(n) + " " + vec(w) +
                           " m is outside the workspace box " + box);
    }
    if ((w - points.back()).norm() >= kMinMoveDistance_m) points.push_back(w);
  }
  if (points.size() < 2) {
    Plan p;
    p.request_id = r.request_id;
    p.kind = r.kind;
    p.accepted = true;
    p.reason = "already at the waypoints: nothing to do";
    return p;
  }
  const double a_max = config_.limits.max_accel_mps2;
  PiecewisePolynomial path = PiecewisePolynomial::waypoints(points, v_lim, a_max);
  return finish(r, std::move(path), {v_lim, a_max},
                "WAYPOINTS: " + std::to_string(n) + " points from " + vec(ref.p_OM) + " m to " +
                    vec(r.waypoints_O.back()) + " m");
}

Plan Planner::planStop(const MissionRequest& r) {
  if (!running()) {
    Plan p;
    p.request_id = r.request_id;
    p.kind = r.kind;
    p.accepted = true;
    p.reason = active_ ? "nothing to stop: trajectory " + std::to_string(active_->trajectory_id) + " has ended"
                       : "nothing to stop: no trajectory is running";
    return p;
  }
  // The stop starts now; its first kStopLead_us copy the active trajectory (see planner.h).
  const double t0_s = active_->elapsed_s(now_utime_);
  const double lead_s = static_cast<double>(kStopLead_us) * 1e-6;
  PiecewisePolynomial path = slice(active_->path, t0_s, t0_s + lead_s);
  const Sample from = path.evaluate(path.duration_s());
  const PiecewisePolynomial stop = PiecewisePolynomial::stopFrom(from, config_.limits.max_accel_mps2);
  path.append(stop);
  const Eigen::Vector3d rest = stop.evaluate(stop.duration_s()).p_OM;
  Plan p = finish(r, std::move(path), {config_.limits.max_speed_mps, config_.limits.max_accel_mps2},
                  "STOP trajectory " + std::to_string(active_->trajectory_id) + " at t = " +
                      seconds(t0_s + lead_s) + " s (" + num(from.v_OM.norm()) + " m/s): at rest at " +
                      vec(rest) + " m");
  if (!p.accepted) {
    p.reason = "cannot stop smoothly from here, trajectory " + std::to_string(active_->trajectory_id) +
               " continues: " + p.reason;
  }
  p.floating_start = false;
  p.start_utime = now_utime_;
  return p;
}

Plan Planner::finish(const MissionRequest& r, PiecewisePolynomial path, const MotionLimits& limits,
                     std::string description) {
  const double T = path.duration_s();
  if (static_cast<std::int64_t>(path.numSegments()) > kMaxMessageSegments) {
    return reject(r, "the trajectory needs " + std::to_string(path.numSegments()) +
                         " segments, more than a TRAJECTORY carries (" + std::to_string(kMaxMessageSegments) + ")");
  }
  if (T > config_.planner.max_duration_s) {
    return reject(r, "the trajectory would last " + num(T) + " s, above planner.max_duration_s = " +
                         num(config_.planner.max_duration_s) + " s");
  }
  const std::string invalid = path.validate();
  if (!invalid.empty()) return reject(r, "internal error, the planned trajectory is invalid: " + invalid);
  const PathCheckResult check = checker_.check(path, limits);
  if (!check.ok()) return reject(r, check.reason);

  Plan p;
  p.request_id = r.request_id;
  p.kind = r.kind;
  p.accepted = true;
  p.reason = std::move(description) + "; " + seconds(T) + " s, " + std::to_string(path.numSegments()) +
             (path.numSegments() == 1 ? " segment" : " segments");
  p.path = std::move(path);
  return p;
}

const ActiveTrajectory* Planner::commit(const Plan& plan) {
  if (!plan.accepted || !plan.path) return nullptr;
  ActiveTrajectory a;
  a.trajectory_id = next_trajectory_id_++;
  a.request_id = plan.request_id;
  a.start_utime = plan.floating_start ? now_utime_ + kStartLead_us : plan.start_utime;
  a.path = *plan.path;
  a.description = plan.reason;
  active_ = std::move(a);
  return &*active_;
}

Plan Planner::handle(const MissionRequest& request) {
  Plan p = plan(request);
  commit(p);
  return p;
}

}  // namespace lcdr::planning
