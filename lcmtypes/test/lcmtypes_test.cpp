// Tests of the LCM contract (lcmtypes/*.lcm, lcdr/channels.h):
//  - every type: every field filled with a distinct value survives encode -> decode field by
//    field, re-encodes to the same bytes, and every truncated buffer fails to decode;
//  - a buffer of one type does not decode as another (fingerprint check);
//  - a negative array count is never accepted;
//  - publish / receive through lcm::LCM on the in-process "memq://" provider.

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <exception>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/run_marker_t.hpp"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/sim_disturbance_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/trajectory_segment_t.hpp"
#include "lcdr/trajectory_t.hpp"

namespace lcdr {
namespace {

// ---------------------------------------------------------------------------------------------
// Constants shared between types must agree.
static_assert(control_mode_t::MODE_DISABLED == cable_cmd_t::MODE_DISABLED);
static_assert(control_mode_t::MODE_HOLD == cable_cmd_t::MODE_HOLD);
static_assert(control_mode_t::MODE_TRACK == cable_cmd_t::MODE_TRACK);
static_assert(controller_status_t::MODE_DISABLED == cable_cmd_t::MODE_DISABLED);
static_assert(controller_status_t::MODE_HOLD == cable_cmd_t::MODE_HOLD);
static_assert(controller_status_t::MODE_TRACK == cable_cmd_t::MODE_TRACK);
static_assert(cable_state_t::ACT_DISABLED == cable_cmd_t::MODE_DISABLED);
static_assert(cable_state_t::ACT_HOLD == cable_cmd_t::MODE_HOLD);
static_assert(cable_state_t::ACT_TRACK == cable_cmd_t::MODE_TRACK);
static_assert(controller_status_t::SOLVE_OK == cable_cmd_t::SOLVE_OK);
static_assert(controller_status_t::SOLVE_SATURATED == cable_cmd_t::SOLVE_SATURATED);
static_assert(controller_status_t::SOLVE_INFEASIBLE == cable_cmd_t::SOLVE_INFEASIBLE);

// Channel names are their own spelling (what lcm-spy and lcm-logger show).
static_assert(std::string_view(channels::CABLE_STATE) == "CABLE_STATE");
static_assert(std::string_view(channels::CABLE_CMD) == "CABLE_CMD");
static_assert(std::string_view(channels::POSE_ESTIMATE) == "POSE_ESTIMATE");
static_assert(std::string_view(channels::TRAJECTORY) == "TRAJECTORY");
static_assert(std::string_view(channels::MISSION_REQUEST) == "MISSION_REQUEST");
static_assert(std::string_view(channels::PLANNER_STATUS) == "PLANNER_STATUS");
static_assert(std::string_view(channels::CONTROL_MODE) == "CONTROL_MODE");
static_assert(std::string_view(channels::CONTROLLER_STATUS) == "CONTROLLER_STATUS");
static_assert(std::string_view(channels::SIM_TRUTH) == "SIM_TRUTH");
static_assert(std::string_view(channels::SIM_DISTURBANCE) == "SIM_DISTURBANCE");
static_assert(std::string_view(channels::HEARTBEAT) == "HEARTBEAT");
static_assert(std::string_view(kDefaultLcmUrl) == "udpm://239.255.76.67:7667?ttl=0");
static_assert(std::string_view(channels::kDefaultLcmUrl) == kDefaultLcmUrl);

// ---------------------------------------------------------------------------------------------
// Distinct values: every call returns a value no earlier call returned, so a field swapped with
// another, dropped, or decoded from the wrong offset cannot compare equal by accident. Doubles
// have a fractional part so that an integer truncation shows too; all are exact in binary, so
// equality is exact.
class Distinct {
 public:
  double real() { return ++n_ + 0.25; }
  int64_t i64() { return 1'000'000'000'000LL + ++n_; }  // needs more than 32 bits
  int32_t i32() { return 100'000 + ++n_; }               // needs more than 16 bits
  std::string text() { return "text-" + std::to_string(++n_); }
  std::vector<double> reals(int n) {
    std::vector<double> v;
    for (int i = 0; i < n; ++i) v.push_back(real());
    return v;
  }
  template <std::size_t N>
  void fill(double (&a)[N]) {
    for (double& x : a) x = real();
  }

 private:
  int64_t n_ = 0;
};

template <std::size_t N>
void ExpectArrayEq(const double (&a)[N], const double (&b)[N], const char* what) {
  for (std::size_t i = 0; i < N; ++i) EXPECT_EQ(a[i], b[i]) << what << "[" << i << "]";
}

// ---------------------------------------------------------------------------------------------
// One filled message per type, and its field-by-field comparison.
// lcm-gen's C++ classes have no constructor: value-initialise them (T msg{}), or their scalar
// and fixed-array fields start indeterminate.

cable_state_t MakeCableState(Distinct& d) {
  cable_state_t m{};
  m.utime = d.i64();
  m.seq = d.i64();
  m.source = cable_state_t::SOURCE_GATEWAY;
  m.actuator_mode = cable_state_t::ACT_BRAKED;
  m.num_winches = 6;
  m.length_m = d.reals(6);
  m.speed_mps = d.reals(6);
  m.tension_n = d.reals(6);
  m.setpoint_tension_n = d.reals(6);
  m.fault = {cable_state_t::FAULT_ENCODER, cable_state_t::FAULT_OVERLOAD, cable_state_t::FAULT_DRIVE,
             cable_state_t::FAULT_WATCHDOG, cable_state_t::FAULT_BRAKED,
             cable_state_t::FAULT_COMMS | cable_state_t::FAULT_DRIVE | (1 << 30)};
  m.drive_state = {cable_state_t::DRIVE_NONE,         cable_state_t::DRIVE_SWITCH_ON_DISABLED,
                   cable_state_t::DRIVE_SWITCHED_ON,  cable_state_t::DRIVE_OPERATION_ENABLED,
                   cable_state_t::DRIVE_QUICK_STOP_ACTIVE, cable_state_t::DRIVE_FAULT};
  m.rejected_cmds = d.i32();
  m.missed_deadlines = d.i32();
  return m;
}

void ExpectFieldsEq(const cable_state_t& a, const cable_state_t& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.actuator_mode, b.actuator_mode);
  EXPECT_EQ(a.num_winches, b.num_winches);
  EXPECT_EQ(a.length_m, b.length_m);
  EXPECT_EQ(a.speed_mps, b.speed_mps);
  EXPECT_EQ(a.tension_n, b.tension_n);
  EXPECT_EQ(a.setpoint_tension_n, b.setpoint_tension_n);
  EXPECT_EQ(a.fault, b.fault);
  EXPECT_EQ(a.drive_state, b.drive_state);
  EXPECT_EQ(a.rejected_cmds, b.rejected_cmds);
  EXPECT_EQ(a.missed_deadlines, b.missed_deadlines);
}

cable_cmd_t MakeCableCmd(Distinct& d) {
  cable_cmd_t m{};
  m.utime = d.i64();
  m.seq = d.i64();
  m.sensor_utime = d.i64();
  m.mode = cable_cmd_t::MODE_TRACK;
  m.num_cables = 9;
  m.cable_tension_n = d.reals(9);
  m.num_winches = 6;
  m.winch_tension_n = d.reals(6);
  m.winch_speed_ff_mps = d.reals(6);
  m.winch_accel_ff_mps2 = d.reals(6);
  m.solve_status = cable_cmd_t::SOLVE_SATURATED;
  return m;
}

void ExpectFieldsEq(const cable_cmd_t& a, const cable_cmd_t& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.sensor_utime, b.sensor_utime);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.num_cables, b.num_cables);
  EXPECT_EQ(a.cable_tension_n, b.cable_tension_n);
  EXPECT_EQ(a.num_winches, b.num_winches);
  EXPECT_EQ(a.winch_tension_n, b.winch_tension_n);
  EXPECT_EQ(a.winch_speed_ff_mps, b.winch_speed_ff_mps);
  EXPECT_EQ(a.winch_accel_ff_mps2, b.winch_accel_ff_mps2);
  EXPECT_EQ(a.solve_status, b.solve_status);
}

