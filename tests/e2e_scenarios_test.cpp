// End to end: the real processes (simulator in lockstep, estimator, controller,
// planner) started by lcdr-launch from deploy/sim.yaml, driven by lcdr-run through the
// paper's scenarios. Each scenario has its own LCM port (slots 40..49). Every run must
// complete its mission by lcdr-run's verdict (exit 0, mission_completed true: the truth
// within 0.5 mm of the mission's path, no HOLD, no slack cable); one run whose controller is
// put into HOLD mid-circle must be reported as not completed (exit 1).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/channels.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

const std::string kSourceDir = std::string(LCDR_DEFAULT_CONFIG).substr(0, std::string(LCDR_DEFAULT_CONFIG).rfind('/')) + "/..";

// One number (NaN for null) of metrics.json.
double metric(const std::string& json, const std::string& key) { return testing::jsonNumber(json, key); }

bool completed(const std::string& json) { return json.find("\"mission_completed\": true") != std::string::npos; }

// Runs lcdr-run on a scenario file; `during` is called with the run's LCM URL while it runs
// (it returns when it is done with the bus). Checks the exit code against the verdict.
// `foreign_publisher`: the test itself publishes on a channel of the run, whose seq numbers
// then read as losses (the accounting cannot tell publishers of one channel apart).
std::string runScenarioFile(const std::string& name, const std::string& file, int slot, int expected_code,
                            const std::function<void(const std::string&)>& during = nullptr,
                            bool foreign_publisher = false) {
  testing::TempDir dir;
  const std::string out = dir.path() + "/" + name;
  const std::string url = testing::privateLcmUrl(slot);
  const auto t0 = std::chrono::steady_clock::now();
  testing::ChildProcess run({testing::binary("lcdr-run"), file, "--out", out, "--lcm-url", url, "--timeout", "240"},
                            dir.path() + "/run.log");
  if (during) during(url);
  int code = -1;
  const bool finished = run.wait(std::chrono::seconds(300), &code);
  std::printf("%s: lcdr-run took %.1f s of wall time, exit %d\n", name.c_str(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), code);
  std::ifstream launch(out + "/launch.log");
  std::stringstream launch_log;
  launch_log << launch.rdbuf();
  EXPECT_TRUE(finished) << run.log();
  EXPECT_EQ(code, expected_code) << run.log() << "\n--- launch.log ---\n" << launch_log.str();
  std::ifstream in(out + "/metrics.json");
  std::stringstream ss;
  ss << in.rdbuf();
  std::printf("%s metrics:\n%s", name.c_str(), ss.str().c_str());
  // The verdict is the exit code's, on stderr and at the top of report.md.
  const std::string md_text = testing::readFile(out + "/report.md");
  EXPECT_EQ(completed(ss.str()), expected_code == 0) << ss.str();
  if (expected_code == 0) {
    EXPECT_NE(md_text.find("**PASSED: the mission was completed**"), std::string::npos) << md_text.substr(0, 400);
  } else {
    EXPECT_NE(md_text.find("**FAILED: the mission was not completed"), std::string::npos) << md_text.substr(0, 400);
    EXPECT_NE(run.log().find("lcdr-run: not completed: "), std::string::npos) << run.log();
  }
  // Every run is recorded with lcm-logger, all channels, and the report is made from the
  // recording. The recorder runs under SCHED_FIFO where allowed (launch/recorder.h) and
  // then keeps up with the lockstep chain (0 lost in our runs); on a machine loaded far
  // beyond the tests' own load it may still lose a few messages, which the analysis
  // counts (lost_messages) and leaves out (incomplete_steps). More than 1 % would make the
  // figures meaningless.
  std::map<std::string, int> events;
  {
    lcm::LogFile log(out + "/run.lcmlog", "r");
    EXPECT_TRUE(log.good()) << "no run.lcmlog";
    for (const lcm::LogEvent* e = log.good() ? log.readNextEvent() : nullptr; e != nullptr; e = log.readNextEvent()) {
      ++events[e->channel];
    }
  }
  for (const char* channel : {"CABLE_STATE", "CABLE_CMD", "POSE_ESTIMATE", "CONTROLLER_STATUS", "SIM_TRUTH",
                              "TRAJECTORY", "PLANNER_STATUS", "HEARTBEAT", "RUN_MARKER"}) {
    EXPECT_GT(events[channel], 0) << channel << " not recorded";
  }
  const bool realtime_recorder = run.log().find("recorder under SCHED_FIFO") != std::string::npos;
  EXPECT_LT(metric(ss.str(), "incomplete_steps"), 0.01 * metric(ss.str(), "steps")) << ss.str();
  if (!foreign_publisher) {
    EXPECT_LT(metric(ss.str(), "lost_messages"), 0.01 * events["SIM_TRUTH"] * 5) << ss.str();
  }
  std::printf("%s: the log holds %d SIM_TRUTH of %g steps (real-time recorder: %s)\n", name.c_str(),
              events["SIM_TRUTH"], metric(ss.str(), "steps"), realtime_recorder ? "yes" : "no");
  // The report: every plot, and report.md showing them.
  std::vector<std::string> pngs = {"fig7_path_xy.png", "fig8_error.png", "fig9_tensions.png", "estimator_error.png",
                                   "latency_histogram.png"};
  if (!std::isnan(metric(ss.str(), "settling_time_s"))) pngs.push_back("fig10_disturbance.png");
  std::ifstream md_in(out + "/report.md");
  std::stringstream md;
  md << md_in.rdbuf();
  for (const auto& png : pngs) {
    EXPECT_TRUE(std::filesystem::exists(out + "/" + png)) << png << " missing";
    EXPECT_GT(std::filesystem::exists(out + "/" + png) ? std::filesystem::file_size(out + "/" + png) : 0u, 5000u)
        << png;
    EXPECT_NE(md.str().find("](" + png + ")"), std::string::npos) << "report.md does not show " << png;
  }
  return ss.str();
}

