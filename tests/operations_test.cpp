// Record, replay, report (the operations issue), end to end with the real tools:
//   lcdr-run records a short lockstep run (lcm-logger) and writes its report;
//   lcdr-replay feeds the recording through the estimator and controller libraries:
//     identical outputs with the run's config (exit 0), differences with other gains
//     (exit 1), trouble (exit 2);
//   lcdr-report on the recording gives every PNG and the same metrics.json as lcdr-run, and
//   the same verdict (exit 0: the mission was completed);
//   a copy of the recording with hostile RUN_MARKERs and bus strings (written here) is
//   reported with every string escaped and the run's own window and name.
// LCM slots 52 and 56 (tests/CMakeLists.txt).
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/run_marker_t.hpp"
#include "lcdr/testing/messages.h"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

const std::string kSourceDir = LCDR_SOURCE_DIR;

using testing::readFile;

// One short lockstep run shared by the tests of this file.
class Operations : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    run_dir_ = dir_->path() + "/run";
    // The config, but with the controller waiting up to 500 ms for an estimate: with the
    // shipped 20 ms a host stall makes the live controller answer a sample from its own
    // estimate (by design, on the wall clock), which a replay cannot reproduce; this host
    // stalls a process for up to ~100 ms now and then (docs/architecture.md, "Real time on
    // this host").
    const std::string config = dir_->path() + "/lcdr.yaml";
    const std::string shipped = readFile(kSourceDir + "/config/lcdr.yaml");
    const std::string patient = std::regex_replace(shipped, std::regex("estimate_wait_ms: 20\\.0"), "estimate_wait_ms: 500.0");
    ASSERT_NE(patient, shipped) << "control.estimate_wait_ms not found in config/lcdr.yaml";
    std::ofstream(config) << patient;
    // A short scenario: the paper's circle in 2 s (a quicker version of paper_circle).
    const std::string scenario = dir_->path() + "/short_circle.yaml";
    std::ofstream(scenario) << "name: short_circle\n"
                               "config: " << config << "\n"
                               "description: the paper's circle, faster, for the operations tests\n"
                               "cable_model: ideal\n"
                               "start_pos_m: [0, 0, -0.4]\n"
                               "settle_s: 0.2\n"
                               "after_s: 0.2\n"
                               "mission:\n"
                               "  kind: circle\n"
                               "  center_m: [-0.1, 0, -0.4]\n"
                               "  radius_m: 0.1\n"
                               "  duration_s: 2.0\n";
    // The replay tests need a lossless recording (the recorder runs at real-time priority
    // where allowed and then loses nothing; a machine loaded far beyond these tests may
    // still cost it a message): a lossy one is recorded again, once.
    for (int attempt = 0; attempt < 2; ++attempt) {
      testing::ChildProcess run({testing::binary("lcdr-run"), scenario, "--out", run_dir_, "--lcm-url",
                                 testing::privateLcmUrl(52), "--timeout", "120"},
                                dir_->path() + "/run" + std::to_string(attempt) + ".log");
      int code = -1;
      run_ok_ = run.wait(std::chrono::seconds(150), &code) && code == 0;
      run_log_ = run.log();
      if (!run_ok_ || readFile(run_dir_ + "/metrics.json").find("\"lost_messages\": 0\n") != std::string::npos) break;
      std::printf("the recording lost messages; recording again\n");
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override { ASSERT_TRUE(run_ok_) << run_log_ << "\n" << readFile(run_dir_ + "/launch.log"); }

  static std::string log() { return run_dir_ + "/run.lcmlog"; }

  static testing::TempDir* dir_;
  static std::string run_dir_;
  static bool run_ok_;
  static std::string run_log_;
};
testing::TempDir* Operations::dir_ = nullptr;
std::string Operations::run_dir_;
bool Operations::run_ok_ = false;
std::string Operations::run_log_;