pose_estimate_t MakePoseEstimate(Distinct& d) {
  pose_estimate_t m{};
  m.utime = d.i64();
  m.seq = d.i64();
  m.sensor_utime = d.i64();
  d.fill(m.position_m);
  d.fill(m.velocity_mps);
  for (auto& row : m.covariance_m2) d.fill(row);
  m.health = pose_estimate_t::HEALTH_DEGRADED;
  m.excluded_winch = 4;
  m.num_winches = 6;
  m.residual_m = d.reals(6);
  m.solver_iterations = d.i32();
  m.solve_time_us = d.real();
  return m;
}

void ExpectFieldsEq(const pose_estimate_t& a, const pose_estimate_t& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.sensor_utime, b.sensor_utime);
  ExpectArrayEq(a.position_m, b.position_m, "position_m");
  ExpectArrayEq(a.velocity_mps, b.velocity_mps, "velocity_mps");
  for (int r = 0; r < 3; ++r) ExpectArrayEq(a.covariance_m2[r], b.covariance_m2[r], "covariance_m2[r]");
  EXPECT_EQ(a.health, b.health);
  EXPECT_EQ(a.excluded_winch, b.excluded_winch);
  EXPECT_EQ(a.num_winches, b.num_winches);
  EXPECT_EQ(a.residual_m, b.residual_m);
  EXPECT_EQ(a.solver_iterations, b.solver_iterations);
  EXPECT_EQ(a.solve_time_us, b.solve_time_us);
}

