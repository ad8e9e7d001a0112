#include "lcdr/contract/messages.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace lcdr::contract {
namespace {

bool finite3(const double v[3]) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

std::string num(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string vec(const double v[3]) { return "(" + num(v[0]) + ", " + num(v[1]) + ", " + num(v[2]) + ")"; }

bool insideBox(const double p[3], const Bounds& b) {
  for (int i = 0; i < 3; ++i) {
    if (!(p[i] >= b.box_min_m[i] && p[i] <= b.box_max_m[i])) return false;
  }
  return true;
}

bool plausibleSpeed(const double v[3]) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) <= kMaxPlausibleSpeedMps;
}

template <class T>
bool sized(const std::vector<T>& v, int n) {
  return static_cast<int>(v.size()) == n;
}

}  // namespace

Bounds boundsFor(const config::LcdrConfig& config) {
  Bounds b;
  const auto& cables = config.robot.cables;
  b.num_cables = static_cast<int>(cables.size());
  b.num_winches = static_cast<int>(config.robot.winches.size());
  b.workspace_min_m = config.limits.workspace_min_m;
  b.workspace_max_m = config.limits.workspace_max_m;
  b.box_min_m = config.limits.workspace_min_m - Eigen::Vector3d::Constant(kBoxMarginM);
  b.box_max_m = config.limits.workspace_max_m + Eigen::Vector3d::Constant(kBoxMarginM);
  b.t_max_n = config.limits.t_max_n;
  // The longest cable: over the corners of the widened box, for every cable.
  double longest = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) p[i] = ((corner >> i) & 1) ? b.box_max_m[i] : b.box_min_m[i];
    for (const auto& c : cables) longest = std::max(longest, (p + c.p_MB - c.p_OA).norm());
  }
  b.max_length_m = kMaxPlausibleLengthFactor * longest;
  b.max_winch_tension_n = Eigen::VectorXd::Zero(b.num_winches);
  for (const auto& c : cables) {
    if (c.winch >= 0 && c.winch < b.num_winches) b.max_winch_tension_n[c.winch] += config.limits.t_max_n;
  }
  b.max_winch_tension_n.array() += kTensionMarginN;
  return b;
}

CableStateCheck checkCableState(const cable_state_t& msg, const Bounds& b) {
  CableStateCheck c;
  const auto reject = [&c](const std::string& why) {
    c.error = "CABLE_STATE rejected: " + why;
    return c;
  };
  const int n = b.num_winches;
  if (msg.num_winches != n) {
    return reject("num_winches = " + std::to_string(msg.num_winches) + ", the robot has " + std::to_string(n));
  }
  if (!sized(msg.length_m, n) || !sized(msg.speed_mps, n) || !sized(msg.tension_n, n) ||
      !sized(msg.setpoint_tension_n, n) || !sized(msg.fault, n) || !sized(msg.drive_state, n)) {
    return reject("a per-winch array does not have num_winches entries");
  }
  if (msg.utime < 0) return reject("utime = " + std::to_string(msg.utime) + " is negative");
  if (msg.source != cable_state_t::SOURCE_SIMULATOR && msg.source != cable_state_t::SOURCE_GATEWAY &&
      msg.source != cable_state_t::SOURCE_REPLAY) {
    return reject("unknown source " + std::to_string(msg.source));
  }
  if (msg.actuator_mode < cable_state_t::ACT_DISABLED || msg.actuator_mode > cable_state_t::ACT_BRAKED) {
    return reject("unknown actuator_mode " + std::to_string(msg.actuator_mode));
  }
  if (msg.rejected_cmds < 0 || msg.missed_deadlines < 0) return reject("negative counters");
  constexpr std::int32_t kKnownFaults = cable_state_t::FAULT_ENCODER | cable_state_t::FAULT_OVERLOAD |
                                        cable_state_t::FAULT_DRIVE | cable_state_t::FAULT_WATCHDOG |
                                        cable_state_t::FAULT_BRAKED | cable_state_t::FAULT_COMMS;
  for (int w = 0; w < n; ++w) {
    const auto i = static_cast<std::size_t>(w);
    if ((msg.fault[i] & ~kKnownFaults) != 0) return reject("fault[" + std::to_string(w) + "] has unknown bits");
    if (msg.drive_state[i] < cable_state_t::DRIVE_NONE || msg.drive_state[i] > cable_state_t::DRIVE_FAULT) {
      return reject("unknown drive_state[" + std::to_string(w) + "] " + std::to_string(msg.drive_state[i]));
    }
    std::string why;
    if (msg.fault[i] & cable_state_t::FAULT_ENCODER) {
      why = "encoder fault flagged";
    } else if (!(std::isfinite(msg.length_m[i]) && msg.length_m[i] > 0.0 && msg.length_m[i] <= b.max_length_m)) {
      why = "length_m = " + num(msg.length_m[i]) + ", must be in (0, " + num(b.max_length_m) + "]";
    } else if (!(std::isfinite(msg.speed_mps[i]) && std::abs(msg.speed_mps[i]) <= kMaxPlausibleSpeedMps)) {
      why = "speed_mps = " + num(msg.speed_mps[i]) + ", must be within +-" + num(kMaxPlausibleSpeedMps);
    } else if (!plausibleWinchTension(msg.tension_n[i], b.max_winch_tension_n[w])) {
      why = "tension_n = " + num(msg.tension_n[i]) + ", must be in [0, " + num(b.max_winch_tension_n[w]) + "]";
    }
    if (!why.empty()) {
      if (c.bad_winches == 0) c.winch_problem = "winch " + std::to_string(w + 1) + ": " + why;
      c.bad_winches |= 1u << w;
    }
  }
  // Not one usable reading: nothing to learn from it, and nothing that should set a clock.
  if (n > 0 && c.bad_winches == (1u << n) - 1u) return reject("no winch has a usable reading (" + c.winch_problem + ")");
  // The setpoints are the actuator layer's own record, not a reading: a wrong one leaves the
  // velocity filter on the measured tensions alone, it never excludes a winch.
  c.setpoint_usable = n > 0;
  for (int w = 0; w < n; ++w) {
    const double t = msg.setpoint_tension_n[static_cast<std::size_t>(w)];
    if (!plausibleWinchTension(t, b.max_winch_tension_n[w])) {
      c.setpoint_problem = "winch " + std::to_string(w + 1) + ": setpoint_tension_n = " + num(t) + ", must be in [0, " +
                           num(b.max_winch_tension_n[w]) + "]";
      c.setpoint_usable = false;
      break;
    }
    if (!usableWinchSetpoint(t, b.max_winch_tension_n[w])) c.setpoint_usable = false;
  }
  return c;
}

