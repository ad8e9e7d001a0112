#include "lcdr/contract/messages.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "lcdr/testing/messages.h"

namespace lcdr::contract {
namespace {

const config::LcdrConfig& cfg() {
  static const config::LcdrConfig c = config::loadConfig(LCDR_DEFAULT_CONFIG);
  return c;
}

cable_state_t goodState() {
  cable_state_t m{};
  m.utime = 1000;
  m.source = cable_state_t::SOURCE_SIMULATOR;
  m.actuator_mode = cable_state_t::ACT_TRACK;
  m.num_winches = 6;
  m.length_m.assign(6, 0.6);
  m.speed_mps.assign(6, 0.0);
  m.tension_n.assign(6, 40.0);
  m.setpoint_tension_n.assign(6, 40.0);
  m.fault.assign(6, 0);
  m.drive_state.assign(6, cable_state_t::DRIVE_NONE);
  return m;
}

pose_estimate_t goodEstimate() { return testing::poseEstimateAt(1000, Eigen::Vector3d(0.0, 0.0, -0.4)); }

TEST(CableState, GoodSampleHasNoBadWinch) {
  const CableStateCheck c = checkCableState(goodState(), boundsFor(cfg()));
  EXPECT_TRUE(c.ok()) << c.error;
  EXPECT_EQ(c.bad_winches, 0u);
  EXPECT_TRUE(c.setpoint_usable);
  EXPECT_EQ(c.setpoint_problem, "");
}

TEST(CableState, StructuralProblemsRejectTheSample) {
  const Bounds b = boundsFor(cfg());
  auto expectRejected = [&](cable_state_t m, const char* what) {
    EXPECT_FALSE(checkCableState(m, b).ok()) << what;
  };
  cable_state_t m = goodState();
  m.num_winches = 100;
  expectRejected(m, "num_winches 100");
  m = goodState();
  m.tension_n.resize(5);
  expectRejected(m, "short array");
  m = goodState();
  m.setpoint_tension_n.resize(5);
  expectRejected(m, "short setpoint array");
  m = goodState();
  m.source = 9;
  expectRejected(m, "unknown source");
  m = goodState();
  m.actuator_mode = 7;
  expectRejected(m, "unknown mode");
  m = goodState();
  m.fault[2] = 1 << 20;
  expectRejected(m, "unknown fault bit");
  m = goodState();
  m.drive_state[1] = 42;
  expectRejected(m, "unknown drive state");
  m = goodState();
  m.utime = -5;
  expectRejected(m, "negative time");
}

TEST(CableState, BadReadingsExcludeTheirWinchOnly) {
  const Bounds b = boundsFor(cfg());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    int winch;
    double length, speed, tension;
    std::int32_t fault;
  };
  const Case cases[] = {{0, nan, 0, 40, 0},   {1, -0.1, 0, 40, 0}, {2, 1e9, 0, 40, 0},
                        {3, 0.6, 1e3, 40, 0}, {4, 0.6, 0, -3, 0},  {5, 0.6, 0, 1e7, 0},
                        {2, 0.6, 0, 40, cable_state_t::FAULT_ENCODER}};
  for (const Case& k : cases) {
    cable_state_t m = goodState();
    const auto i = static_cast<std::size_t>(k.winch);
    m.length_m[i] = k.length;
    m.speed_mps[i] = k.speed;
    m.tension_n[i] = k.tension;
    m.fault[i] = k.fault;
    const CableStateCheck c = checkCableState(m, b);
    EXPECT_TRUE(c.ok()) << c.error;
    EXPECT_EQ(c.bad_winches, 1u << k.winch) << "winch " << k.winch;
    EXPECT_NE(c.winch_problem.find("winch " + std::to_string(k.winch + 1)), std::string::npos) << c.winch_problem;
  }
}

// The setpoints are the actuator layer's record: a wrong one never rejects the sample or
// excludes a winch, it only keeps them from the velocity filter (and says why).
TEST(CableState, SetpointsAreUsableOnlyWhenEveryWinchHasAPlausibleOne) {
  const Bounds b = boundsFor(cfg());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const double bad : {nan, -1.0, 1e7, std::numeric_limits<double>::infinity()}) {
    cable_state_t m = goodState();
    m.setpoint_tension_n[4] = bad;
    const CableStateCheck c = checkCableState(m, b);
    EXPECT_TRUE(c.ok()) << c.error;
    EXPECT_EQ(c.bad_winches, 0u);
    EXPECT_FALSE(c.setpoint_usable) << bad;
    EXPECT_NE(c.setpoint_problem.find("winch 5: setpoint_tension_n"), std::string::npos) << c.setpoint_problem;
  }
  // 0: nothing sets that winch's tension (a brake): not usable, and nothing wrong.
  cable_state_t m = goodState();
  m.setpoint_tension_n[0] = 0.0;
  const CableStateCheck c = checkCableState(m, b);
  EXPECT_FALSE(c.setpoint_usable);
  EXPECT_EQ(c.setpoint_problem, "");
  m.setpoint_tension_n[0] = b.max_winch_tension_n[0];
  EXPECT_TRUE(checkCableState(m, b).setpoint_usable);
}