// The replay's verdict on a lossless recording: every output identical. (A recorder that
// lost messages makes the replay see less than the live stages; the run's report says
// how many, and then this test cannot expect identity.)
TEST_F(Operations, ReplayWithTheRunsConfigIsBitIdentical) {
  const std::string metrics = readFile(run_dir_ + "/metrics.json");
  ASSERT_NE(metrics.find("\"lost_messages\": 0\n"), std::string::npos)
      << "the recorder lost messages, a replay cannot be identical:\n" << metrics << run_log_;
  for (const std::string stages : {"estimator", "controller", "estimator+controller"}) {
    std::string out;
    const std::string new_log = dir_->path() + "/replay_" + stages + ".lcmlog";
    const int code = testing::runCommand({testing::binary("lcdr-replay"), log(), "--through", stages, "--out",
                                          new_log, "--quiet"},
                                         &out, std::chrono::seconds(60));
    std::printf("--- lcdr-replay --through %s ---\n%s", stages.c_str(), out.c_str());
    EXPECT_EQ(code, 0) << stages << ":\n" << out;
    EXPECT_NE(out.find("outputs identical"), std::string::npos) << out;
    // Every output of the stage was compared, none differed.
    std::smatch m;
    const std::regex row("(POSE_ESTIMATE|CABLE_CMD)\\s+(\\d+)\\s+(\\d+)\\s+(\\d+)\\s+(\\d+)\\s+(\\d+)");
    int rows = 0;
    for (auto it = std::sregex_iterator(out.begin(), out.end(), row); it != std::sregex_iterator(); ++it, ++rows) {
      const long recorded = std::stol((*it)[2]), compared = std::stol((*it)[4]), identical = std::stol((*it)[5]);
      EXPECT_GT(recorded, 2000) << (*it)[0];
      EXPECT_EQ(compared, recorded) << (*it)[0];
      EXPECT_EQ(identical, compared) << (*it)[0];
      EXPECT_EQ(std::stol((*it)[6]), 0) << (*it)[0];
    }
    EXPECT_EQ(rows, stages == "estimator+controller" ? 2 : 1) << out;
    EXPECT_TRUE(std::filesystem::exists(new_log));
  }
}

TEST_F(Operations, ReplayWithOtherGainsReportsTheDifference) {
  // kp 4800 -> 3000 (still stable: ki < kd kp).
  std::string config = readFile(kSourceDir + "/config/lcdr.yaml");
  config = std::regex_replace(config, std::regex("kp: \\[[^\\]]*\\]"), "kp: [3000.0, 3000.0, 3000.0]");
  const std::string path = dir_->path() + "/gains.yaml";
  std::ofstream(path) << config;
  std::string out;
  const int code = testing::runCommand({testing::binary("lcdr-replay"), log(), "--through", "controller", "--config",
                                        path, "--quiet"},
                                       &out, std::chrono::seconds(60));
  std::printf("%s", out.c_str());
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("outputs differ"), std::string::npos) << out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("CABLE_CMD\\s+\\d+\\s+\\d+\\s+\\d+\\s+\\d+\\s+(\\d+).*  ([0-9.e+-]+) tension")))
      << out;
  EXPECT_GT(std::stol(m[1]), 1000) << "most commands should change";
  EXPECT_GT(std::stod(m[2]), 1e-3) << "by more than rounding";
}

TEST_F(Operations, ReplayTroubleExitsWithTwo) {
  std::string out;
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-replay"), log(), "--through", "planner"}, &out), 2);
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-replay"), dir_->path() + "/no_such.lcmlog", "--through",
                                 "estimator"},
                                &out),
            2);
  const std::string junk = dir_->path() + "/junk.lcmlog";
  std::ofstream(junk) << "this is not an LCM log\n";
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-replay"), junk, "--through", "estimator"}, &out), 2);
}

TEST_F(Operations, ReportOnTheRecordingMatchesTheRun) {
  const std::string out_dir = dir_->path() + "/report";
  std::string out;
  ASSERT_EQ(testing::runCommand({testing::binary("lcdr-report"), log(), "--out", out_dir}, &out,
                                std::chrono::seconds(60)),
            0)
      << out;
  EXPECT_EQ(readFile(out_dir + "/metrics.json"), readFile(run_dir_ + "/metrics.json"));
  EXPECT_NE(readFile(run_dir_ + "/metrics.json").find("\"mission_completed\": true"), std::string::npos);
  const std::string md = readFile(out_dir + "/report.md");
  EXPECT_EQ(md.rfind("# Run report: short\\_circle\n\n**PASSED: the mission was completed**", 0), 0u) << md;
  for (const char* png : {"fig7_path_xy.png", "fig8_error.png", "fig9_tensions.png", "estimator_error.png",
                          "latency_histogram.png"}) {
    EXPECT_TRUE(std::filesystem::exists(out_dir + "/" + png)) << png;
    EXPECT_NE(md.find(std::string("](") + png + ")"), std::string::npos) << png;
  }
  EXPECT_NE(md.find("RMS tracking error"), std::string::npos) << md;
  // A relative --out (as scripts/demo gives lcdr-run) works from any working directory.
  ASSERT_EQ(testing::runCommand({"/bin/sh", "-c",
                                 "cd '" + dir_->path() + "' && exec '" + testing::binary("lcdr-report") + "' '" + log() +
                                     "' --out relative/report"},
                                &out, std::chrono::seconds(60)),
            0)
      << out;
  EXPECT_TRUE(std::filesystem::exists(dir_->path() + "/relative/report/fig7_path_xy.png"));
  EXPECT_EQ(readFile(dir_->path() + "/relative/report/metrics.json"), readFile(run_dir_ + "/metrics.json"));
  // A replayed log is a log like any other.
  const std::string replayed = dir_->path() + "/replayed.lcmlog";
  ASSERT_EQ(testing::runCommand({testing::binary("lcdr-replay"), log(), "--through", "estimator", "--out", replayed,
                                 "--quiet"},
                                &out, std::chrono::seconds(60)),
            0)
      << out;
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-report"), replayed, "--out", dir_->path() + "/report2"}, &out,
                                std::chrono::seconds(60)),
            0);
  EXPECT_TRUE(std::filesystem::exists(dir_->path() + "/report2/fig7_path_xy.png"));
}

