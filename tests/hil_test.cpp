// Hardware in the loop: the drive gateway against the simulator as six emulated
// CiA 402 drives on a unix-domain test bus (in a per-test TempDir), with the real estimator,
// controller and planner. LCM slots 80..89.
//   - the paper's circle on the HIL chain through lcdr-run --deploy deploy/hil.yaml, and the
//     same scenario on the plain simulator deployment (deploy/sim.yaml) in the same test, for
//     the latency comparison (printed, not asserted);
//   - a drive fault injected in an emulated drive mid-run: quick stop of all drives, reported
//     in CABLE_STATE, no further torque;
//   - the gateway's watchdog: the controller is killed (SIGKILL), the gateway holds, then stops
//     tension-controlled (drives enabled, every cable taut, from SIM_TRUTH); a restarted
//     controller resumes with its first HOLD for the current sample.
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

const std::string kSourceDir = LCDR_SOURCE_DIR;

// One number (NaN for null) of metrics.json.
double metric(const std::string& json, const std::string& key) { return testing::jsonNumber(json, key); }

using testing::readFile;

struct RunResult {
  std::string metrics, launch_log;
};

// The HIL chain runs in real time (SYNC at 1 kHz from the wall clock), so on a shared, loaded
// machine it needs real-time scheduling: the run is started with chrt -f 10 (inherited by the
// launcher and every process). Without it, a 5 ms scheduling gap makes the controller declare
// its estimate stale and latch HOLD (deploy/README.md, "Timing").
bool realtimeAvailable(std::string* why) {
  std::string out;
  if (testing::runCommand({"/usr/bin/chrt", "-f", "10", "/bin/true"}, &out) == 0) return true;
  *why = "chrt -f 10 is not permitted here (needs CAP_SYS_NICE)";
  return false;
}

RunResult runScenario(const std::string& scenario, const std::string& manifest, int slot, const testing::TempDir& dir,
                      const std::string& tag) {
  const std::string out = dir.path() + "/" + tag;
  testing::ChildProcess run({"/usr/bin/chrt", "-f", "10", testing::binary("lcdr-run"),
                             kSourceDir + "/config/scenarios/" + scenario + ".yaml", "--deploy",
                             kSourceDir + "/deploy/" + manifest, "--out", out, "--lcm-url", testing::privateLcmUrl(slot),
                             "--timeout", "120"},
                            dir.path() + "/" + tag + ".log", {"BUS=unix:" + dir.path() + "/bus.sock"});
  int code = -1;
  const bool finished = run.wait(std::chrono::seconds(150), &code);
  RunResult r;
  r.launch_log = readFile(out + "/launch.log");
  EXPECT_TRUE(finished) << run.log();
  EXPECT_EQ(code, 0) << run.log() << "\n--- launch.log ---\n" << r.launch_log;
  r.metrics = readFile(out + "/metrics.json");
  std::printf("%s on %s metrics:\n%s\n", scenario.c_str(), manifest.c_str(), r.metrics.c_str());
  return r;
}

