// End to end: the real processes (simulator in lockstep, estimator, controller,
// planner) started by lcdr-launch from deploy/sim.yaml, driven by lcdr-run through the
// paper's scenarios. Each scenario has its own LCM port (slots 40..49).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

const std::string kSourceDir = std::string(LCDR_DEFAULT_CONFIG).substr(0, std::string(LCDR_DEFAULT_CONFIG).rfind('/')) + "/..";

// One number (NaN for null) of metrics.json.
double metric(const std::string& json, const std::string& key) { return testing::jsonNumber(json, key); }

std::string runScenario(const std::string& name, int slot) {
  testing::TempDir dir;
  const std::string out = dir.path() + "/" + name;
  testing::ChildProcess run({testing::binary("lcdr-run"), kSourceDir + "/config/scenarios/" + name + ".yaml", "--out",
                             out, "--lcm-url", testing::privateLcmUrl(slot), "--timeout", "240"},
                            dir.path() + "/run.log");
  int code = -1;
  const bool finished = run.wait(std::chrono::seconds(300), &code);
  std::ifstream launch(out + "/launch.log");
  std::stringstream launch_log;
  launch_log << launch.rdbuf();
  EXPECT_TRUE(finished) << run.log();
  EXPECT_EQ(code, 0) << run.log() << "\n--- launch.log ---\n" << launch_log.str();
  std::ifstream in(out + "/metrics.json");
  std::stringstream ss;
  ss << in.rdbuf();
  std::printf("%s metrics:\n%s", name.c_str(), ss.str().c_str());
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
  EXPECT_LT(metric(ss.str(), "lost_messages"), 0.01 * events["SIM_TRUTH"] * 5) << ss.str();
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

}  // namespace
}  // namespace lcdr
