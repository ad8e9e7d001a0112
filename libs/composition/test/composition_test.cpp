#include "lcdr/composition/composition.h"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>
#include <unistd.h>

#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/runlog/analysis.h"
#include "lcdr/sim_truth_t.hpp"

namespace lcdr::composition {
namespace {

const std::string kScenarios = std::string(LCDR_SOURCE_DIR) + "/config/scenarios/";

std::string tempLog(const std::string& name) {
  const std::string dir = std::filesystem::temp_directory_path() / ("lcdr-composition-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir + "/" + name;
}

// SIM_TRUTH of a log by utime, encoded with seq cleared.
std::map<std::int64_t, std::vector<std::uint8_t>> truthOf(const std::string& path) {
  std::map<std::int64_t, std::vector<std::uint8_t>> out;
  lcm::LogFile log(path, "r");
  EXPECT_TRUE(log.good()) << path;
  for (const lcm::LogEvent* e = log.good() ? log.readNextEvent() : nullptr; e != nullptr; e = log.readNextEvent()) {
    if (e->channel != "SIM_TRUTH") continue;
    sim_truth_t t;
    if (t.decode(e->data, 0, e->datalen) < 0) continue;
    t.seq = 0;
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(t.getEncodedSize()));
    t.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
    out.emplace(t.utime, std::move(bytes));
  }
  return out;
}

// A short mission (a 1 cm move) on the elastic robot: enough to exercise the whole chain.
CompositionOptions shortRun(const std::string& log_name) {
  CompositionOptions o;
  o.scenario = scenario::loadScenario(kScenarios + "paper_circle_elastic.yaml");
  o.scenario.mission.kind = scenario::Mission::Kind::kMoveTo;
  o.scenario.mission.target_m = o.scenario.start_pos_m + Eigen::Vector3d(0.01, 0.0, 0.0);
  o.scenario.mission.max_speed_mps = 0.05;
  o.scenario.after_s = 0.2;
  o.config = config::loadConfig(LCDR_DEFAULT_CONFIG);
  o.sim_config = o.config;
  o.log_path = tempLog(log_name);
  return o;
}

TEST(Composition, SameScenarioGivesBitIdenticalTruth) {
  const CompositionOptions o1 = shortRun("a.lcmlog");
  CompositionOptions o2 = o1;
  o2.log_path = tempLog("b.lcmlog");
  const CompositionResult r1 = runComposition(o1);
  const CompositionResult r2 = runComposition(o2);
  ASSERT_EQ(r1.exit_code, 0) << r1.message;
  ASSERT_EQ(r2.exit_code, 0) << r2.message;
  std::printf("%lld steps (%.2f s sim) in %.2f s wall, %.2f s CPU: %.1fx real time (%.1fx per CPU second)\n",
              static_cast<long long>(r1.steps), r1.sim_s, r1.wall_s, r1.cpu_s, r1.realtimeFactor(),
              r1.cpuRealtimeFactor());
  EXPECT_EQ(r1.missed_deadlines, 0);
  EXPECT_EQ(r1.estimates_lost, 0);
  const auto a = truthOf(o1.log_path);
  const auto b = truthOf(o2.log_path);
  ASSERT_EQ(static_cast<std::int64_t>(a.size()), r1.steps + 1);   // step 0 and every step after it
  ASSERT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b);
  // The log is a recording analyzeLog reads: the window and the figures of a tracked move.
  const runlog::Analysis analysis = runlog::analyzeLog(o1.log_path);
  EXPECT_TRUE(analysis.has_marker);
  EXPECT_GT(analysis.metrics.steps, 100);
  EXPECT_LT(analysis.metrics.max_error_m, 1e-3);
  EXPECT_GT(analysis.metrics.min_tension_n, 0.0);
}

TEST(Composition, SimConfigChangesOnlyTheRobot) {
  const CompositionOptions nominal = shortRun("nominal.lcmlog");
  CompositionOptions heavier = shortRun("heavier.lcmlog");
  heavier.sim_config.robot.mass_kg *= 1.2;
  const CompositionResult rn = runComposition(nominal);
  const CompositionResult rh = runComposition(heavier);
  ASSERT_EQ(rn.exit_code, 0) << rn.message;
  ASSERT_EQ(rh.exit_code, 0) << rh.message;
  const auto a = truthOf(nominal.log_path);
  const auto b = truthOf(heavier.log_path);
  ASSERT_FALSE(a.empty());
  ASSERT_TRUE(b.count(a.begin()->first));
  // Step 0 is the same start (the heavier robot holds it with its own static tensions); on
  // the model's tensions it then sags: most steps differ.
  sim_truth_t first_a, first_b;
  ASSERT_GE(first_a.decode(a.begin()->second.data(), 0, static_cast<int>(a.begin()->second.size())), 0);
  ASSERT_GE(first_b.decode(b.at(a.begin()->first).data(), 0, static_cast<int>(a.begin()->second.size())), 0);
  EXPECT_EQ(std::memcmp(first_a.position_m, first_b.position_m, sizeof first_a.position_m), 0);
  std::size_t different = 0;
  for (const auto& [utime, bytes] : a)
    if (b.count(utime) && b.at(utime) != bytes) ++different;
  EXPECT_GT(different, a.size() / 2);
}

// The elastic circle on a surveyed geometry (docs/model.md §15): each pair's second anchor
// 2 mm off the exact parallelogram, in the chain's config and the simulator's alike. The
// whole chain (estimator fit, tilt correction, tension distribution, feedforward, planner
// checks) runs on the general pair model; the tracking error against the truth stays at
// the nominal robot's level.
config::LcdrConfig surveyed(config::LcdrConfig c) {
  c.robot.cables[1].p_OA += Eigen::Vector3d(0.002, 0.0, 0.0);
  c.robot.cables[3].p_OA += Eigen::Vector3d(0.0, -0.002, 0.0);
  c.robot.cables[5].p_OA += Eigen::Vector3d(-0.0014142135623731, 0.0014142135623731, 0.0);
  return c;
}

TEST(Composition, SurveyedGeometryTracksTheElasticCircleLikeTheNominal) {
  // Runs: 0 nominal (drawn = built), 1 surveyed in chain and simulator, 2 the chain on the
  // drawing while the robot is as surveyed (what the general model is for).
  const char* names[3] = {"nominal", "surveyed", "surveyed robot, drawn config"};
  double rms[3] = {0.0, 0.0, 0.0};
  for (int run = 0; run < 3; ++run) {
    CompositionOptions o;
    o.scenario = scenario::loadScenario(kScenarios + "paper_circle_elastic.yaml");
    o.config = config::loadConfig(LCDR_DEFAULT_CONFIG);
    o.sim_config = run == 0 ? o.config : surveyed(o.config);
    if (run == 1) o.config = o.sim_config;
    o.log_path = tempLog("geometry_" + std::to_string(run) + ".lcmlog");
    const CompositionResult r = runComposition(o);
    ASSERT_EQ(r.exit_code, 0) << r.message;
    const runlog::Analysis analysis = runlog::analyzeLog(o.log_path);
    rms[run] = analysis.metrics.rms_error_m;
    std::printf("%s: RMS tracking error %.2f um, max %.2f um, estimation %.2f um, min tension %.2f N, "
                "%lld degraded / %lld lost estimates; %.1fx real time per CPU second\n",
                names[run], 1e6 * analysis.metrics.rms_error_m, 1e6 * analysis.metrics.max_error_m,
                1e6 * analysis.metrics.rms_estimation_error_m, analysis.metrics.min_tension_n,
                static_cast<long long>(r.estimates_degraded), static_cast<long long>(r.estimates_lost),
                r.cpuRealtimeFactor());
    if (run == 2) continue;   // the mismatched chain: only its error is of interest
    EXPECT_EQ(r.missed_deadlines, 0);
    EXPECT_EQ(r.estimates_lost, 0);
    EXPECT_EQ(r.estimates_degraded, 0);
    EXPECT_TRUE(analysis.metrics.mission_completed);
    EXPECT_GT(analysis.metrics.steps, 4000);
    EXPECT_GT(analysis.metrics.min_tension_n, 0.0);
  }
  // Comparable to nominal (within 25 %), and the drawn model on the surveyed robot is not.
  EXPECT_LT(rms[1], 1.25 * rms[0]);
  EXPECT_GT(rms[2], 3.0 * rms[1]);
}

// POSE_ESTIMATE of a log by sensor_utime: health and excluded winch.
std::map<std::int64_t, std::pair<int, int>> healthOf(const std::string& path) {
  std::map<std::int64_t, std::pair<int, int>> out;
  lcm::LogFile log(path, "r");
  for (const lcm::LogEvent* e = log.good() ? log.readNextEvent() : nullptr; e != nullptr; e = log.readNextEvent()) {
    if (e->channel != "POSE_ESTIMATE") continue;
    pose_estimate_t p;
    if (p.decode(e->data, 0, e->datalen) < 0) continue;
    out[p.sensor_utime] = {p.health, p.excluded_winch};
  }
  return out;
}

// A scenario's encoder fault on the composition's simulator (what lcdr-run --deploy inprocess
// does): the same run twice is the same, bit for bit, the stuck winch is left out from the same
// sample on, and the circle completes.
// The options every in-process tool builds from a scenario: the encoder fault is the simulated
// robot's alone; a chain config given wins over the scenario's; process faults are refused.
TEST(Composition, ScenarioOptionsGiveTheFaultToTheSimulatorAlone) {
  const CompositionOptions o = scenarioOptions(kScenarios + "fault_encoder_stuck.yaml", "", "", LCDR_DEFAULT_CONFIG);
  ASSERT_TRUE(o.scenario.encoder_fault.has_value());
  ASSERT_TRUE(o.sim_config.sim.encoder_fault.has_value());
  EXPECT_EQ(o.sim_config.sim.encoder_fault->winch, o.scenario.encoder_fault->winch);
  EXPECT_FALSE(o.config.sim.encoder_fault.has_value());
  EXPECT_EQ(o.sim_config.robot.cable_axial_stiffness_n, config::loadConfig(LCDR_DEFAULT_CONFIG).robot.cable_axial_stiffness_n);
  EXPECT_THROW(scenarioOptions(kScenarios + "fault_controller_kill.yaml", "", "", LCDR_DEFAULT_CONFIG), config::ConfigError);
  EXPECT_THROW(scenarioOptions(kScenarios + "paper_circle.yaml", "/nonexistent/chain.yaml", "", LCDR_DEFAULT_CONFIG),
               config::ConfigError);
}

TEST(Composition, AnEncoderFaultRepeatsBitForBit) {
  std::vector<CompositionOptions> runs(2);
  for (int i = 0; i < 2; ++i) {
    CompositionOptions& o = runs[static_cast<std::size_t>(i)];
    o = scenarioOptions(kScenarios + "fault_encoder_stuck.yaml", "", "", LCDR_DEFAULT_CONFIG);
    ASSERT_TRUE(o.sim_config.sim.encoder_fault.has_value());
    o.log_path = tempLog("stuck" + std::to_string(i) + ".lcmlog");
    const CompositionResult r = runComposition(o);
    ASSERT_EQ(r.exit_code, 0) << r.message;
  }
  const auto a = truthOf(runs[0].log_path), b = truthOf(runs[1].log_path);
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == b);
  const auto ha = healthOf(runs[0].log_path), hb = healthOf(runs[1].log_path);
  EXPECT_TRUE(ha == hb);
  std::int64_t first_degraded = -1;
  for (const auto& [utime, h] : ha) {
    if (h.first == pose_estimate_t::HEALTH_DEGRADED && first_degraded < 0) first_degraded = utime;
    if (h.first == pose_estimate_t::HEALTH_DEGRADED) {
      EXPECT_EQ(h.second, 1) << utime;   // winch 2
    }
    EXPECT_NE(h.first, pose_estimate_t::HEALTH_LOST) << utime;
  }
  std::printf("stuck encoder of winch 2 at 2.500 s: first DEGRADED at %.3f s\n", first_degraded * 1e-6);
  EXPECT_GE(first_degraded, 2'500'000);
  EXPECT_LT(first_degraded, 2'600'000);
  const runlog::Analysis analysis = runlog::analyzeLog(runs[0].log_path);
  EXPECT_TRUE(analysis.metrics.mission_completed) << ::testing::PrintToString(analysis.metrics.failures);
}

}  // namespace
}  // namespace lcdr::composition
