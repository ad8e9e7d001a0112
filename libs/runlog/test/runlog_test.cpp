// libs/runlog: loss accounting from seq gaps, and the analysis of a log written here with
// lcm::LogFile (so every expected figure is known): the metrics window from the mission
// (no RUN_MARKER) or from a RUN_MARKER, the tracking RMS against a direct computation,
// the latency from the recorder's time stamps, and unreadable logs.
#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/run_marker_t.hpp"
#include "lcdr/runlog/analysis.h"
#include "lcdr/scenario/metrics.h"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/testing/messages.h"
#include "lcdr/testing/process.h"
#include "lcdr/trajectory_t.hpp"

namespace lcdr::runlog {
namespace {

lcm::LogEvent event(const std::string& channel, std::int64_t timestamp, const std::vector<std::uint8_t>& data) {
  lcm::LogEvent e{};
  e.timestamp = timestamp;
  e.channel = channel;
  e.datalen = static_cast<std::int32_t>(data.size());
  e.data = const_cast<std::uint8_t*>(data.data());
  return e;
}

template <class Msg>
std::vector<std::uint8_t> bytes(const Msg& m) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(out.data(), 0, static_cast<int>(out.size()));
  return out;
}

template <class Msg>
void write(lcm::LogFile& log, const std::string& channel, std::int64_t ts, const Msg& m) {
  const auto data = bytes(m);
  lcm::LogEvent e = event(channel, ts, data);
  log.writeEvent(&e);
}

TEST(ChannelAccounting, LostMessagesAreTheSeqGapsPerPublisher) {
  ChannelAccounting a;
  const std::vector<std::uint8_t> none;
  for (std::int64_t seq : {0, 1, 2, 5, 6, 9}) a.add(event("X", seq, none), true, seq);
  a.add(event("X", 10, none), false, 0);                          // undecodable
  for (std::int64_t seq : {0, 1, 3}) a.add(event("X", 20 + seq, none), true, seq);   // restarted, then lost 1
  for (std::int64_t seq : {0, 2}) a.add(event("HEARTBEAT", seq, none), true, seq, "sim");
  for (std::int64_t seq : {7, 8}) a.add(event("HEARTBEAT", seq, none), true, seq, "planner");
  const auto stats = a.stats();
  ASSERT_EQ(stats.size(), 2u);
  EXPECT_EQ(stats[0].channel, "HEARTBEAT");
  EXPECT_EQ(stats[0].lost, 1);
  EXPECT_EQ(stats[0].messages, 4);
  EXPECT_EQ(stats[1].channel, "X");
  EXPECT_EQ(stats[1].messages, 10);
  EXPECT_EQ(stats[1].lost, 2 + 2 + 1);
  EXPECT_EQ(stats[1].restarts, 1);
  EXPECT_EQ(stats[1].decode_errors, 1);
  EXPECT_EQ(a.totalLost(), 6);
}

// A run of `n` steps at 1 kHz: CABLE_STATE, SIM_TRUTH, CABLE_CMD (latency 100 + k us),
// CONTROLLER_STATUS; a trajectory over steps [100, 300] accepted; SIM_TRUTH of step 200 lost.
struct Synthetic {
  std::string path;
  double rms_expected = 0.0;
  int steps_expected = 0;
};

Synthetic writeRun(const std::string& dir, bool with_marker) {
  Synthetic s;
  s.path = dir + (with_marker ? "/marked.lcmlog" : "/plain.lcmlog");
  lcm::LogFile log(s.path, "w");
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1e-5);
  double sum_sq = 0.0;
  const int n = 400;
  const std::int64_t t0 = 1'000'000;
  std::int64_t truth_seq = 0;
  for (int k = 0; k < n; ++k) {
    const std::int64_t utime = k * 1000;
    const std::int64_t ts = t0 + k * 1000;
    cable_state_t st{};
    st.utime = utime;
    st.seq = k;
    write(log, channels::CABLE_STATE, ts, st);
    sim_truth_t truth{};
    truth.utime = utime;
    truth.seq = truth_seq++;
    truth.position_m[0] = -0.1 + noise(rng);
    truth.position_m[1] = noise(rng);
    truth.position_m[2] = -0.4;
    truth.orientation_wxyz[0] = 1.0;
    truth.num_cables = 9;
    truth.tension_n.assign(9, 20.0 + k * 0.01);
    if (k != 200) write(log, channels::SIM_TRUTH, ts + 10, truth);
    cable_cmd_t cmd{};
    cmd.utime = utime;
    cmd.seq = k;
    cmd.sensor_utime = utime;
    cmd.num_cables = 9;
    cmd.cable_tension_n.assign(9, 30.0);
    cmd.num_winches = 6;
    cmd.winch_tension_n.assign(6, 0.0);
    cmd.winch_speed_ff_mps.assign(6, 0.0);
    cmd.winch_accel_ff_mps2.assign(6, 0.0);
    write(log, channels::CABLE_CMD, ts + 100 + k, cmd);
    controller_status_t cs{};
    cs.utime = utime;
    cs.seq = k;
    cs.sensor_utime = utime;
    cs.desired_position_m[0] = -0.1;
    cs.desired_position_m[2] = -0.4;
    write(log, channels::CONTROLLER_STATUS, ts + 120 + k, cs);
    if (k >= 100 && k <= 300 && k != 200) {
      const double dx = -0.1 - truth.position_m[0], dy = -truth.position_m[1];
      sum_sq += dx * dx + dy * dy;
      ++s.steps_expected;
    }
    if (k == 50) {
      planner_status_t ps{};
      ps.seq = 0;
      ps.request_id = 1;
      ps.status = planner_status_t::STATUS_ACCEPTED;
      ps.active_trajectory_id = 4;
      write(log, channels::PLANNER_STATUS, ts, ps);
      trajectory_t tr{};
      tr.trajectory_id = 4;
      tr.start_utime = 100'000;
      tr.num_segments = 2;
      tr.segments.resize(2);
      tr.segments[0].duration_s = 0.15;
      tr.segments[1].duration_s = 0.05;
      for (auto& seg : tr.segments) {   // the path holds (-0.1, 0, -0.4)
        seg.coeffs[0][0] = -0.1;
        seg.coeffs[2][0] = -0.4;
      }
      write(log, channels::TRAJECTORY, ts, tr);
    }
    if (with_marker && k == 60) {
      run_marker_t m{};
      m.event = run_marker_t::EVENT_WINDOW;
      m.scenario = "synthetic";
      m.request_id = 1;
      m.window_start_utime = 100'000;   // the trajectory's start, and an earlier end
      m.window_end_utime = 250'000;
      write(log, channels::RUN_MARKER, ts, m);
    }
  }
  s.rms_expected = std::sqrt(sum_sq / s.steps_expected);
  return s;
}

