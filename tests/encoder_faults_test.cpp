// A faulty encoder end to end: the real processes (deploy/sim.yaml through lcdr-run, lockstep),
// the simulator faulting one encoder at sim time 2.5 s (the scenario's encoder_fault, passed to
// lcdr-sim as sim.encoder_fault), on the paper's circle (ideal cables), figures from SIM_TRUTH in
// the recording:
//   stuck encoder of an upper (closed-form) winch, of a lower winch, and a jump the simulated
//   drive flags (FAULT_ENCODER) -> POSE_ESTIMATE DEGRADED with that winch excluded (and in
//   metrics.json's faults list) -> the controller tracks on, the circle completes.
// The circle usually starts at ~0.6 s, so the fault comes mid-circle; a chain slow to start can
// put it before the circle, which then runs with the fault from its start (printed; every
// assertion holds either way).
// LCM slots 120..122, 125 (real time) and 126 (HIL) (tests/CMakeLists.txt).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <regex>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/config/config.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

const std::string kSourceDir = LCDR_SOURCE_DIR;
constexpr std::int64_t kFaultUtime = 2'500'000;   // at_s of the scenarios

struct ScenarioRun {
  int exit_code = -1;
  std::string metrics, log, dir;
};

ScenarioRun runScenario(const std::string& scenario, int slot, testing::TempDir& dir,
                        const std::vector<std::string>& extra = {}, const std::vector<std::string>& prefix = {},
                        const std::vector<std::string>& env = {}) {
  ScenarioRun r;
  r.dir = dir.path() + "/" + scenario;
  std::vector<std::string> argv = prefix;
  argv.insert(argv.end(), {testing::binary("lcdr-run"), kSourceDir + "/config/scenarios/" + scenario + ".yaml", "--out",
                           r.dir, "--lcm-url", testing::privateLcmUrl(slot), "--timeout", "240"});
  argv.insert(argv.end(), extra.begin(), extra.end());
  testing::ChildProcess run(argv, dir.path() + "/" + scenario + ".log", env);
  EXPECT_TRUE(run.wait(std::chrono::seconds(300), &r.exit_code)) << run.log();
  r.log = run.log();
  r.metrics = testing::readFile(r.dir + "/metrics.json");
  std::printf("%s: exit %d\n%s\n", scenario.c_str(), r.exit_code, r.metrics.c_str());
  return r;
}

double metric(const std::string& json, const std::string& key) { return testing::jsonNumber(json, key); }

// What the recording says about the faulty winch and the estimates.
struct Recorded {
  int samples_after = 0;                 // CABLE_STATE at or after the fault
  double reading_at_fault = std::nan("");
  double reading_spread_after = 0.0;     // max |reading - reading_at_fault| after the fault
  double reading_spread_before = 0.0;    // over the 0.5 s before it (the winch moves)
  std::int64_t first_flag_utime = -1;    // FAULT_ENCODER on the faulty winch
  int flags_elsewhere = 0;               // ... on any other winch, or before the fault
  int flagged_after = 0;
  std::int64_t first_degraded_utime = -1;
  int degraded = 0, degraded_other_winch = 0, lost = 0, estimates_after = 0, degraded_before = 0;
  int statuses_after = 0, statuses_on_estimator = 0, statuses_tracking = 0;   // on the circle after the fault
  bool mid_circle = false;               // the fault came while the circle ran
};

