#include "lcdr/scenario/metrics.h"
#include "lcdr/scenario/scenario.h"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "lcdr/trajectory/quintic.h"

namespace lcdr::scenario {
namespace {

// config/scenarios/, beside the default config.
const std::string kScenarios = std::string(LCDR_DEFAULT_CONFIG).substr(0, std::string(LCDR_DEFAULT_CONFIG).rfind('/')) +
                               "/scenarios/";

TEST(Scenario, ShippedScenariosLoad) {
  for (const char* name : {"paper_circle", "paper_circle_elastic", "paper_disturbance", "disturbance_elastic"}) {
    const Scenario s = loadScenario(kScenarios + name + ".yaml");
    EXPECT_EQ(s.name, name);
    EXPECT_EQ(s.mission.kind, Mission::Kind::kCircle);
    EXPECT_DOUBLE_EQ(s.mission.duration_s, 5.0);
  }
  const Scenario d = loadScenario(kScenarios + "paper_disturbance.yaml");
  ASSERT_TRUE(d.disturbance.has_value());
  EXPECT_EQ(d.disturbance->force_n, Eigen::Vector3d(20, 0, 0));
  EXPECT_EQ(loadScenario(kScenarios + "disturbance_elastic.yaml").cable_model, config::CableModel::kElastic);
  EXPECT_FALSE(d.encoder_fault.has_value());
}

TEST(Scenario, ShippedEncoderFaultScenariosCarryTheirFault) {
  struct Expected {
    const char* name;
    config::EncoderFault::Kind kind;
    int winch;   // 0-based
    double offset_m;
  };
  for (const Expected& e : {Expected{"fault_encoder_stuck", config::EncoderFault::Kind::kStuck, 1, 0.0},
                            Expected{"fault_encoder_stuck_lower", config::EncoderFault::Kind::kStuck, 4, 0.0},
                            Expected{"fault_encoder_jump", config::EncoderFault::Kind::kJump, 2, 0.02}}) {
    const Scenario s = loadScenario(kScenarios + e.name + ".yaml");
    EXPECT_EQ(s.name, e.name);
    EXPECT_EQ(s.cable_model, config::CableModel::kIdeal);
    ASSERT_TRUE(s.encoder_fault.has_value()) << e.name;
    EXPECT_EQ(s.encoder_fault->kind, e.kind) << e.name;
    EXPECT_EQ(s.encoder_fault->winch, e.winch) << e.name;
    EXPECT_EQ(s.encoder_fault->at_s, 2.5) << e.name;
    EXPECT_EQ(s.encoder_fault->duration_s, 0.0) << e.name;
    EXPECT_EQ(s.encoder_fault->offset_m, e.offset_m) << e.name;
  }
}

void expectError(const std::string& yaml, const std::string& part) {
  const std::string path = ::testing::TempDir() + "/bad_scenario.yaml";
  std::ofstream(path) << yaml;
  try {
    loadScenario(path);
    FAIL() << "accepted:\n" << yaml;
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(Scenario, BadScenariosNameTheKey) {
  expectError("name: x\nmission: {kind: spiral}\n", "mission.kind must be circle, move_to or waypoints");
  expectError("name: x\ncable_model: steel\nmission: {kind: circle}\n", "cable_model must be 'ideal' or 'elastic'");
  expectError("name: x\nmission: {kind: circle, radius_m: -1}\n", "mission.radius_m must be > 0");
  expectError("name: x\nmission: {kind: move_to, target_m: [0, 0]}\n", "mission.target_m must be a list of 3");
  expectError("name: x\nmision: {kind: circle}\n", "mision is not a known key");
  expectError("name: x\nmission: {kind: circle}\ndisturbance: {force_n: [1, 0, 0]}\n",
              "exactly one of at_beta_rad and at_s");
  expectError("name: x\nmission: {kind: circle}\ndisturbance: {at_s: .nan, force_n: [1, 0, 0]}\n",
              "disturbance.at_s must be finite");
  // The encoder fault, by the rule of sim.encoder_fault, for the robot of the default config.
  const std::string circle = "name: x\nmission: {kind: circle}\n";
  expectError(circle + "encoder_fault: {winch: 7, kind: stuck, at_s: 1, duration_s: 0}\n",
              "encoder_fault.winch must be a winch of the robot, 1..6, got 7");
  expectError(circle + "encoder_fault: {winch: 0, kind: stuck, at_s: 1, duration_s: 0}\n",
              "encoder_fault.winch must be >= 1, got 0");
  expectError(circle + "encoder_fault: {winch: 2, kind: stuck, at_s: -1, duration_s: 0}\n",
              "encoder_fault.at_s must be in [0, 1000000] s of sim time, got -1");
  expectError(circle + "encoder_fault: {winch: 2, kind: stuck, at_s: 1, duration_s: -0.5}\n",
              "encoder_fault.duration_s must be in [0, 1000000] s (0: until the end of the run), got -0.5");
  expectError(circle + "encoder_fault: {winch: 2, at_s: 1, duration_s: 0}\n", "encoder_fault.kind is missing");
  expectError(circle + "encoder_fault: {winch: 2, kind: jump, at_s: 1, duration_s: 0}\n", "encoder_fault.offset_m is missing");
  expectError(circle + "encoder_fault: {winch: 2, kind: stuck, at_s: 1, duration_s: 0, offset: 1}\n",
              "encoder_fault.offset is not a known key");
  expectError(circle + "encoder_fault: stuck\n", "encoder_fault must be a map");
}

TEST(Scenario, MissionMessageCarriesEveryFieldOfTheMission) {
  // Each kind from a mission with values no default has: every field arrives, nothing else is set.
  Mission circle;
  circle.center_m = Eigen::Vector3d(-0.07, 0.03, -0.41);
  circle.radius_m = 0.06;
  circle.duration_s = 7.5;
  circle.max_speed_mps = 0.2;
  const mission_request_t c = missionMessage(circle, 42);
  EXPECT_EQ(c.request_id, 42);
  EXPECT_EQ(c.kind, mission_request_t::KIND_CIRCLE);
  EXPECT_EQ(Eigen::Vector3d(c.center_m[0], c.center_m[1], c.center_m[2]), circle.center_m);
  EXPECT_EQ(c.radius_m, circle.radius_m);
  EXPECT_EQ(c.duration_s, circle.duration_s);
  EXPECT_EQ(c.max_speed_mps, circle.max_speed_mps);
  EXPECT_EQ(c.num_waypoints, 0);

  Mission move;
  move.kind = Mission::Kind::kMoveTo;
  move.target_m = Eigen::Vector3d(0.05, -0.02, -0.45);
  const mission_request_t m = missionMessage(move, 7);
  EXPECT_EQ(m.kind, mission_request_t::KIND_MOVE_TO);
  EXPECT_EQ(Eigen::Vector3d(m.target_m[0], m.target_m[1], m.target_m[2]), move.target_m);

  Mission path;
  path.kind = Mission::Kind::kWaypoints;
  path.waypoints_m = {Eigen::Vector3d(0.01, 0.02, -0.43), Eigen::Vector3d(-0.03, 0.0, -0.38)};
  const mission_request_t w = missionMessage(path, 8);
  EXPECT_EQ(w.kind, mission_request_t::KIND_WAYPOINTS);
  ASSERT_EQ(w.num_waypoints, 2);
  ASSERT_EQ(w.waypoints_m.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 3; ++j) EXPECT_EQ(w.waypoints_m[i][j], path.waypoints_m[i][j]) << i << "," << j;
  }
}

TEST(Scenario, BetaQuarterTurnIsAt1Point80Seconds) {
  // docs/model.md §7: beta = pi/2 at t ~ 1.80 s of the 5 s circle.
  const double t = circleTimeAtBeta(M_PI / 2, 5.0);
  EXPECT_NEAR(t, 1.80, 0.005);
  EXPECT_NEAR(2 * M_PI * trajectory::quinticScaling(t / 5.0).s, M_PI / 2, 1e-12);
  EXPECT_NEAR(circleTimeAtBeta(0.0, 5.0), 0.0, 1e-12);
}

TEST(Metrics, TrackingErrorTensionsAndSettling) {
  // A synthetic run: 1 mm error decaying as exp(-20 t) after a step at 1 s.
  std::vector<StepRecord> steps;
  for (int k = 0; k <= 3000; ++k) {
    StepRecord s;
    s.utime = k * 1000;
    const double t = k * 1e-3;
    const double e = t < 1.0 ? 0.0 : 1e-3 * std::exp(-20.0 * (t - 1.0));
    s.p_desired = Eigen::Vector3d(e, 0, -0.4);
    s.p_true = Eigen::Vector3d(0, 0, -0.4);
    s.p_estimated = s.p_true;
    s.min_tension_n = 20.0 + t;
    s.max_tension_n = 100.0 - t;
    s.has_truth = s.has_path = s.has_estimated = true;
    steps.push_back(s);
  }
  // A step without a path sample (all zero) must not count as an error.
  steps[2000].p_desired.setZero();
  steps[2000].has_path = false;
  const Metrics m = computeMetrics(steps, 500'000, 3'000'000, 1'000'000);
  EXPECT_EQ(m.steps, 2500);
  EXPECT_EQ(m.incomplete_steps, 1);
  EXPECT_DOUBLE_EQ(m.max_error_m, 1e-3);
  EXPECT_DOUBLE_EQ(m.window_min_tension_n, 20.5);
  EXPECT_DOUBLE_EQ(m.window_max_tension_n, 99.5);
  // exp(-20 t) < 0.02  <=>  t > ln(50) / 20 = 0.1956 s; the last step above is at 0.195 s.
  ASSERT_TRUE(m.settling_time_s.has_value());
  EXPECT_NEAR(*m.settling_time_s, std::log(50.0) / 20.0, 1e-3);
  // RMS of the exponential over the window, by its closed form (sampled at 1 kHz).
  const double rms = std::sqrt((1e-6 / 40.0) * 1000.0 / 2500.0);
  EXPECT_NEAR(m.rms_error_m, rms, 0.02 * rms);
  EXPECT_EQ(m.rms_estimation_error_m, 0.0);
}

TEST(Metrics, PercentileByNearestRank) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  EXPECT_EQ(percentile(v, 50), 50);
  EXPECT_EQ(percentile(v, 99), 99);
  EXPECT_EQ(percentile(v, 100), 100);
  EXPECT_EQ(percentile({}, 50), 0);
}

TEST(Metrics, JsonHasTheIssueFields) {
  Metrics m;
  m.settling_time_s = 0.25;
  const std::string j = toJson(m, "x");
  for (const char* key : {"rms_error_m", "max_error_m", "min_tension_n", "max_tension_n", "settling_time_s",
                          "loop_latency_us_p50", "loop_latency_us_p99", "missed_deadlines", "sim_realtime_factor",
                          "mission_completed", "failures", "faults", "actuator_latency", "loop_latency_source"}) {
    EXPECT_NE(j.find(std::string("\"") + key + "\""), std::string::npos) << key;
  }
  EXPECT_NE(j.find("\"actuator_latency\": {\"measured\": false"), std::string::npos) << j;
  EXPECT_NE(j.find("\"mission_completed\": false"), std::string::npos) << j;
}

TEST(Metrics, JsonEscapesEveryStringFromTheBus) {
  EXPECT_EQ(jsonEscape("plain_name-1.2"), "plain_name-1.2");
  EXPECT_EQ(jsonEscape("a\"b\\c"), "a\\\"b\\\\c");
  EXPECT_EQ(jsonEscape(std::string("x\n\ty\x01\x7f", 6)), "x\\n\\ty\\u0001\\u007f");
  EXPECT_EQ(jsonEscape("\xc3\xa9"), "\xc3\xa9");                 // valid UTF-8 kept (e acute)
  EXPECT_EQ(jsonEscape("\xff\xc3"), "\\ufffd\\ufffd");           // invalid bytes replaced
  EXPECT_EQ(jsonEscape("\xed\xa0\x80"), "\\ufffd\\ufffd\\ufffd"); // a UTF-16 surrogate is not UTF-8
  Metrics m;
  m.failures.push_back("reason with \"quotes\"\n");
  m.faults.push_back({1'500'000, "con\"troller", "mode HOLD: \"}, \"x\": 1"});
  const std::string j = toJson(m, "evil\", \"scenario\": \"ok");
  EXPECT_NE(j.find("\"scenario\": \"evil\\\", \\\"scenario\\\": \\\"ok\","), std::string::npos) << j;
  EXPECT_NE(j.find("\"process\": \"con\\\"troller\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"reason with \\\"quotes\\\"\\n\""), std::string::npos) << j;
  // Exactly one "scenario" key: the injected one stayed inside the string.
  EXPECT_EQ(j.find("\"scenario\":", j.find("\"scenario\":") + 1), std::string::npos) << j;
}

}  // namespace
}  // namespace lcdr::scenario