std::string validatePoseEstimate(const pose_estimate_t& msg, const Bounds& b) {
  static const std::string p = "POSE_ESTIMATE rejected: ";   // static: a valid message allocates nothing here
  if (msg.health != pose_estimate_t::HEALTH_OK && msg.health != pose_estimate_t::HEALTH_DEGRADED &&
      msg.health != pose_estimate_t::HEALTH_LOST) {
    return p + "unknown health " + std::to_string(msg.health);
  }
  if (msg.sensor_utime < 0) return p + "sensor_utime is negative";
  if (msg.num_winches != b.num_winches || !sized(msg.residual_m, b.num_winches)) {
    return p + "num_winches = " + std::to_string(msg.num_winches) + ", the robot has " + std::to_string(b.num_winches);
  }
  if (msg.excluded_winch < -1 || msg.excluded_winch >= b.num_winches) {
    return p + "excluded_winch = " + std::to_string(msg.excluded_winch) + " is not a winch";
  }
  // A LOST estimate's position only repeats the last good one (zeros before any): finite, but
  // not necessarily in the box.
  const bool lost = msg.health == pose_estimate_t::HEALTH_LOST;
  if (!finite3(msg.position_m) || (!lost && !insideBox(msg.position_m, b))) {
    return p + "position_m = " + vec(msg.position_m) + " m is outside the workspace box (+" + num(kBoxMarginM) + " m)";
  }
  if (!finite3(msg.velocity_mps) || !plausibleSpeed(msg.velocity_mps)) {
    return p + "velocity_mps = " + vec(msg.velocity_mps) + " is not a plausible speed";
  }
  for (int i = 0; i < 3; ++i) {
    if (!finite3(msg.covariance_m2[i])) return p + "non-finite covariance";
  }
  for (double r : msg.residual_m) {
    if (!std::isfinite(r)) return p + "non-finite residual";
  }
  if (!std::isfinite(msg.solve_time_us)) return p + "non-finite solve_time_us";
  if (!(msg.compliance_scale >= 0.0 && msg.compliance_scale <= config::kMaxComplianceScale)) {
    return p + "compliance_scale = " + num(msg.compliance_scale) + " is not in [0, " + num(config::kMaxComplianceScale) + "]";
  }
  if (!(std::isfinite(msg.com_offset_m[0]) && std::isfinite(msg.com_offset_m[1]) &&
        std::hypot(msg.com_offset_m[0], msg.com_offset_m[1]) <= config::kMaxComOffsetM)) {
    return p + "com_offset_m = (" + num(msg.com_offset_m[0]) + ", " + num(msg.com_offset_m[1]) + ") m is not an offset within " +
           num(config::kMaxComOffsetM) + " m";
  }
  return "";
}

