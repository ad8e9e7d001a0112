// The in-process composition (libs/composition) against the real processes: lcdr-run runs
// paper_circle through deploy/sim.yaml in lockstep (slot 58), the composition runs the same
// scenario with the mission handed to the planner at the sensor time the recorded run's
// planner planned it (the only input whose time lcdr-run does not fix: it sends the mission
// when its own loop sees the settle time pass), the trajectory handed to the controller at the
// step the recorded controller took it up (the planner process answers when it is scheduled), and
// SIM_TRUTH is compared step by step.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/composition/composition.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/planning/planner.h"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/testing/process.h"
#include "lcdr/trajectory_t.hpp"

namespace lcdr {
namespace {

const std::string kSourceDir = LCDR_SOURCE_DIR;

struct Recorded {
  std::map<std::int64_t, sim_truth_t> truth;
  std::int64_t first_trajectory_start = -1;
  std::int64_t state_before_trajectory = -1;   // the last CABLE_STATE utime recorded before it
  std::int64_t steps_without_estimate = 0;     // CONTROLLER_STATUS whose feedback was not the estimate
  std::int64_t first_tracking_sample = -1;     // sensor_utime of the controller's first step with a trajectory
};

Recorded readLog(const std::string& path) {
  Recorded r;
  lcm::LogFile log(path, "r");
  EXPECT_TRUE(log.good()) << path;
  std::int64_t latest_state = -1;
  for (const lcm::LogEvent* e = log.good() ? log.readNextEvent() : nullptr; e != nullptr; e = log.readNextEvent()) {
    if (e->channel == "CABLE_STATE") {
      cable_state_t s;
      if (s.decode(e->data, 0, e->datalen) >= 0) latest_state = std::max(latest_state, s.utime);
    } else if (e->channel == "SIM_TRUTH") {
      sim_truth_t t;
      if (t.decode(e->data, 0, e->datalen) >= 0) {
        t.seq = 0;
        r.truth.emplace(t.utime, t);
      }
    } else if (e->channel == "CONTROLLER_STATUS") {
      controller_status_t c;
      if (c.decode(e->data, 0, e->datalen) < 0) continue;
      if (c.feedback != controller_status_t::FEEDBACK_ESTIMATOR) ++r.steps_without_estimate;
      if (c.trajectory_id != 0 && (r.first_tracking_sample < 0 || c.sensor_utime < r.first_tracking_sample))
        r.first_tracking_sample = c.sensor_utime;
    } else if (e->channel == "TRAJECTORY" && r.first_trajectory_start < 0) {
      trajectory_t t;
      if (t.decode(e->data, 0, e->datalen) >= 0) {
        r.first_trajectory_start = t.start_utime;
        r.state_before_trajectory = latest_state;
      }
    }
  }
  return r;
}

std::vector<std::uint8_t> bytes(sim_truth_t t) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(t.getEncodedSize()));
  t.encode(out.data(), 0, static_cast<int>(out.size()));
  return out;
}

TEST(CompositionRun, TruthIdenticalToTheMultiProcessLockstepRun) {
  testing::TempDir dir;
  const std::string scenario_path = kSourceDir + "/config/scenarios/paper_circle.yaml";
  const std::string out = dir.path() + "/run";
  // Lockstep is deterministic unless the host stalls a process for control.estimate_wait_ms:
  // then the controller answers that sample from its own kinematics, which one process never
  // does. Such a recording (a loaded machine) is made again, up to three times.
  Recorded recorded;
  for (int attempt = 1; attempt <= 3; ++attempt) {
    testing::ChildProcess run({testing::binary("lcdr-run"), scenario_path, "--out", out, "--lcm-url",
                               testing::privateLcmUrl(58), "--timeout", "240"},
                              dir.path() + "/run.log");
    int code = -1;
    ASSERT_TRUE(run.wait(std::chrono::seconds(280), &code)) << run.log();
    // The recording is what is compared; lcdr-run's verdict on it (1: not completed, e.g. a
    // trajectory taken up late on a loaded machine) does not change SIM_TRUTH's identity. 2 is
    // a set-up error or a timeout.
    ASSERT_TRUE(code == 0 || code == 1) << run.log();
    recorded = readLog(out + "/run.lcmlog");
    if (recorded.steps_without_estimate == 0) break;
    std::printf("attempt %d: the controller answered %lld samples without their estimate (the host stalled); "
                "recording again\n",
                attempt, static_cast<long long>(recorded.steps_without_estimate));
  }
  ASSERT_EQ(recorded.steps_without_estimate, 0) << "three recordings on a stalled host";
  ASSERT_GT(recorded.first_trajectory_start, 0);
  ASSERT_GT(recorded.truth.size(), 1000u);

  composition::CompositionOptions o;
  o.scenario = scenario::loadScenario(scenario_path);
  o.config = config::loadConfig(o.scenario.config_path.empty() ? LCDR_DEFAULT_CONFIG : o.scenario.config_path);
  o.sim_config = o.config;
  o.log_path = dir.path() + "/composition.lcmlog";
  o.mission_utime = recorded.first_trajectory_start - planning::kStartLead_us;
  // ... and the trajectory reaches the controller where the recorded controller took it up: after
  // answering the sample before its first step with the trajectory (CONTROLLER_STATUS says which;
  // where the recorder heard TRAJECTORY is only near it).
  ASSERT_GT(recorded.first_tracking_sample, 0);
  const auto period_us = static_cast<std::int64_t>(std::llround(1e6 / o.config.rates.control_rate_hz));
  o.trajectory_utime = recorded.first_tracking_sample - period_us;
  std::printf("trajectory taken up by the recorded controller at sample %lld us (the recorder heard it after %lld us)\n",
              static_cast<long long>(recorded.first_tracking_sample),
              static_cast<long long>(recorded.state_before_trajectory));
  const composition::CompositionResult r = composition::runComposition(o);
  ASSERT_EQ(r.exit_code, 0) << r.message;
  std::printf("composition: %lld steps (%.2f s sim) in %.2f s wall: %.1fx real time\n",
              static_cast<long long>(r.steps), r.sim_s, r.wall_s, r.realtimeFactor());
  const Recorded mine = readLog(o.log_path);
  EXPECT_EQ(r.trajectory_start_utime, recorded.first_trajectory_start);

  std::int64_t compared = 0, identical = 0, first_difference = -1;
  double max_diff_m = 0.0;
  for (const auto& [utime, t] : recorded.truth) {
    const auto it = mine.truth.find(utime);
    if (it == mine.truth.end()) continue;
    ++compared;
    if (bytes(t) == bytes(it->second)) {
      ++identical;
      continue;
    }
    if (first_difference < 0) first_difference = utime;
    for (int i = 0; i < 3; ++i) max_diff_m = std::max(max_diff_m, std::abs(t.position_m[i] - it->second.position_m[i]));
  }
  std::printf("SIM_TRUTH: %lld recorded, %lld composed, %lld compared, %lld identical; first difference at %.3f s, "
              "max |dp| %.3g m\n",
              static_cast<long long>(recorded.truth.size()), static_cast<long long>(mine.truth.size()),
              static_cast<long long>(compared), static_cast<long long>(identical),
              first_difference < 0 ? -1.0 : first_difference * 1e-6, max_diff_m);
  // The recorder may lose a message now and then (runlog counts that): nearly every step is compared.
  EXPECT_GE(compared, static_cast<std::int64_t>(0.99 * static_cast<double>(recorded.truth.size())));
  EXPECT_EQ(identical, compared);
}

}  // namespace
}  // namespace lcdr