std::string runScenario(const std::string& name, int slot) {
  return runScenarioFile(name, kSourceDir + "/config/scenarios/" + name + ".yaml", slot, 0);
}

TEST(EndToEnd, PaperCircleIdealCables) {
  const std::string m = runScenario("paper_circle", 40);
  EXPECT_LE(metric(m, "rms_error_m"), 0.05e-3);
  EXPECT_GE(metric(m, "min_tension_n"), 20.0 - 1e-6);   // Fig. 9: every tension above t_min
  EXPECT_GT(metric(m, "steps"), 4900);                  // the whole 5 s circle was seen
  // missed_deadlines (lockstep steps re-sent after a wait for CABLE_CMD) is a timing figure
  // of the machine, printed above, not asserted: the lockstep simulator waits, so a late
  // command does not change the physics.
}

TEST(EndToEnd, PaperCircleElasticCables) {
  const std::string m = runScenario("paper_circle_elastic", 41);
  EXPECT_LE(metric(m, "rms_error_m"), 0.5e-3);
  // The estimator publishes what it identified, and the report shows it: here the model's own
  // cables (docs/model.md §10).
  EXPECT_NEAR(metric(m, "compliance_scale"), 1.0, 0.02) << m;
  EXPECT_GT(metric(m, "min_tension_n"), 0.0);   // no slack cable
  EXPECT_GT(metric(m, "steps"), 4900);
}

TEST(EndToEnd, PaperDisturbanceSettlesWithinPoint3Seconds) {
  const std::string m = runScenario("paper_disturbance", 42);
  EXPECT_LE(metric(m, "settling_time_s"), 0.3);
  EXPECT_GT(metric(m, "disturbance_peak_error_m"), 0.5e-3);   // the step did push
}

TEST(EndToEnd, ElasticDisturbanceSettlesWithinPoint3Seconds) {
  const std::string m = runScenario("disturbance_elastic", 43);
  EXPECT_LE(metric(m, "settling_time_s"), 0.3);
  EXPECT_GT(metric(m, "disturbance_peak_error_m"), 0.5e-3);   // the step did push
  EXPECT_GT(metric(m, "min_tension_n"), 0.0);                 // no slack cable
}