TEST(CableState, ASampleWithNoUsableReadingIsRejected) {
  cable_state_t m = goodState();
  for (double& l : m.length_m) l = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(checkCableState(m, boundsFor(cfg())).ok());
}

TEST(SampleClock, ARestartedLockstepPublisherRepeatingOneSampleIsFollowed) {
  SampleClock clock(1'000'000, 20);
  clock.offer(57'000'000, 0);   // a bogus first sample took the clock
  std::int64_t seq = 0;
  int rejected = 0;
  for (int k = 0; k < 30 && clock.now() != 0; ++k) {   // the real sample 0, re-sent every 50 ms
    if (clock.offer(0, seq++) == SampleClock::Verdict::kRejected) ++rejected;
  }
  EXPECT_EQ(clock.now(), 0);
  EXPECT_EQ(rejected, 19);
}

TEST(PoseEstimate, AbsurdButWellFormedEstimatesAreRejected) {
  const Bounds b = boundsFor(cfg());
  EXPECT_EQ(validatePoseEstimate(goodEstimate(), b), "");
  pose_estimate_t m = goodEstimate();
  m.position_m[0] = 1e9;
  EXPECT_NE(validatePoseEstimate(m, b), "");
  m = goodEstimate();
  m.position_m[2] = -1e300;
  EXPECT_NE(validatePoseEstimate(m, b), "");
  m = goodEstimate();
  m.num_winches = 7;
  m.residual_m.assign(7, 0.0);
  EXPECT_NE(validatePoseEstimate(m, b), "");
  m = goodEstimate();
  m.excluded_winch = 99;
  EXPECT_NE(validatePoseEstimate(m, b), "");
  m = goodEstimate();
  m.velocity_mps[1] = 50.0;
  EXPECT_NE(validatePoseEstimate(m, b), "");
  m = goodEstimate();
  m.health = 3;
  EXPECT_NE(validatePoseEstimate(m, b), "");
  m = goodEstimate();
  m.covariance_m2[1][2] = std::numeric_limits<double>::infinity();
  EXPECT_NE(validatePoseEstimate(m, b), "");
  // LOST before any fix: the position is zeros, outside the box, and means nothing: accepted.
  m = goodEstimate();
  m.health = pose_estimate_t::HEALTH_LOST;
  m.position_m[2] = 0.0;
  EXPECT_EQ(validatePoseEstimate(m, b), "");
  m.position_m[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validatePoseEstimate(m, b), "");
  // The identified model: a compliance scale of 0 (not identified) or in (0, 100]; a centre-of-
  // mass offset within 50 mm.
  for (double c : {0.0, 0.3, 2.0, 100.0}) {
    m = goodEstimate();
    m.compliance_scale = c;
    EXPECT_EQ(validatePoseEstimate(m, b), "") << c;
  }
  for (double c : {-0.5, 101.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    m = goodEstimate();
    m.compliance_scale = c;
    EXPECT_NE(validatePoseEstimate(m, b).find("compliance_scale"), std::string::npos) << c;
  }
  m = goodEstimate();
  m.com_offset_m[0] = 0.04;
  m.com_offset_m[1] = -0.02;
  EXPECT_EQ(validatePoseEstimate(m, b), "");
  m.com_offset_m[1] = -0.04;
  EXPECT_NE(validatePoseEstimate(m, b).find("com_offset_m"), std::string::npos);
  m.com_offset_m[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validatePoseEstimate(m, b).find("com_offset_m"), std::string::npos);
}

TEST(PlannerAndControllerStatus, EnumsRangesAndProgress) {
  planner_status_t p{};
  p.status = planner_status_t::STATUS_ACTIVE;
  p.progress = 0.5;
  EXPECT_EQ(validatePlannerStatus(p), "");
  p.progress = 1.5;
  EXPECT_NE(validatePlannerStatus(p), "");
  p.progress = 0.5;
  p.status = 17;
  EXPECT_NE(validatePlannerStatus(p), "");

  const Bounds b = boundsFor(cfg());
  controller_status_t c{};
  c.mode = controller_status_t::MODE_TRACK;
  c.desired_position_m[2] = c.estimated_position_m[2] = -0.4;
  c.min_tension_n = 20.0;
  c.max_tension_n = 60.0;
  EXPECT_EQ(validateControllerStatus(c, b), "");
  c.solve_status = 5;
  EXPECT_NE(validateControllerStatus(c, b), "");
  c.solve_status = 0;
  c.max_tension_n = 1e9;
  EXPECT_NE(validateControllerStatus(c, b), "");
}

TEST(Heartbeat, StateNames) {
  EXPECT_STREQ(heartbeatStateName(heartbeat_t::STATE_STARTING), "STARTING");
  EXPECT_STREQ(heartbeatStateName(heartbeat_t::STATE_RUNNING), "RUNNING");
  EXPECT_STREQ(heartbeatStateName(heartbeat_t::STATE_DEGRADED), "DEGRADED");
  EXPECT_STREQ(heartbeatStateName(heartbeat_t::STATE_FAULT), "FAULT");
  EXPECT_STREQ(heartbeatStateName(heartbeat_t::STATE_STOPPING), "STOPPING");
  EXPECT_STREQ(heartbeatStateName(9), "UNKNOWN");
}

TEST(ControllerStatus, FeedbackNames) {
  EXPECT_STREQ(feedbackName(controller_status_t::FEEDBACK_ESTIMATOR), "estimator");
  EXPECT_STREQ(feedbackName(controller_status_t::FEEDBACK_KINEMATICS), "own kinematics");
  EXPECT_STREQ(feedbackName(controller_status_t::FEEDBACK_EXTRAPOLATED), "extrapolated");
  EXPECT_STREQ(feedbackName(9), "unknown");
}

// Each rule on its own: the message names the field and the value.
TEST(Heartbeat, WhatCannotBeTrustedIsRejectedNamingIt) {
  const heartbeat_t h = testing::heartbeatOf("controller", 12, heartbeat_t::STATE_RUNNING, "robot");
  EXPECT_EQ(validateHeartbeat(h), "");
  const auto rejects = [&](auto spoil, const std::string& says) {
    heartbeat_t bad = h;
    spoil(bad);
    const std::string why = validateHeartbeat(bad);
    EXPECT_NE(why.find(says), std::string::npos) << "'" << why << "' should say '" << says << "'";
  };
  rejects([](heartbeat_t& b) { b.state = 9; }, "state 9");
  rejects([](heartbeat_t& b) { b.pid = 0; }, "pid 0");
  rejects([](heartbeat_t& b) { b.name = "sim;rm -rf"; }, "name 'sim;rm -rf'");
  rejects([](heartbeat_t& b) { b.name = "con\ntroller"; }, "name 'con?troller'");
  rejects([](heartbeat_t& b) { b.name = "-sim"; }, "name '-sim'");
  rejects([](heartbeat_t& b) { b.name = std::string(65, 'a'); }, "name '");
  rejects([](heartbeat_t& b) { b.host = ""; }, "host ''");
  rejects([](heartbeat_t& b) { b.host = "my host"; }, "host 'my host'");
  rejects([](heartbeat_t& b) { b.instance_id = "boot:4:1"; }, "instance_id 'boot:4:1'");   // not its pid
  rejects([](heartbeat_t& b) { b.instance_id = "boot:12"; }, "instance_id 'boot:12'");
  rejects([](heartbeat_t& b) { b.num_counters = 3; }, "num_counters 3");
  rejects(
      [](heartbeat_t& b) {
        b.num_counters = static_cast<std::int16_t>(kMaxCounters + 1);
        b.counter_names.assign(kMaxCounters + 1, "c");
        b.counter_values.assign(kMaxCounters + 1, 0);
      },
      "num_counters " + std::to_string(kMaxCounters + 1));
  // What lcmio::Node sends passes: dotted and dashed names, its instance id.
  heartbeat_t ok = h;
  ok.name = "replay-estimator.2_b";
  ok.instance_id = "9f1c-aa:12:1797454206719684";
  EXPECT_EQ(validateHeartbeat(ok), "");
}

TEST(PrintableText, NothingThatCarriesMeaningSurvives) {
  const std::string hostile = "ok\"\n set output '/etc/x' `rm` | $HOME \\ \x01\xff";
  const std::string s = printableText(hostile);
  for (char ch : s) {
    EXPECT_TRUE(ch >= 0x20 && ch <= 0x7e) << static_cast<int>(ch);
    EXPECT_EQ(std::string("\"\\`|$'").find(ch), std::string::npos) << ch;
  }
  EXPECT_EQ(printableText("paper_circle"), "paper_circle");
  EXPECT_EQ(printableText(std::string(1000, 'a')).size(), kMaxTextLength);
}

TEST(SampleClock, ForgedTimesNeverMoveTheClock) {
  SampleClock clock = sensorClock();
  std::mt19937_64 rng(7);
  std::int64_t t = 0, seq = 0;
  std::int64_t forged_total = 0;
  for (int k = 0; k < 5000; ++k) {
    t += 1000;
    ASSERT_EQ(clock.offer(t, ++seq), SampleClock::Verdict::kAccepted) << "sample " << k;
    // Up to 5 forgeries between two real samples (fewer than the re-sync count): older than
    // the clock, or further ahead than a stalled publisher could be.
    const int forged = static_cast<int>(rng() % 6);
    for (int f = 0; f < forged; ++f) {
      const bool older = (rng() & 1u) != 0u;
      const std::int64_t bogus = older ? t - 1 - static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(t))
                                       : t + 1'000'001 + static_cast<std::int64_t>(rng() % (std::uint64_t{1} << 60));
      EXPECT_EQ(clock.offer(bogus, seq + 1), SampleClock::Verdict::kRejected) << bogus;
      ++forged_total;
    }
    EXPECT_EQ(clock.now(), t);
  }
  EXPECT_GT(forged_total, 10000);
  EXPECT_EQ(clock.rejected(), forged_total);
  EXPECT_EQ(clock.resyncs(), 0);
  // A re-send of the newest sample (a newer seq) is a repeat; a forged copy with a stale seq,
  // or a plausible time from another publisher (its own seq), is rejected.
  EXPECT_EQ(clock.offer(clock.now(), ++seq), SampleClock::Verdict::kRepeat);
  EXPECT_EQ(clock.offer(clock.now(), seq - 5), SampleClock::Verdict::kRejected);
  EXPECT_EQ(clock.offer(clock.now() + 1000, 0), SampleClock::Verdict::kRejected);
  EXPECT_EQ(clock.offer(clock.now() + 1000, seq + 1), SampleClock::Verdict::kAccepted);
}

TEST(SampleClock, RestartedPublisherIsFollowedAfterASteadyStream) {
  SampleClock clock(1'000'000, 20);
  std::int64_t seq = 0;
  for (std::int64_t t = 0; t <= 5'000'000; t += 1000) clock.offer(t, seq++);
  // The simulator restarts: its clock and its seq begin again at 0.
  int rejected = 0;
  std::int64_t t = 0;
  seq = 0;
  for (; t < 30'000; t += 1000) {
    if (clock.offer(t, seq++) == SampleClock::Verdict::kRejected) ++rejected;
    if (clock.now() == t) break;
  }
  EXPECT_EQ(rejected, 19);
  EXPECT_EQ(clock.now(), t);
  EXPECT_EQ(clock.resyncs(), 1);
  EXPECT_EQ(clock.offer(t + 1000, seq++), SampleClock::Verdict::kAccepted);
}

}  // namespace
}  // namespace lcdr::contract