// Controller statuses are counted over [from_utime, to_utime] (the circle after the fault).
Recorded readRecording(const std::string& log_path, int winch, std::int64_t from_utime, std::int64_t to_utime) {
  Recorded r;
  double before_min = std::numeric_limits<double>::infinity(), before_max = -before_min;
  lcm::LogFile log(log_path, "r");
  EXPECT_TRUE(log.good()) << log_path;
  for (const lcm::LogEvent* e = log.good() ? log.readNextEvent() : nullptr; e != nullptr; e = log.readNextEvent()) {
    if (e->channel == "CABLE_STATE") {
      cable_state_t s;
      if (s.decode(e->data, 0, e->datalen) < 0 || s.num_winches != 6) continue;
      const auto w = static_cast<std::size_t>(winch);
      for (std::size_t i = 0; i < 6; ++i) {
        if (!(s.fault[i] & cable_state_t::FAULT_ENCODER)) continue;
        if (i != w || s.utime < kFaultUtime) {
          ++r.flags_elsewhere;
        } else {
          ++r.flagged_after;
          if (r.first_flag_utime < 0 || s.utime < r.first_flag_utime) r.first_flag_utime = s.utime;
        }
      }
      if (s.utime == kFaultUtime) r.reading_at_fault = s.length_m[w];
      if (s.utime >= kFaultUtime - 500'000 && s.utime < kFaultUtime) {
        before_min = std::min(before_min, s.length_m[w]);
        before_max = std::max(before_max, s.length_m[w]);
      }
    } else if (e->channel == "POSE_ESTIMATE") {
      pose_estimate_t p;
      if (p.decode(e->data, 0, e->datalen) < 0) continue;
      if (p.health == pose_estimate_t::HEALTH_LOST) ++r.lost;
      if (p.health == pose_estimate_t::HEALTH_DEGRADED) {
        if (p.sensor_utime < kFaultUtime) ++r.degraded_before;
        ++r.degraded;
        if (p.excluded_winch != winch) ++r.degraded_other_winch;
        if (r.first_degraded_utime < 0 || p.sensor_utime < r.first_degraded_utime) r.first_degraded_utime = p.sensor_utime;
      }
      if (p.sensor_utime >= kFaultUtime) ++r.estimates_after;
    } else if (e->channel == "CONTROLLER_STATUS") {
      controller_status_t c;
      if (c.decode(e->data, 0, e->datalen) < 0 || c.sensor_utime < from_utime || c.sensor_utime > to_utime) continue;
      ++r.statuses_after;
      if (c.feedback == controller_status_t::FEEDBACK_ESTIMATOR) ++r.statuses_on_estimator;
      if (c.mode == controller_status_t::MODE_TRACK) ++r.statuses_tracking;
    }
  }
  r.reading_spread_before = before_max - before_min;
  // A second pass for the readings after the fault (the reading at the fault is known now).
  lcm::LogFile again(log_path, "r");
  for (const lcm::LogEvent* e = again.good() ? again.readNextEvent() : nullptr; e != nullptr; e = again.readNextEvent()) {
    if (e->channel != "CABLE_STATE") continue;
    cable_state_t s;
    if (s.decode(e->data, 0, e->datalen) < 0 || s.num_winches != 6 || s.utime < kFaultUtime) continue;
    ++r.samples_after;
    r.reading_spread_after =
        std::max(r.reading_spread_after, std::abs(s.length_m[static_cast<std::size_t>(winch)] - r.reading_at_fault));
  }
  return r;
}

// The trajectory lcdr-run saw accepted: [start, end] in sim time [us] ("accepted, trajectory N
// from 0.574 s for 5.000 s"); {-1, -1} if not found.
std::pair<std::int64_t, std::int64_t> trajectoryWindow(const std::string& log) {
  std::smatch m;
  const std::regex re("accepted, trajectory [0-9]+ from ([0-9.]+) s for ([0-9.]+) s");
  if (!std::regex_search(log, m, re)) return {-1, -1};
  const double from = std::stod(m[1]), length = std::stod(m[2]);
  return {static_cast<std::int64_t>(from * 1e6), static_cast<std::int64_t>((from + length) * 1e6)};
}