trajectory_segment_t MakeTrajectorySegment(Distinct& d) {
  trajectory_segment_t s{};
  s.duration_s = d.real();
  for (auto& axis : s.coeffs) d.fill(axis);
  return s;
}

void ExpectFieldsEq(const trajectory_segment_t& a, const trajectory_segment_t& b) {
  EXPECT_EQ(a.duration_s, b.duration_s);
  for (int axis = 0; axis < 3; ++axis) ExpectArrayEq(a.coeffs[axis], b.coeffs[axis], "coeffs[axis]");
}

trajectory_t MakeTrajectory(Distinct& d) {
  trajectory_t m{};
  m.utime = d.i64();
  m.seq = d.i64();
  m.trajectory_id = d.i64();
  m.start_utime = d.i64();
  m.num_segments = 3;
  for (int k = 0; k < m.num_segments; ++k) m.segments.push_back(MakeTrajectorySegment(d));
  return m;
}

void ExpectFieldsEq(const trajectory_t& a, const trajectory_t& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.trajectory_id, b.trajectory_id);
  EXPECT_EQ(a.start_utime, b.start_utime);
  EXPECT_EQ(a.num_segments, b.num_segments);
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (std::size_t k = 0; k < a.segments.size(); ++k) {
    SCOPED_TRACE("segment " + std::to_string(k));
    ExpectFieldsEq(a.segments[k], b.segments[k]);
  }
}

mission_request_t MakeMissionRequest(Distinct& d) {
  mission_request_t m{};
  m.utime = d.i64();
  m.seq = d.i64();
  m.request_id = d.i64();
  m.kind = mission_request_t::KIND_WAYPOINTS;
  d.fill(m.target_m);
  d.fill(m.center_m);
  m.radius_m = d.real();
  m.duration_s = d.real();
  m.num_waypoints = 4;
  for (int i = 0; i < m.num_waypoints; ++i) m.waypoints_m.push_back(d.reals(3));
  m.max_speed_mps = d.real();
  return m;
}

