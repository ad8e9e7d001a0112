// libs/runlog: loss accounting from seq gaps, and the analysis of a log written here with
// lcm::LogFile (so every expected figure is known): the metrics window from the mission
// (no RUN_MARKER) or from a RUN_MARKER, the tracking RMS against a direct computation,
// the latency from the recorder's time stamps, and unreadable logs.
#include <cmath>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/run_marker_t.hpp"
#include "lcdr/runlog/analysis.h"
#include "lcdr/sim_truth_t.hpp"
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
      write(log, channels::TRAJECTORY, ts, tr);
    }
    if (with_marker && k == 60) {
      run_marker_t m{};
      m.event = run_marker_t::EVENT_WINDOW;
      m.scenario = "synthetic";
      m.window_start_utime = 150'000;   // a narrower window than the trajectory's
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
  EXPECT_EQ(a.metrics.min_tension_n, 20.0 + 100 * 0.01);
}

TEST(Analysis, TheRunMarkerDecidesTheWindow) {
  testing::TempDir dir;
  const Synthetic s = writeRun(dir.path(), true);
  const Analysis a = analyzeLog(s.path);
  EXPECT_TRUE(a.has_marker);
  EXPECT_EQ(a.scenario, "synthetic");
  EXPECT_EQ(*a.window_start_utime, 150'000);
  EXPECT_EQ(*a.window_end_utime, 250'000);
  EXPECT_EQ(a.metrics.steps, 100);   // 150..250 without 200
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

}  // namespace
}  // namespace lcdr::runlog