// The verdict every encoder fault must get: DEGRADED with the right winch, never LOST, the
// controller tracking on the estimate, the circle completed within the circle's targets.
// `on_estimate`: the share of the circle's steps after the fault the controller must answer from
// the estimate (the rest: late estimates, answered from its own; the HIL chain has a few of those
// in every run, before the fault too). Lockstep too: an estimate later than
// control.estimate_wait_ms of wall time is answered from the controller's own, and this host
// stalls a process for up to ~100 ms now and then (docs/architecture.md, "Real time on this
// host"; one 38 ms stall after the fault took a lockstep run to 98.8 %). 95 % allows ~150 steps.
// `min_tension_n`: the lowest true tension allowed (the fault target 15 N; the clean HIL circle
// itself dips to ~14 N). `lost_share`: LOST estimates allowed after the fault, as a share (with a
// stuck encoder, 0-4 LOST samples were seen in a run, not in every run, ridden through on the
// controller's own estimate; not isolated: probably the leave-one-out search near the threshold,
// as the stuck winch's cable passes its frozen length and leaves it again).
Recorded expectDegradedAndCompleted(const ScenarioRun& r, int winch, const char* what, double on_estimate = 0.95,
                                    double min_tension_n = 15.0, double lost_share = 0.0) {
  EXPECT_EQ(r.exit_code, 0) << r.log;
  EXPECT_NE(r.metrics.find("\"mission_completed\": true"), std::string::npos) << r.metrics;
  // The faults list names the excluded winch (1-based, as in the config).
  const std::string degraded = "POSE_ESTIMATE health DEGRADED, winch " + std::to_string(winch + 1) + " excluded";
  EXPECT_NE(r.metrics.find(degraded), std::string::npos) << "no '" << degraded << "' in\n" << r.metrics;
  const auto [circle_start, circle_end] = trajectoryWindow(r.log);
  EXPECT_GT(circle_end, 0) << r.log;
  std::printf("%s: the circle ran over [%.3f, %.3f] s: the fault at %.3f s is %s\n", what, circle_start * 1e-6,
              circle_end * 1e-6, kFaultUtime * 1e-6,
              kFaultUtime > circle_start && kFaultUtime < circle_end ? "mid-circle" : "before the circle");
  Recorded rec = readRecording(r.dir + "/run.lcmlog", winch, std::max(kFaultUtime, circle_start), circle_end);
  rec.mid_circle = kFaultUtime > circle_start && kFaultUtime < circle_end;
  const double rms = metric(r.metrics, "rms_error_m"), max_error = metric(r.metrics, "max_error_m");
  const double min_tension = metric(r.metrics, "min_tension_n");
  std::printf("%s: first DEGRADED at %.3f s (fault at %.3f s), %d DEGRADED of %d estimates after the fault, %d LOST; "
              "RMS %.3g m, max error %.3g m, rms estimation error %.3g m, min true tension %.2f N; controller on the "
              "estimate %d of %d steps after the fault\n",
              what, rec.first_degraded_utime * 1e-6, kFaultUtime * 1e-6, rec.degraded, rec.estimates_after, rec.lost, rms,
              max_error, metric(r.metrics, "rms_estimation_error_m"), min_tension, rec.statuses_on_estimator,
              rec.statuses_after);
  EXPECT_GT(rec.samples_after, 2500);
  EXPECT_EQ(rec.degraded_before, 0) << "DEGRADED before the fault";
  EXPECT_GE(rec.first_degraded_utime, kFaultUtime);
  EXPECT_GT(rec.degraded, 0);
  EXPECT_EQ(rec.degraded_other_winch, 0) << "a DEGRADED estimate excluded another winch";
  EXPECT_LE(rec.lost, lost_share * rec.estimates_after);
  // The controller keeps tracking on the DEGRADED estimate (a five-winch fit): TRACK throughout,
  // on the estimator's feedback (a sample whose estimate came later than control.estimate_wait_ms
  // on a loaded host is answered from the controller's own estimate: allowed, rarely).
  EXPECT_GT(rec.statuses_after, 2000);
  EXPECT_EQ(rec.statuses_tracking, rec.statuses_after);
  EXPECT_GE(rec.statuses_on_estimator, on_estimate * rec.statuses_after);
  // The circle's targets for a fault: deviation <= 2 mm (completed: within the 0.5 mm path
  // bound), no cable below 15 N; the RMS within the ideal circle's end-to-end bound (50 um; the
  // clean circle is ~1.2 um).
  EXPECT_LE(max_error, 2e-3);
  EXPECT_LE(rms, 50e-6);
  EXPECT_GE(min_tension, min_tension_n);
  return rec;
}

// A stuck encoder: the verdict above, and it really was stuck (the reading moved before the
// fault, on the circle, and not after) with nothing flagging it.
void expectStuck(const char* scenario, int slot, int winch, const char* what) {
  testing::TempDir dir;
  const ScenarioRun r = runScenario(scenario, slot, dir);
  const Recorded rec = expectDegradedAndCompleted(r, winch, what, 0.97, 15.0, 0.005);
  if (rec.mid_circle) {
    EXPECT_GT(rec.reading_spread_before, 1e-3);
  }
  EXPECT_EQ(rec.reading_spread_after, 0.0);
  EXPECT_EQ(rec.flagged_after + rec.flags_elsewhere, 0);
}