TEST(Analysis, WindowFromTheAcceptedMissionAndFiguresFromTheLog) {
  testing::TempDir dir;
  const Synthetic s = writeRun(dir.path(), false);
  const Analysis a = analyzeLog(s.path);
  EXPECT_FALSE(a.has_marker);
  ASSERT_TRUE(a.window_start_utime && a.window_end_utime);
  EXPECT_EQ(*a.window_start_utime, 100'000);
  EXPECT_EQ(*a.window_end_utime, 300'000);
  EXPECT_EQ(a.metrics.steps, s.steps_expected);
  EXPECT_EQ(a.metrics.incomplete_steps, 1);   // step 200: SIM_TRUTH lost
  EXPECT_NEAR(a.metrics.rms_error_m, s.rms_expected, 1e-15);
  EXPECT_EQ(a.metrics.lost_messages, 1);
  ASSERT_EQ(a.latencies_us.size(), 400u);
  EXPECT_DOUBLE_EQ(a.latencies_us.front(), 100.0);
  EXPECT_DOUBLE_EQ(a.latencies_us.back(), 100.0 + 399);
  EXPECT_DOUBLE_EQ(a.metrics.loop_latency_us_p50, 100.0 + 199);   // nearest rank of 400
  EXPECT_NEAR(a.metrics.sim_realtime_factor, 1.0, 1e-12);          // sim time = recorder time
  EXPECT_EQ(a.metrics.window_min_tension_n, 20.0 + 100 * 0.01);
  EXPECT_EQ(a.metrics.min_tension_n, 20.0);   // the whole run, from the first command
}

TEST(Analysis, TheRunMarkerDecidesTheWindow) {
  testing::TempDir dir;
  const Synthetic s = writeRun(dir.path(), true);
  const Analysis a = analyzeLog(s.path);
  EXPECT_TRUE(a.has_marker);
  EXPECT_EQ(a.scenario, "synthetic");
  EXPECT_EQ(*a.window_start_utime, 100'000);
  EXPECT_EQ(*a.window_end_utime, 250'000);
  EXPECT_EQ(a.metrics.steps, 150);   // 100..250 without 200
}

TEST(Analysis, ACommandRecordedBeforeItsSampleMakesTheLatencyUnreliable) {
  testing::TempDir dir;
  const std::string path = dir.path() + "/reordered.lcmlog";
  {
    lcm::LogFile log(path, "w");
    for (int k = 0; k < 10; ++k) {
      cable_state_t st{};
      st.utime = k * 1000;
      st.seq = k;
      cable_cmd_t cmd{};
      cmd.seq = k;
      cmd.sensor_utime = st.utime;
      // Steps 3 and 7: the answer is recorded first (as a starved recorder does).
      if (k == 3 || k == 7) write(log, channels::CABLE_CMD, 1000 + k * 1000, cmd);
      write(log, channels::CABLE_STATE, 1000 + k * 1000 + 1, st);
      if (k != 3 && k != 7) write(log, channels::CABLE_CMD, 1000 + k * 1000 + 200, cmd);
    }
  }
  const Analysis a = analyzeLog(path);
  EXPECT_EQ(a.latencies_us.size(), 8u);
  bool noted = false;
  for (const auto& n : a.notes) noted = noted || n.rfind("2 CABLE_CMD were recorded before", 0) == 0;
  EXPECT_TRUE(noted);
  EXPECT_DOUBLE_EQ(a.metrics.loop_latency_us_p50, 199.0);
}

TEST(Analysis, UnreadableLogsAreLogErrors) {
  testing::TempDir dir;
  EXPECT_THROW(analyzeLog(dir.path() + "/none.lcmlog"), LogError);
  const std::string junk = dir.path() + "/junk.lcmlog";
  std::ofstream(junk) << "not an LCM log at all, just text\n";
  EXPECT_THROW(analyzeLog(junk), LogError);
}

// A mission run written step by step, so each test states only what differs: a straight
// move along +x at 0.1 m/s from (-0.1, 0, -0.4), trajectory 7 for request 1 over [0.1 s,
// 0.3 s], the window in a RUN_MARKER (to 0.4 s for disturbance runs), 500 steps at 1 kHz.
// By default the truth follows the path exactly, the controller tracks, the tensions are
// 20 N and nothing is wrong.
struct MissionRun {
  static constexpr std::int64_t kStart = 100'000, kEnd = 300'000;
  int steps = 500;
  std::function<Eigen::Vector3d(std::int64_t, const Eigen::Vector3d&)> truth = [](std::int64_t, const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return p;
  };
  std::function<int(std::int64_t)> mode = [](std::int64_t u) {
    return u < kStart ? controller_status_t::MODE_HOLD : controller_status_t::MODE_TRACK;
  };
  std::function<std::string(std::int64_t)> reason = [](std::int64_t u) {
    return u < kStart ? std::string("holding") : std::string("tracking trajectory 7");
  };
  std::function<double(std::int64_t, int)> tension = [](std::int64_t, int) { return 20.0; };
  std::function<Eigen::Vector3d(std::int64_t)> force = [](std::int64_t) -> Eigen::Vector3d { return Eigen::Vector3d::Zero(); };
  std::function<int(std::int64_t)> health = [](std::int64_t) { return static_cast<int>(pose_estimate_t::HEALTH_OK); };
  std::function<int(std::int64_t)> excluded = [](std::int64_t) { return -1; };   // POSE_ESTIMATE.excluded_winch
  std::function<int(std::int64_t)> feedback = [](std::int64_t) {   // CONTROLLER_STATUS.feedback
    return static_cast<int>(controller_status_t::FEEDBACK_ESTIMATOR);
  };
  std::optional<std::int64_t> planned_disturbance;
  std::string scenario = "synthetic_move";
  // Extra events: called after each step's messages.
  std::function<void(lcm::LogFile&, std::int64_t, std::int64_t)> extra = [](lcm::LogFile&, std::int64_t, std::int64_t) {};

  static Eigen::Vector3d path(std::int64_t u) {
    const double t = std::clamp((u - kStart) * 1e-6, 0.0, (kEnd - kStart) * 1e-6);
    return Eigen::Vector3d(-0.1 + 0.1 * t, 0.0, -0.4);
  }

  std::string write(const std::string& file) const {
    lcm::LogFile log(file, "w");
    std::int64_t marker_seq = 0;
    const auto mark = [&](std::int8_t event, std::int64_t ts, std::int64_t u) {
      run_marker_t m{};
      m.utime = u;
      m.seq = marker_seq++;
      m.event = event;
      m.scenario = scenario;
      m.cable_model = "ideal";
      m.request_id = event == run_marker_t::EVENT_START ? 0 : 1;
      m.window_start_utime = kStart;
      m.window_end_utime = planned_disturbance ? 400'000 : kEnd;
      m.has_disturbance = planned_disturbance.has_value();
      m.disturbance_utime = planned_disturbance.value_or(0);
      lcdr::runlog::write(log, channels::RUN_MARKER, ts, m);
    };
    mark(run_marker_t::EVENT_START, 0, -1);
    Eigen::Vector3d hold = path(0);
    for (int k = 0; k < steps; ++k) {
      const std::int64_t u = k * 1000, ts = 1'000'000 + k * 1000;
      const Eigen::Vector3d p_true = truth(u, path(u));
      cable_state_t st{};
      st.utime = u;
      st.seq = k;
      lcdr::runlog::write(log, channels::CABLE_STATE, ts, st);
      sim_truth_t t{};
      t.utime = u;
      t.seq = k;
      for (int i = 0; i < 3; ++i) t.position_m[i] = p_true[i];
      t.num_cables = 9;
      for (int i = 0; i < 9; ++i) t.tension_n.push_back(tension(u, i));
      const Eigen::Vector3d f = force(u);
      for (int i = 0; i < 3; ++i) t.external_force_n[i] = f[i];
      lcdr::runlog::write(log, channels::SIM_TRUTH, ts + 10, t);
      pose_estimate_t pe{};
      pe.seq = k;
      pe.sensor_utime = u;
      for (int i = 0; i < 3; ++i) pe.position_m[i] = p_true[i];
      pe.health = static_cast<std::int8_t>(health(u));
      pe.excluded_winch = static_cast<std::int8_t>(excluded(u));
      pe.num_winches = 6;
      pe.residual_m.assign(6, 0.0);
      lcdr::runlog::write(log, channels::POSE_ESTIMATE, ts + 50, pe);
      cable_cmd_t cmd{};
      cmd.seq = k;
      cmd.sensor_utime = u;
      cmd.num_cables = 9;
      cmd.cable_tension_n.assign(9, 20.0);
      cmd.num_winches = 6;
      cmd.winch_tension_n.assign(6, 0.0);
      cmd.winch_speed_ff_mps.assign(6, 0.0);
      cmd.winch_accel_ff_mps2.assign(6, 0.0);
      lcdr::runlog::write(log, channels::CABLE_CMD, ts + 100, cmd);
      controller_status_t cs{};
      cs.seq = k;
      cs.sensor_utime = u;
      cs.mode = static_cast<std::int8_t>(mode(u));
      cs.mode_reason = reason(u);
      cs.feedback = static_cast<std::int8_t>(feedback(u));
      cs.trajectory_id = u >= 50'000 ? 7 : 0;
      // The controller's setpoint: the path in TRACK, the hold point (frozen) otherwise.
      if (cs.mode == controller_status_t::MODE_TRACK) hold = path(u);
      for (int i = 0; i < 3; ++i) {
        cs.desired_position_m[i] = hold[i];
        cs.estimated_position_m[i] = p_true[i];
      }
      lcdr::runlog::write(log, channels::CONTROLLER_STATUS, ts + 120, cs);
      if (k == 50) {
        planner_status_t ps{};
        ps.request_id = 1;
        ps.status = planner_status_t::STATUS_ACCEPTED;
        ps.active_trajectory_id = 7;
        lcdr::runlog::write(log, channels::PLANNER_STATUS, ts, ps);
        trajectory_t tr{};
        tr.trajectory_id = 7;
        tr.start_utime = kStart;
        tr.num_segments = 1;
        tr.segments.resize(1);
        tr.segments[0].duration_s = (kEnd - kStart) * 1e-6;
        tr.segments[0].coeffs[0][0] = -0.1;
        tr.segments[0].coeffs[0][1] = 0.1;
        tr.segments[0].coeffs[2][0] = -0.4;
        lcdr::runlog::write(log, channels::TRAJECTORY, ts, tr);
        mark(run_marker_t::EVENT_WINDOW, ts, u);
      }
      extra(log, ts, u);
    }
    mark(run_marker_t::EVENT_END, 1'000'000 + steps * 1000, (steps - 1) * 1000);
    return file;
  }
};

bool mentions(const std::vector<std::string>& lines, const std::string& text) {
  for (const auto& l : lines)
    if (l.find(text) != std::string::npos) return true;
  return false;
}

// The faults list as "utime process: reason" lines.
std::vector<std::string> faultLines(const Analysis& a) {
  std::vector<std::string> lines;
  for (const auto& f : a.metrics.faults) lines.push_back(std::to_string(f.utime) + " " + f.process + ": " + f.reason);
  return lines;
}

TEST(Verdict, AFollowedPathIsACompletedMission) {
  testing::TempDir dir;
  MissionRun run;
  run.truth = [](std::int64_t u, const Eigen::Vector3d& p) -> Eigen::Vector3d { return p + Eigen::Vector3d(0, 1e-5 * ((u / 1000) % 3), 0); };
  const Analysis a = analyzeLog(run.write(dir.path() + "/ok.lcmlog"));
  EXPECT_TRUE(a.metrics.mission_completed) << (a.metrics.failures.empty() ? "" : a.metrics.failures[0]);
  EXPECT_TRUE(a.metrics.failures.empty());
  EXPECT_TRUE(a.metrics.faults.empty());
  EXPECT_EQ(a.metrics.mission_trajectory_id, 7);
  EXPECT_EQ(a.scenario, "synthetic_move");
  EXPECT_EQ(a.metrics.steps, 201);
  EXPECT_NEAR(a.metrics.max_error_m, 2e-5, 1e-12);
  EXPECT_FALSE(a.metrics.actuator_latency.has_value());
}

TEST(Verdict, ErrorIsAgainstTheMissionsPathWhenTheControllerHeld) {
  // At 0.2 s the controller latches HOLD: its setpoint freezes at the hold point, and the
  // platform (the truth) stays there. The controller's own error is ~0; the path's is not.
  testing::TempDir dir;
  MissionRun run;
  const std::int64_t t_hold = 200'000;
  run.mode = [&](std::int64_t u) {
    return u < MissionRun::kStart ? controller_status_t::MODE_HOLD
                           : (u < t_hold ? controller_status_t::MODE_TRACK : controller_status_t::MODE_HOLD);
  };
  run.reason = [&](std::int64_t u) {
    return u < MissionRun::kStart ? std::string("holding")
                           : (u < t_hold ? std::string("tracking trajectory 7") : std::string("POSE_ESTIMATE stale: none for 6 ms"));
  };
  run.truth = [&](std::int64_t u, const Eigen::Vector3d& p) -> Eigen::Vector3d { return u < t_hold ? p : MissionRun::path(t_hold - 1000); };
  const Analysis a = analyzeLog(run.write(dir.path() + "/held.lcmlog"));
  double sum_sq = 0.0, max_err = 0.0, setpoint_max = 0.0;
  int n = 0;
  for (const Step& s : a.steps) {
    if (s.utime < MissionRun::kStart || s.utime > MissionRun::kEnd) continue;
    const Eigen::Vector3d p_true = s.utime < t_hold ? MissionRun::path(s.utime) : MissionRun::path(t_hold - 1000);
    const double e = (MissionRun::path(s.utime) - p_true).norm();
    sum_sq += e * e;
    max_err = std::max(max_err, e);
    setpoint_max = std::max(setpoint_max, (s.p_desired - s.p_true).norm());
    ++n;
  }
  EXPECT_LT(setpoint_max, 1e-12);   // what the old figure (against the setpoint) showed
  EXPECT_NEAR(max_err, 0.1 * 0.101, 1e-9);   // 0.1 m/s for the last 101 ms of the path
  EXPECT_NEAR(a.metrics.max_error_m, max_err, 1e-12);
  EXPECT_NEAR(a.metrics.rms_error_m, std::sqrt(sum_sq / n), 1e-12);
  EXPECT_FALSE(a.metrics.mission_completed);
  EXPECT_TRUE(mentions(a.metrics.failures, "the controller was in HOLD at t = 0.200 s (HOLD: POSE_ESTIMATE stale: none for 6 ms)"))
      << ::testing::PrintToString(a.metrics.failures);
  EXPECT_TRUE(mentions(a.metrics.failures, "mm from the path at t = 0.20"))
      << ::testing::PrintToString(a.metrics.failures);
  ASSERT_EQ(a.metrics.faults.size(), 1u);
  EXPECT_EQ(a.metrics.faults[0].utime, t_hold);
  EXPECT_EQ(a.metrics.faults[0].process, "controller");
  EXPECT_EQ(a.metrics.faults[0].reason, "mode HOLD: POSE_ESTIMATE stale: none for 6 ms");
}

TEST(Verdict, ALatchedHoldThatIgnoresTheMissionFails) {
  // The controller latched HOLD before the mission (a stale estimate at start-up) and never
  // tracked it; the planner still accepted it. The platform stayed at the start.
  testing::TempDir dir;
  MissionRun run;
  run.mode = [](std::int64_t) { return static_cast<int>(controller_status_t::MODE_HOLD); };
  run.reason = [](std::int64_t) { return std::string("POSE_ESTIMATE stale: none for 6 ms"); };
  run.truth = [](std::int64_t, const Eigen::Vector3d&) -> Eigen::Vector3d { return MissionRun::path(0); };
  const Analysis a = analyzeLog(run.write(dir.path() + "/latched.lcmlog"));
  EXPECT_FALSE(a.metrics.mission_completed);
  EXPECT_TRUE(mentions(a.metrics.failures, "the controller never tracked the mission's trajectory (HOLD: POSE_ESTIMATE stale"))
      << ::testing::PrintToString(a.metrics.failures);
  EXPECT_NEAR(a.metrics.max_error_m, 0.02, 1e-9);   // the whole 20 mm move missed
}

TEST(Verdict, TheControllerMayTakeTheTrajectoryUpAFewStepsLateNotMore) {
  testing::TempDir dir;
  MissionRun run;
  std::int64_t from = 120'000;   // 20 ms after the trajectory's start: within the grace
  run.mode = [&](std::int64_t u) {
    return u < from ? controller_status_t::MODE_HOLD : controller_status_t::MODE_TRACK;
  };
  run.reason = [&](std::int64_t u) { return u < from ? std::string("start-up") : std::string("tracking trajectory 7"); };
  const Analysis a = analyzeLog(run.write(dir.path() + "/late20.lcmlog"));
  EXPECT_TRUE(a.metrics.mission_completed) << ::testing::PrintToString(a.metrics.failures);
  from = 200'000;   // 100 ms: not
  const Analysis b = analyzeLog(run.write(dir.path() + "/late100.lcmlog"));
  EXPECT_FALSE(b.metrics.mission_completed);
  EXPECT_TRUE(mentions(b.metrics.failures, "the controller took the mission's trajectory up only at t = 0.200 s, 0.100 s after"))
      << ::testing::PrintToString(b.metrics.failures);
}

TEST(Verdict, ASlackCableAnywhereInTheRunFailsAndMinTensionCoversTheWholeRun) {
  testing::TempDir dir;
  MissionRun run;
  // Cable 5 sags to 0.4 N at 0.35 s: after the window (0.1..0.3 s), inside the run.
  run.tension = [](std::int64_t u, int i) { return (i == 4 && u == 350'000) ? 0.4 : 20.0 + i; };
  const Analysis a = analyzeLog(run.write(dir.path() + "/slack.lcmlog"));
  EXPECT_DOUBLE_EQ(a.metrics.min_tension_n, 0.4);
  EXPECT_DOUBLE_EQ(a.metrics.window_min_tension_n, 20.0);
  EXPECT_DOUBLE_EQ(a.metrics.max_tension_n, 28.0);
  EXPECT_FALSE(a.metrics.mission_completed);
  EXPECT_TRUE(mentions(a.metrics.failures, "cable 5 went slack: true tension 0.40 N at t = 0.350 s"))
      << ::testing::PrintToString(a.metrics.failures);
  EXPECT_EQ(a.metrics.failures.size(), 1u);
  // 1.5 N is not slack.
  run.tension = [](std::int64_t u, int i) { return (i == 4 && u == 350'000) ? 1.5 : 20.0; };
  const Analysis b = analyzeLog(run.write(dir.path() + "/low.lcmlog"));
  EXPECT_TRUE(b.metrics.mission_completed);
  EXPECT_DOUBLE_EQ(b.metrics.min_tension_n, 1.5);
}

TEST(Verdict, ARunThatEndsEarlyOrLosesItsTrajectoryIsNotCompleted) {
  testing::TempDir dir;
  MissionRun run;
  run.steps = 250;   // stops at 0.249 s, before the path's end
  const Analysis a = analyzeLog(run.write(dir.path() + "/short.lcmlog"));
  EXPECT_FALSE(a.metrics.mission_completed);
  EXPECT_TRUE(mentions(a.metrics.failures, "the run ended at t = 0.249 s, before the path's end at 0.300 s"))
      << ::testing::PrintToString(a.metrics.failures);
}

TEST(Verdict, TheFaultsListHasEveryHealthStateAndModeChange) {
  testing::TempDir dir;
  MissionRun run;
  run.health = [](std::int64_t u) {
    return static_cast<int>(u >= 150'000 && u < 160'000 ? pose_estimate_t::HEALTH_LOST
                                                        : (u >= 160'000 && u < 170'000 ? pose_estimate_t::HEALTH_DEGRADED
                                                                                       : pose_estimate_t::HEALTH_OK));
  };
  run.excluded = [](std::int64_t u) { return u >= 160'000 && u < 170'000 ? (u < 165'000 ? 2 : 4) : -1; };
  run.mode = [](std::int64_t u) {
    return u < MissionRun::kStart || (u >= 150'000 && u < 152'000) ? controller_status_t::MODE_HOLD
                                                             : controller_status_t::MODE_TRACK;
  };
  run.reason = [](std::int64_t u) {
    return u >= 150'000 && u < 152'000 ? std::string("POSE_ESTIMATE LOST: holding the last good position")
                                       : std::string("tracking trajectory 7");
  };
  run.extra = [](lcm::LogFile& log, std::int64_t ts, std::int64_t u) {
    if (u % 100'000 != 0 && u != 230'000) return;
    heartbeat_t hb = testing::heartbeatOf("estimator", 42,
                                          u == 230'000 ? heartbeat_t::STATE_DEGRADED : heartbeat_t::STATE_RUNNING);
    hb.utime = 1'797'454'206'719'684;   // a wall clock: the event's time is the sim time of its recording
    hb.seq = u / 1000;
    hb.last_error = u == 230'000 ? "residual high" : "";
    lcdr::runlog::write(log, channels::HEARTBEAT, ts, hb);
    hb.pid = -1;   // a spoofed one: rejected, not a fault
    hb.state = heartbeat_t::STATE_FAULT;
    lcdr::runlog::write(log, channels::HEARTBEAT, ts, hb);
  };
  const Analysis a = analyzeLog(run.write(dir.path() + "/faults.lcmlog"));
  const std::vector<std::string> got = faultLines(a);
  const std::vector<std::string> expected = {
      "150000 estimator: POSE_ESTIMATE health LOST (was OK)",
      "150000 controller: mode HOLD: POSE_ESTIMATE LOST: holding the last good position",
      "152000 controller: mode TRACK (was HOLD): tracking trajectory 7",
      "160000 estimator: POSE_ESTIMATE health DEGRADED, winch 3 excluded (was LOST)",
      "165000 estimator: POSE_ESTIMATE health DEGRADED, winch 5 excluded (was DEGRADED, winch 3 excluded)",
      "170000 estimator: POSE_ESTIMATE health OK (was DEGRADED, winch 5 excluded)",
      "230000 estimator: HEARTBEAT DEGRADED (was RUNNING): residual high",
  };
  EXPECT_EQ(got, expected);
  EXPECT_EQ(a.metrics.faults_total, 7);
  EXPECT_FALSE(a.metrics.mission_completed);   // it held, even if it resumed
  EXPECT_GE(a.rejected_messages, 4);            // the spoofed heartbeats
}

// A ride-through shorter than a HEARTBEAT period: the controller answers 30 ms from its own
// kinematics and 2 ms extrapolated, in TRACK throughout, and no HEARTBEAT sees it DEGRADED. The
// feedback source of CONTROLLER_STATUS, published every step, still puts it in the faults list.
TEST(Verdict, AShortRideThroughIsInTheFaultsListFromTheFeedbackSource) {
  testing::TempDir dir;
  MissionRun run;
  run.feedback = [](std::int64_t u) {
    if (u >= 150'000 && u < 180'000) return static_cast<int>(controller_status_t::FEEDBACK_KINEMATICS);
    if (u >= 180'000 && u < 182'000) return static_cast<int>(controller_status_t::FEEDBACK_EXTRAPOLATED);
    return static_cast<int>(controller_status_t::FEEDBACK_ESTIMATOR);
  };
  const Analysis a = analyzeLog(run.write(dir.path() + "/ride.lcmlog"));
  const std::vector<std::string> got = faultLines(a);
  const std::vector<std::string> expected = {
      "150000 controller: feedback from own kinematics (was estimator)",
      "180000 controller: feedback from extrapolated (was own kinematics)",
      "182000 controller: feedback from estimator (was extrapolated)",
  };
  EXPECT_EQ(got, expected);
  EXPECT_TRUE(a.metrics.mission_completed);   // ridden through: the mission still counts
}

TEST(Verdict, TheOnsetAndTheSettlingTimeComeFromSimTruth) {
  // The runner planned 0.15 s; the force acted from 0.18 s (a late SIM_DISTURBANCE). The
  // error decays as 1 mm exp(-40 t) from the onset.
  testing::TempDir dir;
  MissionRun run;
  const std::int64_t onset = 180'000;
  run.planned_disturbance = 150'000;
  run.force = [&](std::int64_t u) -> Eigen::Vector3d { return u >= onset ? Eigen::Vector3d(20, 0, 0) : Eigen::Vector3d::Zero(); };
  run.truth = [&](std::int64_t u, const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return u < onset ? p : p + Eigen::Vector3d(1e-3 * std::exp(-40.0 * (u - onset) * 1e-6), 0, 0);
  };
  const Analysis a = analyzeLog(run.write(dir.path() + "/dist.lcmlog"));
  ASSERT_TRUE(a.metrics.disturbance_onset_utime.has_value());
  EXPECT_EQ(*a.metrics.disturbance_onset_utime, onset);
  EXPECT_EQ(a.metrics.disturbance_planned_utime.value_or(-1), 150'000);
  ASSERT_TRUE(a.metrics.settling_time_s.has_value());
  // exp(-40 t) > 0.02 until t = ln(50) / 40 = 97.8 ms: the last step above is at 97 ms.
  EXPECT_NEAR(*a.metrics.settling_time_s, 0.097, 1e-9);
  EXPECT_NEAR(*a.metrics.disturbance_peak_error_m, 1e-3, 1e-12);
  // The transient is exempt from the path bound; it settled well before the window's end.
  EXPECT_TRUE(a.metrics.mission_completed) << ::testing::PrintToString(a.metrics.failures);
  EXPECT_TRUE(mentions(a.notes, "disturbance planned for 0.150 s, acted (SIM_TRUTH) from 0.180 s"));

  // Planned, but it never acted: not completed.
  run.force = [](std::int64_t) -> Eigen::Vector3d { return Eigen::Vector3d::Zero(); };
  run.truth = [](std::int64_t, const Eigen::Vector3d& p) -> Eigen::Vector3d { return p; };
  const Analysis b = analyzeLog(run.write(dir.path() + "/none.lcmlog"));
  EXPECT_FALSE(b.metrics.mission_completed);
  EXPECT_TRUE(mentions(b.metrics.failures, "the disturbance planned for 0.150 s never acted"));

  // One that does not settle (the error stays at 1 mm) is not completed either.
  run.force = [&](std::int64_t u) -> Eigen::Vector3d { return u >= onset ? Eigen::Vector3d(20, 0, 0) : Eigen::Vector3d::Zero(); };
  run.truth = [&](std::int64_t u, const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return u < onset ? p : p + Eigen::Vector3d(1e-3 * std::min(1.0, (u - onset) * 1e-4), 0, 0);
  };
  const Analysis c = analyzeLog(run.write(dir.path() + "/drift.lcmlog"));
  EXPECT_FALSE(c.metrics.mission_completed);
  EXPECT_TRUE(mentions(c.metrics.failures, "had not settled")) << ::testing::PrintToString(c.metrics.failures);
}

TEST(Verdict, ActuatorLatencyComesFromTheLastHeartbeatWithTheCounters) {
  testing::TempDir dir;
  MissionRun run;
  run.extra = [](lcm::LogFile& log, std::int64_t ts, std::int64_t u) {
    if (u % 100'000 != 0) return;
    heartbeat_t hb = testing::heartbeatOf("sim", 7);
    hb.utime = u;
    hb.seq = u / 100'000;
    hb.counter_names = {"rx_cable_cmd", "latency_p50_us", "latency_p99_us", "latency_max_us", "late_commands"};
    hb.counter_values = {u, 100 + u / 1000, 200 + u / 1000, 900, u / 100'000};
    hb.num_counters = static_cast<std::int16_t>(hb.counter_names.size());
    lcdr::runlog::write(log, channels::HEARTBEAT, ts, hb);
  };
  const Analysis a = analyzeLog(run.write(dir.path() + "/lat.lcmlog"), AnalysisOptions{0.5e-3, 80.0});
  ASSERT_TRUE(a.metrics.actuator_latency.has_value());
  EXPECT_EQ(a.metrics.actuator_latency->process, "sim");
  EXPECT_EQ(a.metrics.actuator_latency->p50_us.value_or(-1), 100 + 400);   // the last one, at 0.4 s
  EXPECT_EQ(a.metrics.actuator_latency->p99_us.value_or(-1), 200 + 400);
  EXPECT_EQ(a.metrics.actuator_latency->max_us.value_or(-1), 900);
  EXPECT_EQ(a.metrics.actuator_latency->late_commands.value_or(-1), 4);
  EXPECT_EQ(a.metrics.latency_floor_us.value_or(-1), 80.0);
  const std::string j = scenario::toJson(a.metrics, a.scenario);
  EXPECT_NE(j.find("\"actuator_latency\": {\"measured\": true, \"process\": \"sim\", \"p50_us\": 500"), std::string::npos)
      << j;
  EXPECT_NE(j.find("\"latency_floor_us\": 80"), std::string::npos) << j;
}

TEST(Hostile, ABadRunMarkerIsRejectedAndBusStringsAreEscaped) {
  testing::TempDir dir;
  MissionRun run;
  const std::string evil = "x\"; system('touch /tmp/pwned'); \"\n| ![](http://e/) `rm`";
  run.reason = [&](std::int64_t u) {
    return u < 200'000 ? std::string("tracking trajectory 7") : evil;
  };
  run.mode = [](std::int64_t u) {
    return u < MissionRun::kStart ? controller_status_t::MODE_HOLD
                           : (u < 200'000 ? controller_status_t::MODE_TRACK : controller_status_t::MODE_HOLD);
  };
  run.extra = [&](lcm::LogFile& log, std::int64_t ts, std::int64_t u) {
    if (u != 120'000 && u != 130'000) return;
    run_marker_t m{};
    m.seq = 1000 + u;
    m.event = run_marker_t::EVENT_WINDOW;
    m.scenario = u == 120'000 ? evil : "ok";   // an impossible name; another scenario
    m.cable_model = "ideal";
    m.request_id = 1;
    m.window_start_utime = 0;
    m.window_end_utime = 10;
    lcdr::runlog::write(log, channels::RUN_MARKER, ts, m);
  };
  const Analysis a = analyzeLog(run.write(dir.path() + "/hostile.lcmlog"));
  EXPECT_EQ(a.scenario, "synthetic_move");
  EXPECT_EQ(*a.window_start_utime, MissionRun::kStart);   // the run's own window, not the spoofed one
  EXPECT_EQ(*a.window_end_utime, MissionRun::kEnd);
  EXPECT_EQ(a.rejected_messages, 2);
  EXPECT_TRUE(mentions(a.notes, "2 RUN_MARKER rejected"));
  ASSERT_FALSE(a.metrics.faults.empty());
  // Control characters are gone already; the quotes survive to be escaped by the writers.
  EXPECT_EQ(a.metrics.faults[0].reason.find('\n'), std::string::npos);
  const std::string j = scenario::toJson(a.metrics, a.scenario);
  EXPECT_NE(j.find("x\\\"; system('touch /tmp/pwned'); \\\"?| ![](http://e/) `rm`"), std::string::npos) << j;
  EXPECT_EQ(j.find("x\"; system"), std::string::npos) << j;
  EXPECT_FALSE(validScenarioName(evil));
  EXPECT_FALSE(validScenarioName(""));
  EXPECT_FALSE(validScenarioName(std::string(65, 'a')));
  EXPECT_TRUE(validScenarioName("paper_circle-2.v1"));
}

}  // namespace
}  // namespace lcdr::runlog