std::string validateControllerStatus(const controller_status_t& msg, const Bounds& b) {
  static const std::string p = "CONTROLLER_STATUS rejected: ";   // static: a valid message allocates nothing here
  if (msg.mode < controller_status_t::MODE_DISABLED || msg.mode > controller_status_t::MODE_TRACK) {
    return p + "unknown mode " + std::to_string(msg.mode);
  }
  if (msg.solve_status < controller_status_t::SOLVE_OK || msg.solve_status > controller_status_t::SOLVE_INFEASIBLE) {
    return p + "unknown solve_status " + std::to_string(msg.solve_status);
  }
  if (msg.feedback < controller_status_t::FEEDBACK_ESTIMATOR || msg.feedback > controller_status_t::FEEDBACK_EXTRAPOLATED) {
    return p + "unknown feedback " + std::to_string(msg.feedback);
  }
  if (msg.sensor_utime < 0 || msg.trajectory_id < 0) return p + "negative sensor_utime or trajectory_id";
  if (!finite3(msg.desired_position_m) || !finite3(msg.estimated_position_m) || !finite3(msg.tracking_error_m) ||
      !finite3(msg.integrator_ms)) {
    return p + "non-finite position, error or integrator";
  }
  if (!insideBox(msg.desired_position_m, b) || !insideBox(msg.estimated_position_m, b)) {
    return p + "a position is outside the workspace box";
  }
  const double cap = b.t_max_n + kTensionMarginN;
  if (!(std::isfinite(msg.min_tension_n) && std::isfinite(msg.max_tension_n) && msg.min_tension_n >= 0.0 &&
        msg.max_tension_n <= cap && msg.min_tension_n <= msg.max_tension_n)) {
    return p + "tensions [" + num(msg.min_tension_n) + ", " + num(msg.max_tension_n) + "] N are not within [0, " +
           num(cap) + "]";
  }
  if (!std::isfinite(msg.solve_time_us) || msg.rejected_msgs < 0 || msg.stale_estimates < 0) {
    return p + "bad solve time or counters";
  }
  return "";
}

std::string validatePlannerStatus(const planner_status_t& msg) {
  static const std::string p = "PLANNER_STATUS rejected: ";   // static: a valid message allocates nothing here
  if (msg.status < planner_status_t::STATUS_IDLE || msg.status > planner_status_t::STATUS_COMPLETED) {
    return p + "unknown status " + std::to_string(msg.status);
  }
  if (msg.request_id < 0 || msg.active_trajectory_id < 0) return p + "negative request or trajectory id";
  if (!(std::isfinite(msg.progress) && msg.progress >= 0.0 && msg.progress <= 1.0)) {
    return p + "progress = " + num(msg.progress) + ", must be in [0, 1]";
  }
  if (msg.reason.size() > 4096) return p + "reason too long";
  return "";
}

std::string trajectoryFromMessage(const trajectory_t& msg, trajectory::PiecewisePolynomial& out) {
  static const std::string p = "TRAJECTORY rejected: ";   // static: a valid message allocates nothing here
  if (msg.trajectory_id <= 0) return p + "trajectory_id must be > 0";
  if (msg.num_segments < 1 || static_cast<std::size_t>(msg.num_segments) > trajectory::PiecewisePolynomial::kMaxSegments ||
      static_cast<std::size_t>(msg.num_segments) != msg.segments.size()) {
    return p + "num_segments = " + std::to_string(msg.num_segments) + " is not usable";
  }
  std::vector<trajectory::Segment> segments(msg.segments.size());
  for (std::size_t k = 0; k < msg.segments.size(); ++k) {
    segments[k].duration_s = msg.segments[k].duration_s;
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 6; ++i) segments[k].coeffs[j][i] = msg.segments[k].coeffs[j][i];
    }
  }
  trajectory::PiecewisePolynomial path(std::move(segments));
  const std::string problem = path.validate();
  if (!problem.empty()) return p + problem;
  out = std::move(path);
  return "";
}

