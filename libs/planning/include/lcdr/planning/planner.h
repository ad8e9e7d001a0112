// The mission planner (services/planner's logic, without LCM): turns a MissionRequest into a
// checked piecewise-polynomial trajectory of the platform centre, or a reason to refuse it.
//
// Missions (lcmtypes/mission_request_t.lcm; defaults in mission.h):
//   MOVE_TO    one rest-to-rest quintic from the current reference to the target (lcdr/trajectory/
//              quintic.h), of the shortest duration with peak speed <= v_lim and peak
//              acceleration <= limits.max_accel_mps2, where v_lim = the request's max_speed_mps
//              (0 = limits.max_speed_mps; above limits.max_speed_mps is refused, not clamped).
//   CIRCLE     the paper's circle timing (Eq. 23-26) about centre C with radius r over T, fitted
//              by quintic Hermite segments of planner.segment_s, or shorter for a circle of fewer
//              than kMinCircleSegments of them (PiecewisePolynomial::hermiteFit).
//              It starts at rest at C + (r, 0, 0). If the current reference is more than
//              kCircleStartTolerance_m (1 mm) from that point, a MOVE_TO to it is prepended (same
//              limits). Within 1 mm the circle starts at its own start point: the reference steps
//              by at most 1 mm, which the controller absorbs.
//   WAYPOINTS  rest-to-rest quintics from the current reference through the waypoints in order
//              (PiecewisePolynomial::waypoints), each timed like MOVE_TO.
//   STOP       a smooth stop (PiecewisePolynomial::stopFrom, limits.max_accel_mps2) from the state
//              of the active trajectory kStopLead_us from now. The stop trajectory starts now:
//              its first kStopLead_us are an exact copy of the active trajectory (slice()), so it
//              is continuous in p, v, a with what the controller is tracking, whenever within that
//              lead it receives it. With nothing running, STOP is accepted and does nothing.
// A MOVE_TO or WAYPOINTS of less than kMinMoveDistance_m is accepted and does nothing.
//
// Current reference: the active trajectory evaluated now (the controller tracks it, and holds its
// end point when it has ended), or, with no trajectory yet, the latest POSE_ESTIMATE position, at
// rest. With neither (no estimate yet, or the latest one LOST), motion missions are refused.
//
// Busy rule (a choice): MOVE_TO, CIRCLE and WAYPOINTS start at rest, so while a trajectory is
// running (accepted and not yet ended, including the lead before its start) they are refused with
// "busy: send STOP first". A new motion therefore always starts at rest exactly at the reference,
// and never has to blend into a moving one.
//
// Time: the planner's clock is the sensor clock, POSE_ESTIMATE.sensor_utime (sim time in
// simulation), on which the controller samples trajectories. A new motion starts at
// now + kStartLead_us (now = the latest sensor_utime seen), so the controller has it before it
// starts. Planning happens in two steps so that a service can refresh its clock in between:
// plan() builds and checks; commit() makes the plan the active trajectory and fixes its start
// (a motion from rest starts kStartLead_us after the clock at commit time, since it may start at
// any moment; a STOP keeps the start fixed at plan time).
//
// Checks before a plan is accepted, with the reason in words when one fails: the request's
// parameters (validateParameters), the limits of the config (speed, duration, waypoint count),
// the target, waypoints and circle inside the workspace box, the segment count of a TRAJECTORY
// message, and the whole path with PathChecker (box, speed, acceleration, tensions).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "lcdr/config/config.h"
#include "lcdr/planning/mission.h"
#include "lcdr/planning/path_check.h"
#include "lcdr/trajectory/piecewise_polynomial.h"
#include "lcdr/trajectory/sample.h"

namespace lcdr::planning {

/// A new motion starts this long after the planner's clock [us], time for the TRAJECTORY
/// message to reach the controller before its start. The planner runs at normal priority
/// beside the loop: with two CPU-bound processes on a 2-core host it fell 158 ms behind the
/// sensor clock (its "now"), and a 20 ms lead let the controller take the circle up late.
/// A motion starts at rest, so waiting costs nothing but the wait.
inline constexpr std::int64_t kStartLead_us = 200000;
/// A STOP replaces the active trajectory this long after the planner's clock [us] (20 control
/// periods at 1 kHz): short, since a stop should act at once, and harmless when late, since
/// its first kStopLead_us copy the active trajectory.
inline constexpr std::int64_t kStopLead_us = 20000;
/// CIRCLE: prepend a move to the circle's start if the reference is farther from it than this [m].
inline constexpr double kCircleStartTolerance_m = 1e-3;
/// CIRCLE: at least this many Hermite segments per turn (segment_s is shortened for short
/// circles). The fit error scales as r (2 pi (15/8) h / T)^6 / 46080 for segments of h: with
/// T / h = 100 that is ~6e-11 r; the paper's circle (T / h = 500) is ~1e-16 m off.
inline constexpr double kMinCircleSegments = 100.0;
/// CIRCLE: the fit must match the circle to this, checked at every segment's midpoint [m].
inline constexpr double kCircleFitTolerance_m = 1e-6;
/// MOVE_TO / WAYPOINTS: moves shorter than this are not made [m] (a 1 um quintic lasts < 1 ms,
/// shorter than a control period).
inline constexpr double kMinMoveDistance_m = 1e-6;
/// The most segments one trajectory_t message carries (num_segments is an int16).
inline constexpr std::int64_t kMaxMessageSegments = 32767;
/// A POSE_ESTIMATE whose sensor_utime is this far behind the planner's clock [us] means the
/// sensor clock was restarted (e.g. a new simulator run): the active trajectory is dropped.
/// A smaller step back is a late message and is ignored.
inline constexpr std::int64_t kClockResetThreshold_us = 1000000;

/// A trajectory the planner has committed to (published on TRAJECTORY).
struct ActiveTrajectory {
  std::int64_t trajectory_id = 0;   ///< > 0, increasing
  std::int64_t request_id = 0;      ///< the MISSION_REQUEST it answers
  std::int64_t start_utime = 0;     ///< sensor clock time of its t = 0 [us]
  trajectory::PiecewisePolynomial path;
  std::string description;          ///< e.g. "CIRCLE centre (-0.1, 0, -0.4) m, radius 0.1 m, 5 s"