TEST(Hil, PaperCircleElasticOnTheHilChainAndLatencyAgainstThePlainSimulator) {
  std::string why;
  if (!realtimeAvailable(&why)) GTEST_SKIP() << "the HIL circle needs real-time scheduling: " << why;
  testing::TempDir dir;
  const RunResult hil = runScenario("paper_circle_elastic", "hil.yaml", 80, dir, "hil");
  EXPECT_LE(metric(hil.metrics, "rms_error_m"), 1.0e-3);
  EXPECT_GT(metric(hil.metrics, "min_tension_n"), 0.0);   // no slack cable
  EXPECT_GT(metric(hil.metrics, "steps"), 4900);           // the whole 5 s circle was seen
  std::smatch m;
  const std::regex gw("CABLE_STATE->RPDO p50 ([0-9]+) us p99 ([0-9]+) us");
  const bool found = std::regex_search(hil.launch_log, m, gw);
  EXPECT_TRUE(found) << "the gateway's latency line is missing:\n" << hil.launch_log;
  const RunResult sim = runScenario("paper_circle_elastic", "sim.yaml", 81, dir, "sim");
  // The runner's figures come from the recorder's time stamps; with the chain at SCHED_FIFO
  // 10 above the recorder (and the kernel's packet delivery) they are not reliable (the
  // report says so); the gateway measures CABLE_STATE -> RPDO itself, on its own clock.
  std::printf(
      "HIL latency: CABLE_STATE -> CABLE_CMD p50 %.0f us, p99 %.0f us (recorder, unreliable under chrt); "
      "CABLE_STATE -> RPDO on the bus "
      "p50 %s us, p99 %s us (gateway)\nplain simulator (lockstep): CABLE_STATE -> CABLE_CMD p50 %.0f us, p99 %.0f us\n"
      "HIL circle: RMS error %.3f mm, min tension %.2f N; plain simulator: RMS error %.3f mm, min tension %.2f N\n",
      metric(hil.metrics, "loop_latency_us_p50"), metric(hil.metrics, "loop_latency_us_p99"),
      found ? m[1].str().c_str() : "?", found ? m[2].str().c_str() : "?", metric(sim.metrics, "loop_latency_us_p50"),
      metric(sim.metrics, "loop_latency_us_p99"), metric(hil.metrics, "rms_error_m") * 1e3,
      metric(hil.metrics, "min_tension_n"), metric(sim.metrics, "rms_error_m") * 1e3, metric(sim.metrics, "min_tension_n"));
}

// `argv` under chrt -f 10 where that is allowed: the HIL chain runs on the wall clock and
// its safety (the actuator watchdog and safe stop, latched quick stops) trips when a loaded
// machine starves a process for that long (see realtimeAvailable).
std::vector<std::string> realtime(std::vector<std::string> argv) {
  std::string why;
  static const bool allowed = realtimeAvailable(&why);
  if (allowed) argv.insert(argv.begin(), {"/usr/bin/chrt", "-f", "10"});
  return argv;
}

// The HIL chain without the planner (the controller holds the start pose), each process
// started by the test and stopped by PID.
struct Chain {
  Chain(int slot, const std::string& drive_fault)
      : url(testing::privateLcmUrl(slot)), bus("unix:" + dir.path() + "/bus.sock"), node("hil_test", url) {
    const std::string cfg = LCDR_DEFAULT_CONFIG;
    sim = std::make_unique<testing::ChildProcess>(
        realtime(std::vector<std::string>{testing::binary("lcdr-sim"), "--drives", "canopen", "--bus", bus, "--cable-model",
                                 "elastic", "--inject-drive-fault", drive_fault, "--config", cfg, "--lcm-url", url}),
        dir.path() + "/sim.log");
    gateway = std::make_unique<testing::ChildProcess>(
        realtime(std::vector<std::string>{testing::binary("lcdr-drive-gateway"), "--bus", bus, "--config", cfg, "--lcm-url", url}),
        dir.path() + "/gateway.log");
    estimator = std::make_unique<testing::ChildProcess>(
        realtime(std::vector<std::string>{testing::binary("lcdr-estimator"), "--config", cfg, "--cable-model", "elastic",
                                 "--lcm-url", url}),
        dir.path() + "/estimator.log");
    controller = std::make_unique<testing::ChildProcess>(
        realtime(std::vector<std::string>{testing::binary("lcdr-controller"), "--config", cfg, "--lcm-url", url}),
        dir.path() + "/controller.log");
    node.subscribe<cable_state_t>(channels::CABLE_STATE, [this](const cable_state_t& s) { states.push_back(s); });
    node.subscribe<sim_truth_t>(channels::SIM_TRUTH, [this](const sim_truth_t& t) { truths.push_back(t); });
    node.subscribe<heartbeat_t>(channels::HEARTBEAT, [this](const heartbeat_t& h) {
      if (h.name == "drive_gateway") gateway_beat = h;
    });
  }