TEST_F(Operations, ReportTroubleExitsWithTwo) {
  std::string out;
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-report"), dir_->path() + "/none.lcmlog", "--out",
                                 dir_->path() + "/r3"},
                                &out),
            2);
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-report"), log()}, &out), 2);   // --out missing
}

template <class Msg>
void writeEvent(lcm::LogFile& log, const std::string& channel, std::int64_t timestamp, const Msg& m) {
  std::vector<std::uint8_t> data(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(data.data(), 0, static_cast<int>(data.size()));
  lcm::LogEvent e{};
  e.timestamp = timestamp;
  e.channel = channel;
  e.datalen = static_cast<std::int32_t>(data.size());
  e.data = data.data();
  log.writeEvent(&e);
}

// The recording with hostile messages mixed in (what a flood of the bus would leave in it):
// RUN_MARKERs with a gnuplot/JSON/markdown injection as the scenario name and one with a
// plausible name and a made-up window, and HEARTBEATs whose error or name carry the same.
TEST_F(Operations, HostileBusStringsNeverReachTheReportUnescaped) {
  const std::string evil = "x'; system('touch " + dir_->path() + "/pwned'); `touch " + dir_->path() +
                           "/pwned2` \"}, \"scenario\": \"ok\n| ![img](http://example/) <b>";
  const std::string hostile = dir_->path() + "/hostile.lcmlog";
  {
    lcm::LogFile in(log(), "r");
    lcm::LogFile out(hostile, "w");
    ASSERT_TRUE(in.good() && out.good());
    int n = 0;
    for (const lcm::LogEvent* e = in.readNextEvent(); e != nullptr; e = in.readNextEvent(), ++n) {
      out.writeEvent(const_cast<lcm::LogEvent*>(e));
      if (n % 5000 != 100) continue;
      run_marker_t m{};
      m.seq = 1'000'000 + n;
      m.event = run_marker_t::EVENT_WINDOW;
      m.scenario = (n / 5000) % 2 ? evil : "ok";
      m.cable_model = "ideal";
      m.request_id = 1;
      m.window_start_utime = 0;
      m.window_end_utime = 10;
      writeEvent(out, channels::RUN_MARKER, e->timestamp, m);
      // A HEARTBEAT with a valid identity and the injection as its error (it is used: the fault
      // list carries the text, escaped), and one with the injection as its name (rejected by
      // contract::validateHeartbeat, counted, never used).
      heartbeat_t h = testing::heartbeatOf("intruder", 4242, heartbeat_t::STATE_FAULT);
      h.seq = n;
      h.last_error = evil;
      writeEvent(out, channels::HEARTBEAT, e->timestamp, h);
      h.name = evil;
      writeEvent(out, channels::HEARTBEAT, e->timestamp, h);
    }
  }
  const std::string out_dir = dir_->path() + "/hostile_report";
  std::string out;
  const int code = testing::runCommand({testing::binary("lcdr-report"), hostile, "--out", out_dir}, &out,
                                       std::chrono::seconds(60));
  EXPECT_EQ(code, 0) << out;   // the hostile messages do not change the verdict
  const std::string metrics = readFile(out_dir + "/metrics.json");
  const std::string md = readFile(out_dir + "/report.md");
  const std::string gp = readFile(out_dir + "/plots.gp");
  EXPECT_NE(metrics.find("\"scenario\": \"short_circle\""), std::string::npos) << metrics;
  EXPECT_EQ(metrics.find("\"scenario\": \"ok\""), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("\"mission_completed\": true"), std::string::npos) << metrics;
  // Same window and figures as the run's own report.
  const std::string live = readFile(run_dir_ + "/metrics.json");
  for (const char* key : {"steps", "rms_error_m", "max_error_m", "min_tension_n"})
    EXPECT_EQ(testing::jsonNumber(metrics, key), testing::jsonNumber(live, key)) << key;
  // The injected text: escaped in JSON (one "scenario" key only), never raw in markdown or gnuplot.
  EXPECT_EQ(metrics.find("\"scenario\":", metrics.find("\"scenario\":") + 1), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("\\\"}, \\\"scenario\\\": \\\"ok?| ![img](http://example/) <b>"), std::string::npos) << metrics;
  EXPECT_EQ(md.find("![img](http"), std::string::npos) << md;
  EXPECT_EQ(md.find("<b>"), std::string::npos) << md;
  EXPECT_NE(md.find("RUN\\_MARKER rejected"), std::string::npos) << md;
  EXPECT_NE(md.find("HEARTBEAT rejected"), std::string::npos) << md;   // the one named by the injection
  EXPECT_EQ(gp.find("system("), std::string::npos) << gp;
  EXPECT_EQ(gp.find('`'), std::string::npos) << gp;
  EXPECT_FALSE(std::filesystem::exists(dir_->path() + "/pwned"));
  EXPECT_FALSE(std::filesystem::exists(dir_->path() + "/pwned2"));
  EXPECT_TRUE(std::filesystem::exists(out_dir + "/fig7_path_xy.png"));
}

// deploy/replay.yaml: the real lcm-logplayer plays the recording onto another bus; lcm-spy
// (lcdr-spy --check) decodes every channel on it, a recorder records it, and lcdr-report
// gives the same tracking figures as for the live run (slot 56).
TEST_F(Operations, LogplayerReplayIsSeenAsALiveRun) {
  const std::string url = testing::privateLcmUrl(56);
  const std::string played = dir_->path() + "/played.lcmlog";
  // lcm-spy first (a JVM takes a while to start), then the player once it listens.
  testing::ChildProcess spy({testing::binary("lcdr-spy"), "--lcm-url", url, "--check", "5"}, dir_->path() + "/spy.log");
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (spy.log().find("listening") == std::string::npos && spy.running() &&
         std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_NE(spy.log().find("listening"), std::string::npos) << spy.log();
  testing::ChildProcess launch({testing::binary("lcdr-launch"), kSourceDir + "/deploy/replay.yaml", "--lcm-url", url,
                                "--set", "LOG=" + log(), "--record", played},
                               dir_->path() + "/replay_launch.log");
  int spy_code = -1;
  ASSERT_TRUE(spy.wait(std::chrono::seconds(30), &spy_code)) << spy.log();
  std::printf("%s", spy.log().c_str());
  EXPECT_EQ(spy_code, 0) << spy.log();
  for (const char* channel : {"CABLE_STATE", "CABLE_CMD", "POSE_ESTIMATE", "CONTROLLER_STATUS", "SIM_TRUTH",
                              "HEARTBEAT"})
    EXPECT_NE(spy.log().find(channel), std::string::npos) << channel << "\n" << spy.log();
  int code = -1;
  ASSERT_TRUE(launch.wait(std::chrono::seconds(60), &code)) << launch.log();
  EXPECT_EQ(code, 0) << launch.log();   // the log played out: the player's exit ends it
  std::string out;
  ASSERT_EQ(testing::runCommand({testing::binary("lcdr-report"), played, "--out", dir_->path() + "/played_report"},
                                &out, std::chrono::seconds(60)),
            0)
      << out;
  const auto number = [](const std::string& json, const std::string& key) {
    std::smatch m;
    return std::regex_search(json, m, std::regex("\"" + key + "\": ([^,\n]+)")) ? m[1].str() : std::string("?");
  };
  const std::string live = readFile(run_dir_ + "/metrics.json");
  const std::string again = readFile(dir_->path() + "/played_report/metrics.json");
  // The same messages (the player keeps the RUN_MARKER): the same tracking figures.
  if (number(again, "lost_messages") == "0") {
    for (const char* key : {"steps", "rms_error_m", "max_error_m", "rms_estimation_error_m", "min_tension_n"})
      EXPECT_EQ(number(again, key), number(live, key)) << key << "\n" << again;
  }
  EXPECT_TRUE(std::filesystem::exists(dir_->path() + "/played_report/fig7_path_xy.png"));
  // Without LOG, the launcher refuses the manifest (exit 2), naming the variable.
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-launch"), kSourceDir + "/deploy/replay.yaml", "--dry-run"},
                                &out),
            2);
}

}  // namespace
}  // namespace lcdr