  /// Sensor clock time at which it has ended [us] (start + duration, rounded up).
  std::int64_t endUtime() const;
  /// Time from its start at sensor time `utime` [s] (negative before the start).
  double elapsed_s(std::int64_t utime) const;
  /// elapsed / duration clamped to [0, 1].
  double progress(std::int64_t utime) const;
};

/// The outcome of plan().
struct Plan {
  std::int64_t request_id = 0;
  MissionKind kind = MissionKind::kStop;
  bool accepted = false;
  /// REJECTED: why, for a person. ACCEPTED: what will happen (e.g. "nothing to stop ...").
  std::string reason;
  /// The new trajectory when accepted with motion; empty for a rejection or an accepted no-op.
  std::optional<trajectory::PiecewisePolynomial> path;
  /// true: starts at rest at the reference and may start at any time (commit() starts it at the
  /// clock at commit time + kStartLead_us); false: starts at start_utime exactly (STOP).
  bool floating_start = true;
  std::int64_t start_utime = 0;
};

/// What observe() made of a POSE_ESTIMATE.
enum class ClockEvent {
  kOk = 0,
  kLate,    ///< older than the clock (by less than kClockResetThreshold_us): ignored
  kReset,   ///< the sensor clock went back: clock restarted, active trajectory dropped
};

class Planner {
 public:
  /// `first_trajectory_id`: the id of the first committed trajectory (then +1 each). A service
  /// passes the wall-clock time in us, so that the ids of a restarted planner stay above those of
  /// its previous run (a controller ignores a trajectory whose id it already has).
  /// Throws config::ConfigError for planner settings it cannot work with (see PathChecker;
  /// planner.segment_s, max_duration_s, max_waypoints > 0) and std::invalid_argument for
  /// first_trajectory_id <= 0.
  explicit Planner(const config::LcdrConfig& config, std::int64_t first_trajectory_id = 1);

  // ---- Inputs.

  /// A POSE_ESTIMATE: its sensor_utime advances the clock; its position is the reference when no
  /// trajectory is active, unless position_valid is false (health LOST).
  ClockEvent observe(std::int64_t sensor_utime, const Eigen::Vector3d& p_OM, bool position_valid);

  /// Builds and checks the trajectory for `request` from the current state. Never throws: every
  /// problem is a rejection with a reason.
  Plan plan(const MissionRequest& request);

  /// Makes an accepted plan with a path the active trajectory and returns it; returns nullptr
  /// (and changes nothing) for a rejected plan or an accepted no-op.
  const ActiveTrajectory* commit(const Plan& plan);

  /// plan() then commit().
  Plan handle(const MissionRequest& request);

  // ---- State.

  bool hasClock() const { return have_clock_; }
  /// The latest sensor_utime seen [us] (0 before the first estimate).
  std::int64_t now_utime() const { return now_utime_; }
  /// The latest committed trajectory (also once it has ended: its end point is the reference),
  /// or nullptr.
  const ActiveTrajectory* active() const { return active_ ? &*active_ : nullptr; }
  /// A trajectory is committed and has not ended at the current clock.
  bool running() const;
  /// The current reference p, v, a (see the file comment); nullopt when there is none.
  std::optional<trajectory::Sample> reference() const;

  const config::LcdrConfig& config() const { return config_; }
  PathChecker& checker() { return checker_; }

 private:
  Plan reject(const MissionRequest& r, std::string reason) const;
  Plan planMoveTo(const MissionRequest& r, const trajectory::Sample& ref, double v_lim);
  Plan planCircle(const MissionRequest& r, const trajectory::Sample& ref, double v_lim);
  Plan planWaypoints(const MissionRequest& r, const trajectory::Sample& ref, double v_lim);
  Plan planStop(const MissionRequest& r);
  /// Duration, segment count and PathChecker checks of a built path; fills `plan`.
  Plan finish(const MissionRequest& r, trajectory::PiecewisePolynomial path, const MotionLimits& limits,
              std::string description);
  std::string speedLimitProblem(const MissionRequest& r, double* v_lim) const;

  config::LcdrConfig config_;
  PathChecker checker_;
  bool have_clock_ = false;
  std::int64_t now_utime_ = 0;
  bool have_position_ = false;         // a POSE_ESTIMATE with a valid position has been seen
  bool position_valid_ = false;        // the latest one was valid (not LOST)
  Eigen::Vector3d estimate_p_OM_ = Eigen::Vector3d::Zero();
  std::optional<ActiveTrajectory> active_;
  std::int64_t next_trajectory_id_ = 1;
};

}  // namespace lcdr::planning