  // Handles LCM until `done` or the timeout (wall seconds); true if done.
  template <typename F>
  bool until(F done, double timeout_s) {
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < give_up) {
      node.handle(10);
      if (done()) return true;
    }
    return false;
  }

  std::string logs() const {
    return "--- sim ---\n" + sim->log() + "--- gateway ---\n" + gateway->log() + "--- controller ---\n" +
           controller->log() + "--- estimator ---\n" + estimator->log();
  }

  std::int64_t counter(const std::string& name) const {
    for (int i = 0; i < gateway_beat.num_counters; ++i) {
      if (gateway_beat.counter_names[static_cast<std::size_t>(i)] == name) {
        return gateway_beat.counter_values[static_cast<std::size_t>(i)];
      }
    }
    return -1;
  }

  testing::TempDir dir;
  std::string url, bus;
  lcmio::Node node;
  std::unique_ptr<testing::ChildProcess> sim, gateway, estimator, controller;
  std::vector<cable_state_t> states;
  std::vector<sim_truth_t> truths;
  heartbeat_t gateway_beat{};
};

bool allEnabled(const cable_state_t& s) {
  for (auto d : s.drive_state) {
    if (d != cable_state_t::DRIVE_OPERATION_ENABLED) return false;
  }
  return s.actuator_mode == cable_state_t::ACT_HOLD || s.actuator_mode == cable_state_t::ACT_TRACK;
}

