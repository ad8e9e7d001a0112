// The message contract of docs/architecture.md, written once: every process that reads a message
// of the bus checks it here, with the same rules, before it acts on it. A check returns an empty
// string when the message is usable, else the reason ("POSE_ESTIMATE rejected: position_m = ...");
// the caller counts and reports the rejection and keeps running.
//
// Beyond sizes, enums and finiteness, the checks are plausibility bounds of the robot:
//   - positions inside the workspace box widened by kBoxMarginM (an estimate may stray a little
//     outside the box the planner keeps paths in; anything further is not this robot),
//   - speeds below kMaxPlausibleSpeedMps, tensions within [0, n_k t_max] per winch (plus a
//     measurement margin),
//   - cable lengths within kMaxPlausibleLengthFactor times the longest cable of the box,
//   - time: SampleClock (below) for every stream keyed on the sensor clock.
// Strings from the bus are never trusted: printableText() makes one safe for a log line, a file
// name part, a JSON string, a markdown table or a gnuplot title.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/config/config.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/trajectory/piecewise_polynomial.h"
#include "lcdr/trajectory_t.hpp"

namespace lcdr::contract {

inline constexpr double kBoxMarginM = 0.10;              // plausibility margin around the workspace box
inline constexpr double kMaxPlausibleSpeedMps = 10.0;    // no LCDR cable or platform moves this fast
inline constexpr double kTensionMarginN = 50.0;          // measured tension may overshoot its cap this much
inline constexpr double kMaxPlausibleLengthFactor = 2.0; // times the longest cable of the workspace box
inline constexpr std::size_t kMaxTextLength = 200;       // longest bus string kept (names, reasons)
inline constexpr std::size_t kMaxCounters = 256;         // HEARTBEAT counters

/// Geometry and limits the checks need, derived once from the config.
struct Bounds {
  Eigen::Vector3d workspace_min_m = Eigen::Vector3d::Zero();   ///< limits.workspace_*: the box paths keep to
  Eigen::Vector3d workspace_max_m = Eigen::Vector3d::Zero();
  int num_winches = 0;
  int num_cables = 0;
  Eigen::Vector3d box_min_m = Eigen::Vector3d::Zero();   ///< workspace box widened by kBoxMarginM
  Eigen::Vector3d box_max_m = Eigen::Vector3d::Zero();
  double max_length_m = 0.0;                             ///< longest plausible cable
  Eigen::VectorXd max_winch_tension_n;                   ///< n_k t_max + kTensionMarginN per winch
  double t_max_n = 0.0;
};
Bounds boundsFor(const config::LcdrConfig& config);

/// A winch tension (measured, or a setpoint) any reader of CABLE_STATE accepts: finite and in
/// [0, max_winch_n] (Bounds::max_winch_tension_n of its winch).
inline bool plausibleWinchTension(double t_n, double max_winch_n) {
  return std::isfinite(t_n) && t_n >= 0.0 && t_n <= max_winch_n;
}

/// A winch's tension setpoint that can drive the velocity filter: plausible and > 0 (0 means
/// nothing sets that winch's tension, a brake holds it).
inline bool usableWinchSetpoint(double t_n, double max_winch_n) {
  return t_n > 0.0 && plausibleWinchTension(t_n, max_winch_n);
}

/// Per-winch readings of a CABLE_STATE that cannot be used (bit w = winch w); the sample itself
/// is usable (structure and enums are right, and at least one reading is; a sample with none is
/// rejected whole). One policy for every reader: a bad reading
/// excludes its winch (the estimator reports DEGRADED), it never drops the whole sample.
struct CableStateCheck {
  std::string error;               ///< non-empty: reject the whole message
  std::uint32_t bad_winches = 0;   ///< encoder flagged (FAULT_ENCODER) or length/speed/tension implausible
  std::string winch_problem;       ///< why the first bad winch is bad, for the report
  /// setpoint_tension_n can drive the velocity filter: every winch's setpoint finite, > 0 and
  /// within max_winch_tension_n (0 means nothing sets that winch's tension: not usable, no problem).
  bool setpoint_usable = false;
  std::string setpoint_problem;    ///< non-empty: a setpoint no actuator layer can have applied
  bool ok() const { return error.empty(); }
};
CableStateCheck checkCableState(const cable_state_t& msg, const Bounds& bounds);

std::string validatePoseEstimate(const pose_estimate_t& msg, const Bounds& bounds);
std::string validateControllerStatus(const controller_status_t& msg, const Bounds& bounds);
std::string validatePlannerStatus(const planner_status_t& msg);
/// TRAJECTORY -> PiecewisePolynomial, for every receiver: trajectory_id > 0, a usable
/// segment count, continuity to acceleration (PiecewisePolynomial::validate), and the path
/// inside the workspace box (with kTrajectoryBoxSlackM, sampled 200 times). Returns "" and
/// fills `out`, or the reason.
inline constexpr double kTrajectoryBoxSlackM = 0.01;
std::string trajectoryFromMessage(const trajectory_t& msg, const Bounds& bounds, trajectory::PiecewisePolynomial& out);
/// The same without the box check, for a reader that has no robot config (a log's analysis).
std::string trajectoryFromMessage(const trajectory_t& msg, trajectory::PiecewisePolynomial& out);
/// PiecewisePolynomial -> TRAJECTORY (seq 0). The inverse of trajectoryFromMessage.
trajectory_t trajectoryToMessage(const trajectory::PiecewisePolynomial& path, std::int64_t trajectory_id,
                                 std::int64_t start_utime, std::int64_t utime);

/// SIM_TRUTH (tools and tests only): utime >= 0, 9 finite tensions in [0, 1e6] N, a finite pose
/// within 10 m of O, finite velocities and external wrench. (Physically implausible truth is the
/// simulator's business; this rejects what no simulator sends.)
std::string validateSimTruth(const sim_truth_t& msg);

/// HEARTBEAT (every reader: the launcher's supervision and --status, the DDS bridge, lcdr-run,
/// the run log): state one of STATE_*, pid > 0, a process name (processName), a host that is a
/// printableWord of at most 255, an instance id "<boot id>:<pid>:<start>" with the sender's pid
/// (lcmio::makeInstanceId), counter arrays of num_counters (at most kMaxCounters) each. A spoofed
/// or garbled HEARTBEAT is rejected, never matched to a process.
std::string validateHeartbeat(const heartbeat_t& msg);

/// heartbeat_t::STATE_* by name: "STARTING", "RUNNING", "DEGRADED", "FAULT", "STOPPING"; else
/// "UNKNOWN" (a validated HEARTBEAT never has another).
const char* heartbeatStateName(int state);

/// controller_status_t::FEEDBACK_* by name: "estimator", "own kinematics", "extrapolated"; else
/// "unknown" (a validated CONTROLLER_STATUS never has another).
const char* feedbackName(int feedback);

/// A process name: [A-Za-z0-9][A-Za-z0-9_.-]*, at most 64 characters (safe in a shell, a file
/// name and a report).
bool processName(const std::string& name);

/// Non-empty, at most max_length, printable ASCII without blanks.
bool printableWord(const std::string& text, std::size_t max_length);

/// `text` with every byte outside printable ASCII replaced by '?', the characters that
/// carry meaning in JSON, markdown tables, gnuplot strings and shells (" \ ` | $ ' and
/// control characters) replaced by '_', and cut to kMaxTextLength.
std::string printableText(const std::string& text);

/// The sensor clock as one reader sees it: a stream of sample times (CABLE_STATE utime, or the
/// sensor_utime of what answers it) that must be monotonic and must not jump far, from one
/// publisher whose message counter (seq) counts up.
///
///   - The first sample sets the clock.
///   - A sample older than the newest accepted one, more than max_forward_jump_us newer, or whose
///     seq does not follow the newest accepted one's (by 1 .. kMaxSeqGap: lost datagrams leave
///     gaps) is rejected, never adopted as the clock: a forged or corrupt datagram cannot move
///     it, nor can a sample of a second publisher.
///   - A repeat (the same utime with a newer seq: a re-send) is kRepeat.
///   - A publisher that really restarted (its clock and seq went back to 0) sends a steady
///     stream: `resync_after` consecutive rejected samples that are themselves in line (time
///     and seq, or re-sends of one sample) re-seat the clock on them.
class SampleClock {
 public:
  enum class Verdict { kAccepted, kRepeat, kRejected };

  static constexpr std::int64_t kMaxSeqGap = 10000;

  SampleClock(std::int64_t max_forward_jump_us, int resync_after);

  /// Judges sample time `utime` with its publisher's message counter `seq`.
  Verdict offer(std::int64_t utime, std::int64_t seq);

  bool started() const { return started_; }
  std::int64_t now() const { return newest_; }
  std::int64_t rejected() const { return rejected_; }
  std::int64_t resyncs() const { return resyncs_; }

 private:
  std::int64_t max_jump_us_;
  int resync_after_;
  bool started_ = false;
  std::int64_t newest_ = 0;
  std::int64_t newest_seq_ = 0;
  // Candidate new clock while samples are rejected.
  int candidate_count_ = 0;
  std::int64_t candidate_last_ = 0, candidate_seq_ = 0;
  std::int64_t rejected_ = 0, resyncs_ = 0;
};

/// A SampleClock for CABLE_STATE streams: jumps up to 1 s of sensor time (a stalled publisher
/// catching up), re-seated after 20 consistent samples (a restarted simulator or gateway).
SampleClock sensorClock();

}  // namespace lcdr::contract