void ExpectFieldsEq(const mission_request_t& a, const mission_request_t& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.request_id, b.request_id);
  EXPECT_EQ(a.kind, b.kind);
  ExpectArrayEq(a.target_m, b.target_m, "target_m");
  ExpectArrayEq(a.center_m, b.center_m, "center_m");
  EXPECT_EQ(a.radius_m, b.radius_m);
  EXPECT_EQ(a.duration_s, b.duration_s);
  EXPECT_EQ(a.num_waypoints, b.num_waypoints);
  EXPECT_EQ(a.waypoints_m, b.waypoints_m);
  EXPECT_EQ(a.max_speed_mps, b.max_speed_mps);
}

planner_status_t MakePlannerStatus(Distinct& d) {
  planner_status_t m{};
  m.utime = d.i64();
  m.seq = d.i64();
  m.request_id = d.i64();
  m.status = planner_status_t::STATUS_REJECTED;
  m.reason = d.text() + ": tension below t_min at t = 1.2 s";
  m.active_trajectory_id = d.i64();
  m.progress = 0.375;
  return m;
}

void ExpectFieldsEq(const planner_status_t& a, const planner_status_t& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.request_id, b.request_id);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.active_trajectory_id, b.active_trajectory_id);
  EXPECT_EQ(a.progress, b.progress);
}

control_mode_t MakeControlMode(Distinct& d) {
  control_mode_t m{};
  m.utime = d.i64();
  m.seq = d.i64();
  m.mode = control_mode_t::MODE_HOLD;
  m.reason = d.text() + " mission-cli: operator hold";
  return m;
}

void ExpectFieldsEq(const control_mode_t& a, const control_mode_t& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.reason, b.reason);
}

controller_status_t MakeControllerStatus(Distinct& d) {
  controller_status_t m{};
  m.utime = d.i64();
  m.seq = d.i64();
  m.sensor_utime = d.i64();
  m.mode = controller_status_t::MODE_TRACK;
  m.mode_reason = d.text();
  m.trajectory_id = d.i64();
  d.fill(m.desired_position_m);
  d.fill(m.estimated_position_m);
  d.fill(m.tracking_error_m);
  d.fill(m.integrator_ms);
  m.solve_status = controller_status_t::SOLVE_INFEASIBLE;
  m.min_tension_n = d.real();
  m.max_tension_n = d.real();
  m.solve_time_us = d.real();
  m.rejected_msgs = d.i32();
  m.stale_estimates = d.i32();
  return m;
}

void ExpectFieldsEq(const controller_status_t& a, const controller_status_t& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.sensor_utime, b.sensor_utime);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.mode_reason, b.mode_reason);
  EXPECT_EQ(a.trajectory_id, b.trajectory_id);
  ExpectArrayEq(a.desired_position_m, b.desired_position_m, "desired_position_m");
  ExpectArrayEq(a.estimated_position_m, b.estimated_position_m, "estimated_position_m");
  ExpectArrayEq(a.tracking_error_m, b.tracking_error_m, "tracking_error_m");
  ExpectArrayEq(a.integrator_ms, b.integrator_ms, "integrator_ms");
  EXPECT_EQ(a.solve_status, b.solve_status);
  EXPECT_EQ(a.min_tension_n, b.min_tension_n);
  EXPECT_EQ(a.max_tension_n, b.max_tension_n);
  EXPECT_EQ(a.solve_time_us, b.solve_time_us);
  EXPECT_EQ(a.rejected_msgs, b.rejected_msgs);
  EXPECT_EQ(a.stale_estimates, b.stale_estimates);
}

sim_truth_t MakeSimTruth(Distinct& d) {
  sim_truth_t m{};
  m.utime = d.i64();
  m.seq = d.i64();
  d.fill(m.position_m);
  d.fill(m.orientation_wxyz);
  d.fill(m.velocity_mps);
  d.fill(m.angular_velocity_radps);
  m.num_cables = 9;
  m.tension_n = d.reals(9);
  d.fill(m.external_force_n);
  d.fill(m.external_torque_nm);
  return m;
}