std::string trajectoryFromMessage(const trajectory_t& msg, const Bounds& b, trajectory::PiecewisePolynomial& out) {
  static const std::string p = "TRAJECTORY rejected: ";   // static: a valid message allocates nothing here
  trajectory::PiecewisePolynomial path;
  if (std::string why = trajectoryFromMessage(msg, path); !why.empty()) return why;
  // The planner checked the path; every receiver still refuses one that leaves the box.
  const Eigen::Vector3d lo = b.workspace_min_m - Eigen::Vector3d::Constant(kTrajectoryBoxSlackM);
  const Eigen::Vector3d hi = b.workspace_max_m + Eigen::Vector3d::Constant(kTrajectoryBoxSlackM);
  constexpr int kSamples = 200;
  for (int i = 0; i <= kSamples; ++i) {
    const Eigen::Vector3d q = path.evaluate(path.duration_s() * i / kSamples).p_OM;
    if ((q.array() < lo.array()).any() || (q.array() > hi.array()).any()) {
      const double v[3] = {q.x(), q.y(), q.z()};
      return p + "it leaves the workspace box at " + vec(v) + " m";
    }
  }
  out = std::move(path);
  return "";
}

trajectory_t trajectoryToMessage(const trajectory::PiecewisePolynomial& path, std::int64_t trajectory_id,
                                 std::int64_t start_utime, std::int64_t utime) {
  trajectory_t msg{};
  msg.utime = utime;
  msg.trajectory_id = trajectory_id;
  msg.start_utime = start_utime;
  msg.num_segments = static_cast<std::int16_t>(path.numSegments());
  msg.segments.resize(path.numSegments());
  for (std::size_t k = 0; k < path.numSegments(); ++k) {
    const trajectory::Segment& seg = path.segments()[k];
    trajectory_segment_t& out = msg.segments[k];
    out.duration_s = seg.duration_s;
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 6; ++i) out.coeffs[j][i] = seg.coeffs[j][i];
    }
  }
  return msg;
}

std::string validateSimTruth(const sim_truth_t& msg) {
  static const std::string p = "SIM_TRUTH rejected: ";   // static: a valid message allocates nothing here
  if (msg.utime < 0) return p + "utime is negative";
  if (msg.num_cables < 1 || static_cast<std::size_t>(msg.num_cables) != msg.tension_n.size() || msg.num_cables > 64) {
    return p + "num_cables = " + std::to_string(msg.num_cables) + " is not usable";
  }
  for (double t : msg.tension_n) {
    if (!(std::isfinite(t) && t >= 0.0 && t <= 1e6)) return p + "tension " + num(t) + " N is not in [0, 1e6]";
  }
  const double r2 = msg.position_m[0] * msg.position_m[0] + msg.position_m[1] * msg.position_m[1] +
                    msg.position_m[2] * msg.position_m[2];
  if (!finite3(msg.position_m) || !(r2 <= 100.0)) return p + "position " + vec(msg.position_m) + " m is not plausible";
  if (!finite3(msg.velocity_mps) || !finite3(msg.angular_velocity_radps) || !finite3(msg.external_force_n) ||
      !finite3(msg.external_torque_nm)) {
    return p + "non-finite velocity or external wrench";
  }
  for (double q : msg.orientation_wxyz) {
    if (!std::isfinite(q)) return p + "non-finite orientation";
  }
  return "";
}

std::string validateHeartbeat(const heartbeat_t& msg) {
  static const std::string p = "HEARTBEAT rejected: ";   // static: a valid message allocates nothing here
  // Quoted and cut short for the message: what a peer sent is not trusted.
  const auto quoted = [](const std::string& text) {
    return "'" + printableText(text.substr(0, 40)) + (text.size() > 40 ? "...'" : "'");
  };
  if (msg.state < heartbeat_t::STATE_STARTING || msg.state > heartbeat_t::STATE_STOPPING) {
    return p + "state " + std::to_string(msg.state) + " is not one of 0..4 (STATE_*)";
  }
  if (msg.pid <= 0) return p + "pid " + std::to_string(msg.pid) + " is not > 0";
  if (!processName(msg.name)) {
    return p + "name " + quoted(msg.name) + " is not [A-Za-z0-9][A-Za-z0-9_.-]* (at most 64)";
  }
  if (!printableWord(msg.host, 255)) return p + "host " + quoted(msg.host) + " is empty or not printable ASCII";
  // "<boot id>:<pid>:<start>" (lcmio::makeInstanceId): the pid inside must be the sender's.
  const std::string& id = msg.instance_id;
  const auto a = id.find(':');
  const auto b = a == std::string::npos ? a : id.find(':', a + 1);
  if (!printableWord(id, 128) || b == std::string::npos || a == 0 || b + 1 >= id.size() ||
      id.substr(a + 1, b - a - 1) != std::to_string(msg.pid)) {
    return p + "instance_id " + quoted(id) + " is not '<boot id>:" + std::to_string(msg.pid) + ":<start>'";
  }
  if (msg.num_counters < 0 || static_cast<std::size_t>(msg.num_counters) > kMaxCounters ||
      !sized(msg.counter_names, msg.num_counters) || !sized(msg.counter_values, msg.num_counters)) {
    return p + "num_counters " + std::to_string(msg.num_counters) + " does not match its arrays (at most " +
           std::to_string(kMaxCounters) + ")";
  }
  return "";
}

