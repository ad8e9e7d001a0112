// Faults and hostile input, end to end: the real processes (deploy/sim.yaml through lcdr-run),
// figures from SIM_TRUTH in the recording.
//   - a flood of hostile datagrams on every channel (lcdr-fuzz) during the ideal circle, against
//     the same circle without it (lockstep);
//   - the estimator stopped for 50 ms and for 200 ms, and killed and restarted by lcdr-launch,
//     mid-circle in real time: the controller rides through on its own estimate;
//   - the controller killed mid-circle in real time: the actuator layer stops the platform taut.
// LCM slots 46..49, 57 and 99 (tests/CMakeLists.txt).
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/config/config.h"
#include "lcdr/contract/messages.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

const std::string kSourceDir = LCDR_SOURCE_DIR;

struct RunResult {
  int exit_code = -1;
  std::string metrics, log, dir;
};

RunResult runScenario(const std::string& scenario, int slot, const std::vector<std::string>& extra, testing::TempDir& dir,
                bool fuzz = false) {
  RunResult r;
  r.dir = dir.path() + "/" + scenario;
  const std::string url = testing::privateLcmUrl(slot);
  std::vector<std::string> argv = {testing::binary("lcdr-run"), kSourceDir + "/config/scenarios/" + scenario + ".yaml",
                                   "--out", r.dir, "--lcm-url", url, "--timeout", "240"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  testing::ChildProcess run(argv, dir.path() + "/" + scenario + ".log");
  std::unique_ptr<testing::ChildProcess> flood;
  if (fuzz) {
    // 2 kHz on each of the 12 channels for the whole run, from the start.
    flood = std::make_unique<testing::ChildProcess>(
        std::vector<std::string>{testing::binary("lcdr-fuzz"), "--lcm-url", url, "--rate-hz", "2000", "--duration", "60",
                                 "--seed", "11"},
        dir.path() + "/fuzz.log");
  }
  EXPECT_TRUE(run.wait(std::chrono::seconds(300), &r.exit_code)) << run.log();
  if (flood) flood->stop();
  r.log = run.log();
  r.metrics = testing::readFile(r.dir + "/metrics.json");
  std::printf("%s: exit %d\n%s\n", scenario.c_str(), r.exit_code, r.metrics.c_str());
  return r;
}

bool completed(const std::string& json) { return json.find("\"mission_completed\": true") != std::string::npos; }

double metric(const std::string& json, const std::string& key) { return testing::jsonNumber(json, key); }

// The sim time of a process fault, from lcdr-run's log ("... at sim t = 2.301 s").
double faultTime(const std::string& log) {
  std::smatch m;
  const std::regex re("process fault: SIG(STOP|KILL) .* at sim t = ([0-9.]+) s");
  return std::regex_search(log, m, re) ? std::stod(m[2]) : -1.0;
}

struct TruthAfter {
  double min_tension_n = std::numeric_limits<double>::infinity();
  double max_move_m = 0.0;    // from the position at the fault
  double final_speed_mps = 0.0;
  int samples = 0;
};

TruthAfter truthAfter(const std::string& log_path, double t_fault_s) {
  TruthAfter a;
  lcm::LogFile log(log_path, "r");
  Eigen::Vector3d p0 = Eigen::Vector3d::Constant(std::nan(""));
  for (const lcm::LogEvent* e = log.good() ? log.readNextEvent() : nullptr; e != nullptr; e = log.readNextEvent()) {
    if (e->channel != "SIM_TRUTH") continue;
    sim_truth_t t;
    if (t.decode(e->data, 0, e->datalen) < 0 || t.num_cables != 9 || t.utime < 0) continue;
    if (t.utime * 1e-6 < t_fault_s) continue;
    const Eigen::Vector3d p(t.position_m[0], t.position_m[1], t.position_m[2]);
    if (!p.allFinite()) continue;
    if (!p0.allFinite()) p0 = p;
    ++a.samples;
    a.max_move_m = std::max(a.max_move_m, (p - p0).norm());
    for (double x : t.tension_n) a.min_tension_n = std::min(a.min_tension_n, x);
    a.final_speed_mps = Eigen::Vector3d(t.velocity_mps[0], t.velocity_mps[1], t.velocity_mps[2]).norm();
  }
  return a;
}

TEST(Faults, AFloodOfHostileDatagramsChangesNothing) {
  testing::TempDir dir;
  const RunResult clean = runScenario("paper_circle", 46, {}, dir);
  ASSERT_EQ(clean.exit_code, 0) << clean.log;
  testing::TempDir dir2;
  const RunResult flooded = runScenario("paper_circle", 47, {}, dir2, /*fuzz=*/true);
  EXPECT_EQ(flooded.exit_code, 0) << flooded.log;
  EXPECT_TRUE(completed(flooded.metrics)) << flooded.metrics;
  const double rms_clean = metric(clean.metrics, "rms_error_m");
  const double rms_flood = metric(flooded.metrics, "rms_error_m");
  std::printf("RMS error from SIM_TRUTH: clean %.3g m, under the flood %.3g m (ratio %.2f)\n", rms_clean, rms_flood,
              rms_flood / rms_clean);
  // The flood must not cost the mission: completed (path bound 0.5 mm), and at most twice the
  // clean RMS (ratios 0.99-1.02 seen beside two builds). A sample whose estimate the flood delays
  // beyond control.estimate_wait_ms is answered from the controller's own estimate, the same
  // algorithm on the same sample (docs/architecture.md, "The controller").
  EXPECT_LE(rms_flood, 2.0 * rms_clean);
  // No command answers a sample the simulator never produced, and every process counted what
  // it rejected.
  const config::LcdrConfig config = config::loadConfig(LCDR_DEFAULT_CONFIG);
  const contract::Bounds bounds = contract::boundsFor(config);
  std::set<std::int64_t> samples;
  std::vector<std::int64_t> answered;
  std::map<std::string, std::int64_t> rejections;
  lcm::LogFile log(flooded.dir + "/run.lcmlog", "r");
  ASSERT_TRUE(log.good());
  for (const lcm::LogEvent* e = log.readNextEvent(); e != nullptr; e = log.readNextEvent()) {
    if (e->channel == "CABLE_STATE") {
      cable_state_t s;
      try {
        if (s.decode(e->data, 0, e->datalen) < 0) continue;
      } catch (const std::exception&) {
        continue;
      }
      const contract::CableStateCheck c = contract::checkCableState(s, bounds);
      if (c.ok() && c.bad_winches == 0) samples.insert(s.utime);
    } else if (e->channel == "CABLE_CMD") {
      cable_cmd_t c;
      try {
        if (c.decode(e->data, 0, e->datalen) < 0) continue;
      } catch (const std::exception&) {
        continue;
      }
      bool finite = c.num_cables == 9;
      for (double t : c.cable_tension_n) finite = finite && std::isfinite(t) && t >= 0.0;
      if (finite && c.mode >= 0 && c.mode <= 2) answered.push_back(c.sensor_utime);
    } else if (e->channel == "HEARTBEAT") {
      heartbeat_t h;
      try {
        if (h.decode(e->data, 0, e->datalen) < 0 || !contract::validateHeartbeat(h).empty()) continue;
      } catch (const std::exception&) {
        continue;
      }
      std::int64_t n = 0;
      for (int i = 0; i < h.num_counters; ++i) {
        const std::string& name = h.counter_names[static_cast<std::size_t>(i)];
        if (name == "decode_errors" || name.find("rejected") != std::string::npos) n += h.counter_values[static_cast<std::size_t>(i)];
      }
      rejections[h.name] = std::max(rejections[h.name], n);
    }
  }
  ASSERT_GT(answered.size(), 1000u);
  for (std::int64_t u : answered) ASSERT_TRUE(samples.count(u)) << "a CABLE_CMD answers sample " << u;
  for (const char* p : {"sim", "estimator", "controller", "planner"}) {
    EXPECT_GT(rejections[p], 100) << p << " counted no rejections";
    std::printf("%s rejected %lld messages\n", p, static_cast<long long>(rejections[p]));
  }
}

// The smallest tension any TRACK or HOLD command asked for after t_s (sim time).
double minCommandedTension(const std::string& log_path, double t_s) {
  double lowest = std::numeric_limits<double>::infinity();
  lcm::LogFile log(log_path, "r");
  for (const lcm::LogEvent* e = log.good() ? log.readNextEvent() : nullptr; e != nullptr; e = log.readNextEvent()) {
    if (e->channel != "CABLE_CMD") continue;
    cable_cmd_t c;
    if (c.decode(e->data, 0, e->datalen) < 0 || c.mode == cable_cmd_t::MODE_DISABLED || c.sensor_utime * 1e-6 < t_s) continue;
    for (double t : c.cable_tension_n) lowest = std::min(lowest, t);
  }
  return lowest;
}

// An estimator fault the controller must ride through: the circle completes within the path
// bound (2 mm wanted, the mission's 0.5 mm bound is what `completed` checks), every command at
// or above t_min and every true tension near it, and the ride-through reported.
void expectRiddenThrough(const RunResult& r, const char* what) {
  const double t_fault = faultTime(r.log);
  ASSERT_GT(t_fault, 0.0) << r.log;
  const TruthAfter after = truthAfter(r.dir + "/run.lcmlog", t_fault);
  const double commanded = minCommandedTension(r.dir + "/run.lcmlog", t_fault);
  const config::LcdrConfig config = config::loadConfig(LCDR_DEFAULT_CONFIG);
  std::printf("%s at %.3f s: RMS %.3g m, max error %.3g m, min true tension %.2f N (after the fault: %.2f N), min "
              "commanded %.2f N\n",
              what, t_fault, metric(r.metrics, "rms_error_m"), metric(r.metrics, "max_error_m"),
              metric(r.metrics, "min_tension_n"), after.min_tension_n, commanded);
  EXPECT_EQ(r.exit_code, 0) << r.log;
  EXPECT_TRUE(completed(r.metrics)) << r.metrics;
  EXPECT_LE(metric(r.metrics, "max_error_m"), 2e-3);
  EXPECT_GE(commanded, config.limits.t_min_n - 1e-9);
  // The true tension of an elastic cable rings about its command by up to ~1 N in a clean run.
  EXPECT_GE(metric(r.metrics, "min_tension_n"), 15.0);
  EXPECT_NE(r.metrics.find("own kinematics"), std::string::npos) << "the ride-through is not in the faults list";
}

TEST(Faults, EstimatorStoppedFor50msMidCircleIsRiddenThrough) {
  testing::TempDir dir;
  const RunResult r = runScenario("fault_estimator_stop_50ms", 99, {"--mode", "realtime"}, dir);
  EXPECT_NE(r.log.find("SIGCONT"), std::string::npos) << r.log;
  expectRiddenThrough(r, "estimator stopped for 50 ms");
}

TEST(Faults, EstimatorStoppedFor200msMidCircleIsRiddenThrough) {
  testing::TempDir dir;
  const RunResult r = runScenario("fault_estimator_stop", 48, {"--mode", "realtime"}, dir);
  EXPECT_NE(r.log.find("SIGCONT"), std::string::npos) << r.log;
  expectRiddenThrough(r, "estimator stopped for 200 ms");
}

TEST(Faults, EstimatorKilledAndRestartedMidCircleIsRiddenThrough) {
  testing::TempDir dir;
  const RunResult r = runScenario("fault_estimator_kill", 49, {"--mode", "realtime"}, dir);
  const std::string launch = testing::readFile(r.dir + "/launch.log");
  EXPECT_NE(launch.find("restarted 'estimator'"), std::string::npos) << launch;
  expectRiddenThrough(r, "estimator killed and restarted");
}

TEST(Faults, ControllerKilledMidCircleTheRobotStopsTautAndRunsOn) {
  testing::TempDir dir;
  const RunResult r = runScenario("fault_controller_kill", 57, {"--mode", "realtime"}, dir);
  const double t_fault = faultTime(r.log);
  ASSERT_GT(t_fault, 0.0) << r.log;
  // Not completed (the controller is gone), and said so.
  EXPECT_EQ(r.exit_code, 1) << r.log;
  EXPECT_FALSE(completed(r.metrics));
  // The robot side ran on (SIM_TRUTH to the end) and stopped the platform taut, close by.
  const TruthAfter after = truthAfter(r.dir + "/run.lcmlog", t_fault);
  std::printf("controller killed at %.3f s: the platform moved %.2f mm, min tension %.2f N, final speed %.2g m/s, "
              "%d samples after\n",
              t_fault, after.max_move_m * 1e3, after.min_tension_n, after.final_speed_mps, after.samples);
  EXPECT_GT(after.samples, 3000);
  // The layer brakes from actuator.watchdog_ms (5 ms at 0.22 m/s: ~1 mm of coasting), its
  // deceleration jerk-limited: 4.55 mm and 12.8 N seen (docs/architecture.md, "Safety chain").
  EXPECT_LE(after.max_move_m, 5e-3);
  EXPECT_GE(after.min_tension_n, 10.0);
  EXPECT_LT(after.final_speed_mps, 1e-3);
  const std::string launch = testing::readFile(r.dir + "/launch.log");
  EXPECT_NE(launch.find("'controller'"), std::string::npos) << launch;   // reported
}

}  // namespace
}  // namespace lcdr