void ExpectFieldsEq(const sim_truth_t& a, const sim_truth_t& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.seq, b.seq);
  ExpectArrayEq(a.position_m, b.position_m, "position_m");
  ExpectArrayEq(a.orientation_wxyz, b.orientation_wxyz, "orientation_wxyz");
  ExpectArrayEq(a.velocity_mps, b.velocity_mps, "velocity_mps");
  ExpectArrayEq(a.angular_velocity_radps, b.angular_velocity_radps, "angular_velocity_radps");
  EXPECT_EQ(a.num_cables, b.num_cables);
  EXPECT_EQ(a.tension_n, b.tension_n);
  ExpectArrayEq(a.external_force_n, b.external_force_n, "external_force_n");
  ExpectArrayEq(a.external_torque_nm, b.external_torque_nm, "external_torque_nm");
}

sim_disturbance_t MakeSimDisturbance(Distinct& d) {
  sim_disturbance_t m{};
  m.utime = d.i64();
  m.seq = d.i64();
  m.start_utime = d.i64();
  m.duration_s = d.real();
  d.fill(m.force_n);
  d.fill(m.torque_nm);
  m.clear = true;
  return m;
}

void ExpectFieldsEq(const sim_disturbance_t& a, const sim_disturbance_t& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.start_utime, b.start_utime);
  EXPECT_EQ(a.duration_s, b.duration_s);
  ExpectArrayEq(a.force_n, b.force_n, "force_n");
  ExpectArrayEq(a.torque_nm, b.torque_nm, "torque_nm");
  EXPECT_EQ(a.clear, b.clear);
}

heartbeat_t MakeHeartbeat(Distinct& d) {
  heartbeat_t m{};
  m.utime = d.i64();
  m.seq = d.i64();
  m.name = d.text();
  m.pid = d.i32();
  m.state = heartbeat_t::STATE_DEGRADED;
  m.num_counters = 3;
  m.counter_names = {d.text(), d.text(), ""};  // an empty string is legal
  m.counter_values = {d.i64(), d.i64(), d.i64()};
  m.last_error = d.text();
  return m;
}

void ExpectFieldsEq(const heartbeat_t& a, const heartbeat_t& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.pid, b.pid);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.num_counters, b.num_counters);
  EXPECT_EQ(a.counter_names, b.counter_names);
  EXPECT_EQ(a.counter_values, b.counter_values);
  EXPECT_EQ(a.last_error, b.last_error);
}

// ---------------------------------------------------------------------------------------------
// Generic checks.

template <class T>
std::vector<uint8_t> Encode(const T& msg) {
  const int size = msg.getEncodedSize();
  std::vector<uint8_t> buf(static_cast<std::size_t>(size));
  EXPECT_EQ(msg.encode(buf.data(), 0, size), size);
  return buf;
}

// Encode, decode, compare field by field, re-encode to the same bytes; then every strict prefix
// (copied into a buffer of exactly that size) must fail to decode.
template <class T>
void CheckRoundTrip(const T& in) {
  const std::vector<uint8_t> bytes = Encode(in);
  const int size = static_cast<int>(bytes.size());

  T out{};
  ASSERT_EQ(out.decode(bytes.data(), 0, size), size);
  ExpectFieldsEq(in, out);
  EXPECT_EQ(Encode(out), bytes);

  for (int len = 0; len < size; ++len) {
    const std::vector<uint8_t> prefix(bytes.begin(), bytes.begin() + len);
    T truncated{};
    EXPECT_LT(truncated.decode(prefix.data(), 0, len), 0) << "decoded from " << len << " of " << size << " bytes";
  }
}

// A buffer of type A must not decode as type B: the 8-byte fingerprint comes first.
template <class A, class B>
void CheckRejectsOtherType(const A& msg) {
  const std::vector<uint8_t> bytes = Encode(msg);
  B other{};
  EXPECT_LT(other.decode(bytes.data(), 0, static_cast<int>(bytes.size())), 0);
}