// SIM_TRUTH from someone else on the bus with absurd times (9223372036854 s, as one hostile sender sent, an
// hour ahead): lcdr-run keeps the simulator's clock (it sends the mission at the settle
// time, not never), the analysis keeps the simulator's truth, and the mission completes.
TEST(EndToEnd, HostileSimTruthDoesNotBecomeTheRunnersClock) {
  testing::TempDir dir;
  const std::string scenario = dir.path() + "/short_circle.yaml";
  std::ofstream(scenario) << "name: short_circle\n"
                             "description: the paper's circle in 2 s, with a hostile SIM_TRUTH sender\n"
                             "cable_model: ideal\n"
                             "start_pos_m: [0, 0, -0.4]\n"
                             "settle_s: 0.2\n"
                             "after_s: 0.2\n"
                             "mission:\n"
                             "  kind: circle\n"
                             "  center_m: [-0.1, 0, -0.4]\n"
                             "  radius_m: 0.1\n"
                             "  duration_s: 2.0\n";
  int sent = 0;
  testing::TempDir run_dir;
  const std::string m = runScenarioFile("short_circle", scenario, 45, 0, [&](const std::string& url) {
    lcm::LCM lcm(url);
    ASSERT_TRUE(lcm.good());
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(4);
    while (std::chrono::steady_clock::now() < until) {
      for (std::int64_t utime : {std::int64_t{9'223'372'036'854'775'000}, std::int64_t{3'600'000'000}}) {
        sim_truth_t t{};
        t.utime = utime;
        t.seq = sent;
        t.position_m[2] = -0.4;
        t.orientation_wxyz[0] = 1.0;
        t.num_cables = 9;
        t.tension_n.assign(9, 20.0);
        lcm.publish(channels::SIM_TRUTH, &t);
        ++sent;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }, true);
  std::printf("hostile SIM_TRUTH sent: %d\n", sent);
  EXPECT_GT(sent, 100);
  EXPECT_GT(metric(m, "steps"), 1900) << m;
  EXPECT_LE(metric(m, "rms_error_m"), 0.05e-3) << m;
}

// An operator HOLD 0.8 s into a 2 s circle: the controller holds its setpoint (its own error
// stays small), the platform stops, the mission is not completed. lcdr-run must say so.
TEST(EndToEnd, HoldMidCircleIsReportedAsNotCompleted) {
  testing::TempDir dir;
  const std::string scenario = dir.path() + "/hold_circle.yaml";
  std::ofstream(scenario) << "name: hold_circle\n"
                             "description: the paper's circle in 2 s, held by the operator mid-circle\n"
                             "cable_model: ideal\n"
                             "start_pos_m: [0, 0, -0.4]\n"
                             "settle_s: 0.2\n"
                             "after_s: 0.2\n"
                             "mission:\n"
                             "  kind: circle\n"
                             "  center_m: [-0.1, 0, -0.4]\n"
                             "  radius_m: 0.1\n"
                             "  duration_s: 2.0\n";
  std::int64_t hold_sent_at = -1;
  const std::string m = runScenarioFile("hold_circle", scenario, 44, 1, [&](const std::string& url) {
    lcm::LCM lcm(url);
    ASSERT_TRUE(lcm.good());
    std::int64_t first_track = -1, latest = -1;
    struct Handler {
      std::int64_t* first_track;
      std::int64_t* latest;
      void on(const lcm::ReceiveBuffer*, const std::string&, const controller_status_t* s) {
        *latest = s->sensor_utime;
        if (s->mode == controller_status_t::MODE_TRACK && s->trajectory_id > 0 && *first_track < 0)
          *first_track = s->sensor_utime;
      }
    } handler{&first_track, &latest};
    lcm.subscribe(channels::CONTROLLER_STATUS, &Handler::on, &handler);
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    int sent = 0;
    while (sent < 3 && std::chrono::steady_clock::now() < give_up) {
      lcm.handleTimeout(10);
      if (first_track >= 0 && latest >= first_track + 800'000) {
        control_mode_t mode{};
        mode.utime = latest;
        mode.seq = sent;
        mode.mode = control_mode_t::MODE_HOLD;
        mode.reason = "e2e test: operator hold mid-circle";
        lcm.publish(channels::CONTROL_MODE, &mode);
        if (sent++ == 0) hold_sent_at = latest;
      }
    }
  });
  ASSERT_GE(hold_sent_at, 0) << "the circle was never tracked";
  std::printf("HOLD sent at sim t = %.3f s\n", hold_sent_at * 1e-6);
  EXPECT_NE(m.find("CONTROL_MODE HOLD: e2e test: operator hold mid-circle"), std::string::npos) << m;   // in faults
  EXPECT_NE(m.find("the controller was in HOLD at t = "), std::string::npos) << m;   // in failures, with its reason
  EXPECT_NE(m.find("(HOLD: CONTROL_MODE HOLD: e2e test"), std::string::npos) << m;
  // The platform stopped while the path went on: the true error is tens of mm.
  EXPECT_GT(metric(m, "max_error_m"), 5e-3) << m;
}

}  // namespace
}  // namespace lcdr