const char* heartbeatStateName(int state) {
  switch (state) {
    case heartbeat_t::STATE_STARTING: return "STARTING";
    case heartbeat_t::STATE_RUNNING: return "RUNNING";
    case heartbeat_t::STATE_DEGRADED: return "DEGRADED";
    case heartbeat_t::STATE_FAULT: return "FAULT";
    case heartbeat_t::STATE_STOPPING: return "STOPPING";
    default: return "UNKNOWN";
  }
}

const char* feedbackName(int feedback) {
  switch (feedback) {
    case controller_status_t::FEEDBACK_ESTIMATOR: return "estimator";
    case controller_status_t::FEEDBACK_KINEMATICS: return "own kinematics";
    case controller_status_t::FEEDBACK_EXTRAPOLATED: return "extrapolated";
    default: return "unknown";
  }
}

bool processName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool alnum = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    if (!alnum && (i == 0 || (c != '_' && c != '-' && c != '.'))) return false;
  }
  return true;
}

bool printableWord(const std::string& text, std::size_t max_length) {
  if (text.empty() || text.size() > max_length) return false;
  for (const char c : text) {
    if (c <= ' ' || c > '~') return false;
  }
  return true;
}

std::string printableText(const std::string& text) {
  std::string out;
  out.reserve(std::min(text.size(), kMaxTextLength));
  for (unsigned char ch : text) {
    if (out.size() >= kMaxTextLength) break;
    if (ch < 0x20 || ch > 0x7e) {
      out.push_back('?');
    } else if (ch == '"' || ch == '\\' || ch == '`' || ch == '|' || ch == '$' || ch == '\'') {
      out.push_back('_');
    } else {
      out.push_back(static_cast<char>(ch));
    }
  }
  return out;
}

SampleClock::SampleClock(std::int64_t max_forward_jump_us, int resync_after)
    : max_jump_us_(max_forward_jump_us), resync_after_(resync_after) {}

SampleClock::Verdict SampleClock::offer(std::int64_t utime, std::int64_t seq) {
  const auto inLine = [this](std::int64_t t, std::int64_t n, std::int64_t t0, std::int64_t n0) {
    return t > t0 && t - t0 <= max_jump_us_ && n > n0 && n - n0 <= kMaxSeqGap;
  };
  if (!started_) {
    started_ = true;
    newest_ = utime;
    newest_seq_ = seq;
    return Verdict::kAccepted;
  }
  if (utime == newest_ && seq > newest_seq_ && seq - newest_seq_ <= kMaxSeqGap) {
    newest_seq_ = seq;
    return Verdict::kRepeat;
  }
  if (inLine(utime, seq, newest_, newest_seq_)) {
    newest_ = utime;
    newest_seq_ = seq;
    candidate_count_ = 0;
    return Verdict::kAccepted;
  }
  // Out of line: a forgery, a corrupt datagram, or a publisher that restarted. Only a steady
  // stream of its own moves the clock.
  ++rejected_;
  // A re-send (the same time, a newer seq: the lockstep simulator repeats an unanswered sample)
  // counts as in line too, so a restarted lockstep publisher is followed as well.
  const bool resend = utime == candidate_last_ && seq > candidate_seq_ && seq - candidate_seq_ <= kMaxSeqGap;
  if (candidate_count_ > 0 && (resend || inLine(utime, seq, candidate_last_, candidate_seq_))) {
    ++candidate_count_;
  } else {
    candidate_count_ = 1;
  }
  candidate_last_ = utime;
  candidate_seq_ = seq;
  if (candidate_count_ >= resync_after_) {
    newest_ = utime;
    newest_seq_ = seq;
    candidate_count_ = 0;
    ++resyncs_;
    return Verdict::kAccepted;
  }
  return Verdict::kRejected;
}

SampleClock sensorClock() { return SampleClock(1'000'000, 20); }

}  // namespace lcdr::contract