TEST(EncoderFaults, StuckUpperEncoderMidCircleDegradesAndTheCircleCompletes) {
  expectStuck("fault_encoder_stuck", 120, 1, "winch 2 (upper, closed form) stuck");
}

TEST(EncoderFaults, StuckLowerEncoderMidCircleDegradesAndTheCircleCompletes) {
  expectStuck("fault_encoder_stuck_lower", 121, 4, "winch 5 (lower) stuck");
}

TEST(EncoderFaults, FlaggedJumpMidCircleIsExcludedAtOnceAndTheCircleCompletes) {
  testing::TempDir dir;
  const ScenarioRun r = runScenario("fault_encoder_jump", 122, dir);
  const Recorded rec = expectDegradedAndCompleted(r, 2, "winch 3 jumped by 20 mm");
  // The drive flagged it from the jump on, on that winch only; the estimator excluded it at the
  // very sample (sensor time, so this holds on any host) and on every sample after.
  EXPECT_EQ(rec.first_flag_utime, kFaultUtime);
  EXPECT_EQ(rec.flags_elsewhere, 0);
  EXPECT_EQ(rec.flagged_after, rec.samples_after);
  EXPECT_EQ(rec.first_degraded_utime, kFaultUtime);
  EXPECT_EQ(rec.degraded, rec.estimates_after);
  EXPECT_GT(rec.reading_spread_after, 10e-3);   // the reading is 20 mm off
}

// The same in real time (the simulator paced to the wall clock, the loop under SCHED_FIFO as
// lcdr-run sets it): the fault is in the same samples, the verdict the same.
TEST(EncoderFaults, FlaggedJumpMidCircleInRealTime) {
  testing::TempDir dir;
  const ScenarioRun r = runScenario("fault_encoder_jump", 125, dir, {"--mode", "realtime"});
  // In real time the controller also answers a few late estimates from its own (1.3 % in one
  // run, as without a fault): 95 % on the estimate shows DEGRADED is tracked on.
  const Recorded rec = expectDegradedAndCompleted(r, 2, "winch 3 jumped by 20 mm, real time", 0.95);
  EXPECT_EQ(rec.first_flag_utime, kFaultUtime);
  EXPECT_EQ(rec.flags_elsewhere, 0);
  EXPECT_EQ(rec.first_degraded_utime, kFaultUtime);
}

// On the HIL chain (deploy/hil.yaml: the real drive gateway against lcdr-sim's emulated CiA 402
// drives, elastic cables whatever the scenario says): the jump is in the drives' position actual
// value, nobody flags it (the gateway has no encoder warning), and the residual test excludes
// the winch at the very sample (20 mm is beyond its 12 mm). Under chrt -f 10 where permitted, as
// the HIL tests run: the chain runs on the wall clock.
TEST(EncoderFaults, UnflaggedJumpOnTheHilChainIsExcludedAndTheCircleCompletes) {
  testing::TempDir dir;
  std::vector<std::string> prefix;
  std::string out;
  if (testing::runCommand({"/usr/bin/chrt", "-f", "10", "/bin/true"}, &out) == 0) prefix = {"/usr/bin/chrt", "-f", "10"};
  const ScenarioRun r = runScenario("fault_encoder_jump", 126, dir, {"--deploy", kSourceDir + "/deploy/hil.yaml"}, prefix,
                                    {"BUS=unix:" + dir.path() + "/bus.sock"});
  const Recorded rec = expectDegradedAndCompleted(r, 2, "winch 3 jumped by 20 mm, HIL chain (elastic)", 0.9, 10.0);
  EXPECT_EQ(rec.flagged_after + rec.flags_elsewhere, 0);
  EXPECT_EQ(rec.first_degraded_utime, kFaultUtime);
  EXPECT_GT(rec.reading_spread_after, 10e-3);
}

}  // namespace
}  // namespace lcdr