TEST(LcmTypes, CableStateRoundTrip) { Distinct d; CheckRoundTrip(MakeCableState(d)); }
TEST(LcmTypes, CableCmdRoundTrip) { Distinct d; CheckRoundTrip(MakeCableCmd(d)); }
TEST(LcmTypes, PoseEstimateRoundTrip) { Distinct d; CheckRoundTrip(MakePoseEstimate(d)); }
TEST(LcmTypes, TrajectorySegmentRoundTrip) { Distinct d; CheckRoundTrip(MakeTrajectorySegment(d)); }
TEST(LcmTypes, TrajectoryRoundTrip) { Distinct d; CheckRoundTrip(MakeTrajectory(d)); }
TEST(LcmTypes, MissionRequestRoundTrip) { Distinct d; CheckRoundTrip(MakeMissionRequest(d)); }
TEST(LcmTypes, PlannerStatusRoundTrip) { Distinct d; CheckRoundTrip(MakePlannerStatus(d)); }
TEST(LcmTypes, ControlModeRoundTrip) { Distinct d; CheckRoundTrip(MakeControlMode(d)); }
TEST(LcmTypes, ControllerStatusRoundTrip) { Distinct d; CheckRoundTrip(MakeControllerStatus(d)); }
TEST(LcmTypes, SimTruthRoundTrip) { Distinct d; CheckRoundTrip(MakeSimTruth(d)); }
TEST(LcmTypes, SimDisturbanceRoundTrip) { Distinct d; CheckRoundTrip(MakeSimDisturbance(d)); }
TEST(LcmTypes, HeartbeatRoundTrip) { Distinct d; CheckRoundTrip(MakeHeartbeat(d)); }

// Empty variable-length arrays are legal on the wire (receivers reject them by count).
TEST(LcmTypes, EmptyArraysRoundTrip) {
  Distinct d;
  cable_state_t state = MakeCableState(d);
  state.num_winches = 0;
  state.length_m.clear();
  state.speed_mps.clear();
  state.tension_n.clear();
  state.setpoint_tension_n.clear();
  state.fault.clear();
  state.drive_state.clear();
  CheckRoundTrip(state);

  mission_request_t stop = MakeMissionRequest(d);
  stop.kind = mission_request_t::KIND_STOP;
  stop.num_waypoints = 0;
  stop.waypoints_m.clear();
  CheckRoundTrip(stop);
}

TEST(LcmTypes, FingerprintsAreDistinct) {
  const std::set<int64_t> hashes = {
      cable_cmd_t::getHash(),          cable_state_t::getHash(),        control_mode_t::getHash(),
      controller_status_t::getHash(),  heartbeat_t::getHash(),          mission_request_t::getHash(),
      planner_status_t::getHash(),     pose_estimate_t::getHash(),      sim_disturbance_t::getHash(),
      sim_truth_t::getHash(),          trajectory_segment_t::getHash(), trajectory_t::getHash(),
      run_marker_t::getHash()};
  EXPECT_EQ(hashes.size(), 13u);
}

TEST(LcmTypes, OtherTypeIsRejected) {
  Distinct d;
  CheckRejectsOtherType<cable_state_t, cable_cmd_t>(MakeCableState(d));
  CheckRejectsOtherType<cable_cmd_t, cable_state_t>(MakeCableCmd(d));
  CheckRejectsOtherType<control_mode_t, controller_status_t>(MakeControlMode(d));
  CheckRejectsOtherType<sim_truth_t, sim_disturbance_t>(MakeSimTruth(d));
}