TEST(Hil, DriveFaultMidRunQuickStopsAllDrivesReportedNoFurtherTorque) {
  Chain c(82, "2:1.0");   // winch 2's drive: over-current (0x2310) at sim t = 1 s
  ASSERT_TRUE(c.until([&] { return !c.states.empty() && allEnabled(c.states.back()); }, 20.0)) << c.logs();
  const std::int64_t fault_utime = 1'000'000;
  ASSERT_TRUE(c.until([&] { return c.states.back().utime > fault_utime + 300'000; }, 20.0)) << c.logs();
  // From a few cycles after the fault on: braked, winch 2 in fault, the others in quick stop,
  // and no torque anywhere (torque actual 0x6077 = 0 -> tension estimate 0).
  int checked = 0;
  for (const cable_state_t& s : c.states) {
    if (s.utime < fault_utime + 20'000) continue;
    ++checked;
    ASSERT_EQ(s.actuator_mode, cable_state_t::ACT_BRAKED) << s.utime;
    EXPECT_EQ(s.drive_state[1], cable_state_t::DRIVE_FAULT) << s.utime;
    EXPECT_TRUE(s.fault[1] & cable_state_t::FAULT_DRIVE) << s.utime;
    for (std::size_t w = 0; w < 6; ++w) {
      EXPECT_EQ(s.tension_n[w], 0.0) << "torque on winch " << w + 1 << " at " << s.utime;
      EXPECT_TRUE(s.fault[w] & cable_state_t::FAULT_BRAKED);
      if (w != 1) {
        EXPECT_EQ(s.drive_state[w], cable_state_t::DRIVE_QUICK_STOP_ACTIVE) << w;
      }
    }
  }
  EXPECT_GT(checked, 100);
  // Before the fault the chain was holding with torque on every drive.
  bool held = false;
  for (const cable_state_t& s : c.states) held = held || (s.utime < fault_utime && allEnabled(s) && s.tension_n[1] > 10.0);
  EXPECT_TRUE(held);
  ASSERT_TRUE(c.until([&] { return c.gateway_beat.state == heartbeat_t::STATE_DEGRADED; }, 5.0)) << c.logs();
  EXPECT_NE(c.gateway_beat.last_error.find("node 2"), std::string::npos) << c.gateway_beat.last_error;
  EXPECT_EQ(c.counter("quick_stops"), 1);
  EXPECT_EQ(c.counter("nonzero_torque_while_stopped"), 0);
  EXPECT_GE(c.counter("emcy"), 1);
}

TEST(Hil, GatewayWatchdogHoldsThenStopsTautWhenTheControllerDiesAndARestartResumes) {
  Chain c(83, "none");
  ASSERT_TRUE(c.until([&] { return !c.states.empty() && allEnabled(c.states.back()) && c.states.back().utime > 500'000; },
                      20.0))
      << c.logs();
  // The gateway times each sample -> command pair itself and reports it in HEARTBEAT.
  ASSERT_TRUE(c.until([&] { return c.counter("latency_samples") > 100; }, 5.0)) << c.logs();
  EXPECT_LE(c.counter("latency_p50_us"), c.counter("latency_p99_us"));
  EXPECT_LE(c.counter("latency_p99_us"), c.counter("latency_max_us"));
  EXPECT_GE(c.counter("late_commands"), 0);
  std::printf("gateway-measured CABLE_STATE -> CABLE_CMD: p50 %lld us, p99 %lld us, max %lld us, %lld late commands\n",
              static_cast<long long>(c.counter("latency_p50_us")), static_cast<long long>(c.counter("latency_p99_us")),
              static_cast<long long>(c.counter("latency_max_us")), static_cast<long long>(c.counter("late_commands")));
  ASSERT_EQ(::kill(c.controller->pid(), SIGKILL), 0);   // the controller is gone, without a word
  c.controller->wait(std::chrono::seconds(5));
  const std::size_t from = c.states.size();
  const std::int64_t killed_utime = c.states.back().utime;
  ASSERT_TRUE(c.until([&] { return c.states.back().actuator_mode == cable_state_t::ACT_BRAKED; }, 5.0)) << c.logs();
  c.until([&] { return false; }, 1.0);   // a second of the stop: the robot side keeps running
  // Sequence after the last command: holding (WATCHDOG bit, still enabled, torque on), then the
  // safe stop: ACT_BRAKED (latched), the drives still enabled and every winch taut.
  std::int64_t hold_start = -1, stop_at = -1;
  for (std::size_t i = from; i < c.states.size(); ++i) {
    const cable_state_t& s = c.states[i];
    if (hold_start < 0 && (s.fault[0] & cable_state_t::FAULT_WATCHDOG) && s.actuator_mode != cable_state_t::ACT_BRAKED) {
      hold_start = s.utime;
      EXPECT_TRUE(allEnabled(s));
      EXPECT_GT(s.tension_n[0], 10.0);   // the last torques are held
    }
    if (stop_at < 0 && s.actuator_mode == cable_state_t::ACT_BRAKED) stop_at = s.utime;
  }
  ASSERT_GE(hold_start, 0) << "no hold phase seen";
  ASSERT_GT(stop_at, hold_start);
  const cable_state_t& last = c.states.back();
  EXPECT_EQ(last.actuator_mode, cable_state_t::ACT_BRAKED);
  for (std::size_t w = 0; w < 6; ++w) {
    EXPECT_EQ(last.drive_state[w], cable_state_t::DRIVE_OPERATION_ENABLED) << w;
    EXPECT_GT(last.tension_n[w], 10.0) << w;
    EXPECT_TRUE(last.fault[w] & cable_state_t::FAULT_WATCHDOG);
    EXPECT_FALSE(last.fault[w] & cable_state_t::FAULT_BRAKED);
  }
  // From SIM_TRUTH: no true cable tension below 10 N, and the platform at rest near where it was.
  double min_t = 1e9, max_dev_mm = 0.0, last_speed = 0.0;
  const sim_truth_t* at_kill = nullptr;
  for (const sim_truth_t& t : c.truths) {
    if (t.utime < killed_utime) continue;
    if (!at_kill) at_kill = &t;
    for (int k = 0; k < t.num_cables; ++k) min_t = std::min(min_t, t.tension_n[static_cast<std::size_t>(k)]);
    max_dev_mm = std::max(max_dev_mm, std::hypot(t.position_m[0] - at_kill->position_m[0], t.position_m[1] - at_kill->position_m[1],
                                                 t.position_m[2] - at_kill->position_m[2]) * 1e3);
    last_speed = std::hypot(t.velocity_mps[0], t.velocity_mps[1], t.velocity_mps[2]);
  }
  ASSERT_NE(at_kill, nullptr) << "no SIM_TRUTH after the kill";
  EXPECT_GE(min_t, 10.0);
  EXPECT_LT(max_dev_mm, 5.0);
  EXPECT_LT(last_speed, 5e-3);
  ASSERT_TRUE(c.until([&] { return c.counter("safe_stops") == 1; }, 2.0)) << c.logs();
  EXPECT_EQ(c.counter("quick_stops"), 0);
  std::printf("gateway watchdog: hold from %.3f s, safe stop at %.3f s (%.0f ms of hold); since the kill: min true "
              "tension %.2f N, largest deviation %.3f mm, final speed %.2f mm/s\n",
              hold_start * 1e-6, stop_at * 1e-6, (stop_at - hold_start) * 1e-3, min_t, max_dev_mm, last_speed * 1e3);
  // The documented restart: a new controller; its first HOLD for the current sample resumes.
  c.controller = std::make_unique<testing::ChildProcess>(
      realtime(std::vector<std::string>{testing::binary("lcdr-controller"), "--config", LCDR_DEFAULT_CONFIG, "--lcm-url",
                                        c.url}),
      c.dir.path() + "/controller2.log");
  ASSERT_TRUE(c.until([&] { return allEnabled(c.states.back()); }, 10.0)) << c.logs();
  const std::size_t resumed = c.truths.size();
  c.until([&] { return false; }, 0.5);
  double jump_mm = 0.0;
  for (std::size_t i = resumed; i < c.truths.size(); ++i) {
    const sim_truth_t& t = c.truths[i];
    jump_mm = std::max(jump_mm, std::hypot(t.position_m[0] - c.truths[resumed].position_m[0],
                                           t.position_m[1] - c.truths[resumed].position_m[1],
                                           t.position_m[2] - c.truths[resumed].position_m[2]) * 1e3);
  }
  std::printf("restarted controller: resumed HOLD, largest move over 0.5 s %.3f mm\n", jump_mm);
  EXPECT_LT(jump_mm, 1.0);
  EXPECT_EQ(c.states.back().fault[0] & cable_state_t::FAULT_WATCHDOG, 0);
}

TEST(Hil, BadArgumentsAreUsageErrors) {
  const std::string cfg = LCDR_DEFAULT_CONFIG;
  testing::TempDir dir;
  const std::string bus = "unix:" + dir.path() + "/bus.sock";
  const auto code = [&](const std::vector<std::string>& argv) {
    std::string out;
    return testing::runCommand(argv, &out, std::chrono::milliseconds(20000));
  };
  const std::string sim = testing::binary("lcdr-sim"), gw = testing::binary("lcdr-drive-gateway");
  EXPECT_EQ(code({sim, "--drives", "canopen", "--config", cfg}), 2);                                   // no --bus
  EXPECT_EQ(code({sim, "--drives", "canopen", "--bus", bus, "--cable-model", "ideal", "--config", cfg}), 2);
  EXPECT_EQ(code({sim, "--drives", "canopen", "--bus", bus, "--cable-model", "elastic", "--inject-drive-fault", "9:1",
                  "--config", cfg}),
            2);
  EXPECT_EQ(code({sim, "--drives", "canopen", "--bus", "tcp:1", "--cable-model", "elastic", "--config", cfg}), 2);
  EXPECT_EQ(code({sim, "--bus", bus, "--config", cfg}), 2);                                            // --bus without --drives
  EXPECT_EQ(code({gw, "--bus", "can0", "--config", cfg}), 2);
  EXPECT_EQ(code({gw, "--config", cfg}), 2);                                                           // --bus is required
  // Nobody on the bus: a run-time failure (exit 1) after the connect timeout.
  EXPECT_EQ(code({gw, "--bus", bus, "--connect-timeout-ms", "100", "--config", cfg, "--lcm-url", testing::privateLcmUrl(84)}), 1);
}

TEST(Hil, ManifestsResolveWithTheRunnersVariables) {
  for (const char* manifest : {"hil.yaml", "hardware.yaml"}) {
    std::string out;
    const int code = testing::runCommand({testing::binary("lcdr-launch"), kSourceDir + "/deploy/" + manifest, "--dry-run",
                                          "--set", "CABLE_MODEL=ideal", "--set", "START_POS=0,0,-0.4", "--set",
                                          "SIM_MODE=lockstep", "--set", "DURATION=0"},
                                         &out);
    EXPECT_EQ(code, 0) << manifest << ":\n" << out;
    EXPECT_NE(out.find("lcdr-drive-gateway"), std::string::npos) << out;
    if (std::string(manifest) == "hil.yaml") {
      EXPECT_NE(out.find("--drives canopen"), std::string::npos) << out;
      EXPECT_NE(out.find("--cable-model elastic"), std::string::npos) << out;   // CABLE_MODEL is not used
    } else {
      EXPECT_EQ(out.find("lcdr-sim"), std::string::npos) << out;
      EXPECT_NE(out.find("socketcan:can0"), std::string::npos) << out;
    }
  }
}

}  // namespace
}  // namespace lcdr