// lcm-gen 1.3.1 resizes a std::vector to the received count before reading the elements, so a
// negative count makes decode() throw std::length_error instead of returning < 0. encode()
// refuses a negative count, but a buffer from elsewhere (another language, a corrupted log, a
// hostile sender) can carry one. Whichever decode() does, the message must not come out as
// decoded; receivers that decode raw buffers must also catch.
TEST(LcmTypes, NegativeCountIsNeverAccepted) {
  Distinct d;
  cable_state_t empty = MakeCableState(d);
  empty.num_winches = 0;
  empty.length_m.clear();
  empty.speed_mps.clear();
  empty.tension_n.clear();
  empty.fault.clear();
  empty.drive_state.clear();
  std::vector<uint8_t> bytes = Encode(empty);

  // Wire layout: fingerprint (8), utime (8), seq (8), source (1), actuator_mode (1), then
  // num_winches as a big-endian int16.
  const std::size_t kCountOffset = 8 + 8 + 8 + 1 + 1;
  ASSERT_EQ(bytes.size(), kCountOffset + 2 + 4 + 4);  // + rejected_cmds, missed_deadlines
  ASSERT_EQ(bytes[kCountOffset], 0);
  ASSERT_EQ(bytes[kCountOffset + 1], 0);
  bytes[kCountOffset] = 0xFF;  // num_winches = -1
  bytes[kCountOffset + 1] = 0xFF;

  cable_state_t out{};
  bool rejected = false;
  try {
    rejected = out.decode(bytes.data(), 0, static_cast<int>(bytes.size())) < 0;
  } catch (const std::exception&) {
    rejected = true;
  }
  EXPECT_TRUE(rejected);
}

// ---------------------------------------------------------------------------------------------
// Through lcm::LCM, in process: what is published on a channel arrives, intact, on that
// channel's subscriber only.

template <class T>
struct Inbox {
  void On(const lcm::ReceiveBuffer* /*rbuf*/, const std::string& channel, const T* msg) {
    received_on.push_back(channel);
    messages.push_back(*msg);
  }
  std::vector<std::string> received_on;
  std::vector<T> messages;
};

// Handles until `done()` or until no message arrives for 1 s.
template <class Done>
void HandleUntil(lcm::LCM& lcm, Done done) {
  while (!done()) {
    if (lcm.handleTimeout(1000) <= 0) return;
  }
}

TEST(LcmTypes, PublishAndReceiveOnMemq) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());

  Inbox<cable_state_t> states;
  Inbox<cable_cmd_t> cmds;
  Inbox<heartbeat_t> heartbeats;
  lcm.subscribe(channels::CABLE_STATE, &Inbox<cable_state_t>::On, &states);
  lcm.subscribe(channels::CABLE_CMD, &Inbox<cable_cmd_t>::On, &cmds);
  lcm.subscribe(channels::HEARTBEAT, &Inbox<heartbeat_t>::On, &heartbeats);

  Distinct d;
  const cable_state_t state = MakeCableState(d);
  const cable_cmd_t cmd = MakeCableCmd(d);
  const heartbeat_t heartbeat = MakeHeartbeat(d);
  ASSERT_EQ(lcm.publish(channels::CABLE_STATE, &state), 0);
  ASSERT_EQ(lcm.publish(channels::CABLE_CMD, &cmd), 0);
  ASSERT_EQ(lcm.publish(channels::HEARTBEAT, &heartbeat), 0);

  HandleUntil(lcm, [&] {
    return !states.messages.empty() && !cmds.messages.empty() && !heartbeats.messages.empty();
  });

  ASSERT_EQ(states.messages.size(), 1u);
  EXPECT_EQ(states.received_on[0], channels::CABLE_STATE);
  ExpectFieldsEq(state, states.messages[0]);

  ASSERT_EQ(cmds.messages.size(), 1u);
  EXPECT_EQ(cmds.received_on[0], channels::CABLE_CMD);
  ExpectFieldsEq(cmd, cmds.messages[0]);

  ASSERT_EQ(heartbeats.messages.size(), 1u);
  EXPECT_EQ(heartbeats.received_on[0], channels::HEARTBEAT);
  ExpectFieldsEq(heartbeat, heartbeats.messages[0]);
}

}  // namespace
}  // namespace lcdr
