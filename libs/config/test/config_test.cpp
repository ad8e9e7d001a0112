#include "lcdr/config/config.h"

#include <fstream>
#include <regex>
#include <string>

#include <gtest/gtest.h>

namespace lcdr::config {
namespace {

std::string defaultText() {
  std::ifstream in(LCDR_DEFAULT_CONFIG);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Replaces the first match of `pattern` in the default config and expects the
// loader to fail with a message containing every one of `expected`.
void expectError(const std::string& pattern, const std::string& replacement,
                 const std::vector<std::string>& expected) {
  const std::string text = defaultText();
  const std::string changed =
      std::regex_replace(text, std::regex(pattern), replacement, std::regex_constants::format_first_only);
  ASSERT_NE(changed, text) << "pattern did not match: " << pattern;
  try {
    parseConfig(changed, "test.yaml");
    FAIL() << "no error for " << replacement;
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    for (const auto& part : expected) {
      EXPECT_NE(what.find(part), std::string::npos) << "message '" << what << "' lacks '" << part << "'";
    }
    EXPECT_EQ(what.rfind("test.yaml: ", 0), 0u) << what;
  }
}

TEST(Config, DefaultLoadsWithTheDocumentedGeometry) {
  const LcdrConfig c = loadConfig(LCDR_DEFAULT_CONFIG);
  EXPECT_EQ(c.robot.name, "LCDR");
  EXPECT_DOUBLE_EQ(c.robot.mass_kg, 2.0);
  ASSERT_EQ(c.robot.cables.size(), 9u);
  ASSERT_EQ(c.robot.winches.size(), 6u);
  EXPECT_EQ(c.robot.cables[0].winch, 0);
  EXPECT_EQ(c.robot.cables[1].winch, 0);
  EXPECT_EQ(c.robot.cables[8].winch, 5);
  EXPECT_EQ(c.robot.fk_winches, (std::array<int, 3>{0, 1, 2}));
  // Table 1: |c'_i| = 107 mm (upper), 103 mm (lower); r = 365 mm midpoints; R = 705 mm.
  constexpr double kDigitsTol = 1e-13;   // coordinates are written with 15 digits
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(c.robot.cables[k].p_MB.norm(), 0.107, kDigitsTol) << k;
  }
  for (int k = 6; k < 9; ++k) {
    EXPECT_NEAR(c.robot.cables[k].p_MB.norm(), 0.103, kDigitsTol) << k;
    EXPECT_NEAR(c.robot.cables[k].p_OA.head<2>().norm(), 0.705, kDigitsTol) << k;
    EXPECT_DOUBLE_EQ(c.robot.cables[k].p_OA.z(), -0.99) << k;
  }
  for (int pair = 0; pair < 3; ++pair) {
    const Eigen::Vector3d mid = 0.5 * (c.robot.cables[2 * pair].p_OA + c.robot.cables[2 * pair + 1].p_OA);
    EXPECT_NEAR(mid.norm(), 0.365, kDigitsTol) << pair;
  }
  EXPECT_DOUBLE_EQ(c.limits.t_min_n, 20.0);
  EXPECT_DOUBLE_EQ(c.control.kp.x(), 4800.0);
}

TEST(Config, MissingFileNamesThePath) {
  try {
    loadConfig("/nonexistent/lcdr.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/lcdr.yaml: cannot open"), std::string::npos);
  }
}

TEST(Config, InvalidYamlIsReported) {
  EXPECT_THROW(parseConfig("robot: [unclosed", "bad.yaml"), ConfigError);
}

TEST(Config, NegativeMass) {
  expectError("mass_kg: 2.0", "mass_kg: -2", {"robot.mass_kg must be > 0, got -2"});
}

TEST(Config, ComOffsetWithinThePlatform) {
  expectError(R"(com_offset_m: \[0.0, 0.0, 0.0\])", "com_offset_m: [0.06, 0.0, 0.0]",
              {"robot.com_offset_m must have a length <= 0.05 m, got 0.06"});
  const std::string text = std::regex_replace(defaultText(), std::regex(R"(com_offset_m: \[0.0, 0.0, 0.0\])"),
                                              "com_offset_m: [0.01, 0.0, -0.005]");
  EXPECT_DOUBLE_EQ(parseConfig(text, "test.yaml").robot.p_MG.z(), -0.005);
}

TEST(Config, ComUncertaintyIsALengthWithinThePlatform) {
  expectError("com_uncertainty_m: 0.01", "com_uncertainty_m: -0.001",
              {"robot.com_uncertainty_m must be a length in [0, 0.05] m, got -0.001"});
  expectError("com_uncertainty_m: 0.01", "com_uncertainty_m: 0.2",
              {"robot.com_uncertainty_m must be a length in [0, 0.05] m, got 0.2"});
  expectError("  com_uncertainty_m: 0.01[^\n]*\n", "", {"robot.com_uncertainty_m is missing"});
  const std::string text = std::regex_replace(defaultText(), std::regex("com_uncertainty_m: 0.01"), "com_uncertainty_m: 0");
  EXPECT_EQ(parseConfig(text, "test.yaml").robot.com_uncertainty_m, 0.0);
  EXPECT_DOUBLE_EQ(parseConfig(defaultText(), "test.yaml").robot.com_uncertainty_m, 0.01);
}

TEST(Config, ExtraDelayInRange) {
  expectError("extra_delay_ms: 0.0", "extra_delay_ms: -1", {"sim.extra_delay_ms must be in [0, 100], got -1"});
  expectError("extra_delay_ms: 0.0", "extra_delay_ms: 101", {"sim.extra_delay_ms must be in [0, 100], got 101"});
}

TEST(Config, NonNumericValue) {
  expectError("mass_kg: 2.0", "mass_kg: heavy", {"robot.mass_kg must be a number, got 'heavy'"});
}

TEST(Config, NonFiniteValue) {
  expectError("t_min_n: 20.0", "t_min_n: .nan", {"limits.t_min_n must be a finite number"});
}

TEST(Config, MissingKey) {
  expectError("  t_max_n: 2000.0[^\n]*\n", "", {"limits.t_max_n is missing"});
}

TEST(Config, UnknownKeyIsAMisspelling) {
  expectError("mass_kg: 2.0", "mass_kg: 2.0\n  mas_kg: 2.0", {"robot.mas_kg is not a known key"});
}

TEST(Config, VectorOfWrongLength) {
  expectError("com_offset_m: \\[0.0, 0.0, 0.0\\]", "com_offset_m: [0.0, 0.0]",
              {"robot.com_offset_m must be a list of 3 numbers", "got a list of 2"});
}

TEST(Config, WinchOutOfRange) {
  expectError("winch: 4,", "winch: 7,", {"robot.cables[6].winch must name a winch 1..6", "got 7"});
}

// A surveyed geometry: each pair's second anchor 2 mm off the exact parallelogram.
std::string surveyedText() {
  std::string text = defaultText();
  const std::vector<std::pair<std::string, std::string>> moves = {
      {"anchor_m: [-0.365, 0.0289827534923789, 0.0]", "anchor_m: [-0.363, 0.0289827534923789, 0.0]"},
      {"anchor_m: [0.157400199203978, -0.33059064912751, 0.0]", "anchor_m: [0.157400199203978, -0.33259064912751, 0.0]"},
      {"anchor_m: [0.207599800796022, 0.301607895635131, 0.0]", "anchor_m: [0.206185587233649, 0.303022109197504, 0.0]"},
  };
  for (const auto& [from, to] : moves) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  return text;
}

TEST(Config, ASurveyedGeometryIsAccepted) {
  const LcdrConfig c = parseConfig(surveyedText(), "surveyed.yaml");
  EXPECT_DOUBLE_EQ(c.robot.cables[1].p_OA.x(), -0.363);
  // Level by default at the workspace box's centre.
  EXPECT_FALSE(c.robot.has_level_position);
  EXPECT_EQ(c.robot.p_level, 0.5 * (c.limits.workspace_min_m + c.limits.workspace_max_m));
  // An explicit level position and an explicit length offset are read.
  std::string text = surveyedText();
  text.replace(text.find("  fk_winches:"), 0, "  level_position_m: [-0.1, 0.0, -0.4]\n");
  const std::string cable = "attachment_m: [0.0264001992039777, -0.103691993335987, 0.0]}";
  text.replace(text.find(cable), cable.size(), "attachment_m: [0.0264001992039777, -0.103691993335987, 0.0], length_offset_m: 0.0012}");
  const LcdrConfig e = parseConfig(text, "surveyed.yaml");
  EXPECT_TRUE(e.robot.has_level_position);
  EXPECT_EQ(e.robot.p_level, Eigen::Vector3d(-0.1, 0.0, -0.4));
  EXPECT_TRUE(e.robot.cables[3].has_length_offset);
  EXPECT_DOUBLE_EQ(e.robot.cables[3].length_offset_m, 0.0012);
}

TEST(Config, CrossedPairIsRefusedAsCrossing) {
  // Both attachment points swapped sides: spacing fine, order reversed.
  std::string text = defaultText();
  const std::string a = "attachment_m: [-0.103, -0.0289827534923789, 0.0]";
  const std::string b = "attachment_m: [-0.103, 0.0289827534923789, 0.0]";
  const auto at_a = text.find(a);
  const auto at_b = text.find(b);
  ASSERT_NE(at_a, std::string::npos);
  ASSERT_NE(at_b, std::string::npos);
  text.replace(at_b, b.size(), a);
  text.replace(at_a, a.size(), b);
  try {
    parseConfig(text, "test.yaml");
    FAIL() << "a crossing pair was accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("robot.cables[1] 'upper_1b' and 'upper_1a' (winch 1) cross"), std::string::npos) << what;
    EXPECT_NE(what.find("opposite order"), std::string::npos) << what;
  }
}

TEST(Config, DegeneratePairIsRefused) {
  // upper_1b's anchor 2 mm from upper_1a's.
  expectError("anchor_m: \\[-0.365, 0.0289827534923789, 0.0\\]", "anchor_m: [-0.365, -0.0269827534923789, 0.0]",
              {"robot.cables[1]", "'upper_1b' and 'upper_1a' (winch 1) form a degenerate pair", "anchors 0.002 m",
               "must be >= 0.005 m"});
}

TEST(Config, PairFarOffAParallelogramIsRefused) {
  expectError("anchor_m: \\[-0.365, 0.0289827534923789, 0.0\\]", "anchor_m: [-0.35, 0.0289827534923789, 0.0]",
              {"robot.cables[1]", "'upper_1b' and 'upper_1a' (winch 1) are 0.015 m off a parallelogram", "must be <= 0.01 m"});
}

TEST(Config, LevelPositionLiesInTheWorkspaceBox) {
  expectError("  fk_winches:", "  level_position_m: [0.0, 0.0, 0.1]\n  fk_winches:",
              {"robot.level_position_m must lie in the workspace box", "got [0, 0, 0.1]"});
  expectError("  fk_winches:", "  level_position_m: [0.0, 0.0]\n  fk_winches:",
              {"robot.level_position_m must be a list of 3 numbers"});
}

TEST(Config, LengthOffsetsAreValidated) {
  const std::string first = "attachment_m: \\[-0.103, -0.0289827534923789, 0.0\\]\\}";
  expectError(first, "attachment_m: [-0.103, -0.0289827534923789, 0.0], length_offset_m: 0.001}",
              {"robot.cables[0].length_offset_m must not be given for 'upper_1a', the first cable of winch 1"});
  const std::string second = "attachment_m: \\[-0.103, 0.0289827534923789, 0.0\\]\\}";
  expectError(second, "attachment_m: [-0.103, 0.0289827534923789, 0.0], length_offset_m: 0.05}",
              {"robot.cables[1].length_offset_m must be within +-0.02 m", "got 0.05"});
  // 15 mm on a 58 mm pair would turn the platform by ~0.25 rad: refused with the pose.
  expectError(second, "attachment_m: [-0.103, 0.0289827534923789, 0.0], length_offset_m: 0.015}",
              {"robot.cables the pairs' offsets from a parallelogram turn the platform by", "must be <= 0.15 rad",
               "at p_OM = ["});
}

TEST(Config, TensionBoundsOrdered) {
  expectError("t_max_n: 2000.0", "t_max_n: 10", {"limits.t_max_n must be > limits.t_min_n (20)", "got 10"});
}

TEST(Config, UnstableGainsRejected) {
  expectError("ki: \\[64000.0", "ki: [900000.0",
              {"control.ki[0] must be < kd * kp = 576000", "Routh-Hurwitz", "got 900000"});
}

TEST(Config, WorkspaceBoxOrdered) {
  expectError("workspace_max_m: \\[0.30", "workspace_max_m: [-0.50",
              {"limits.workspace_max_m[0] must be > workspace_min_m[0]"});
}

TEST(Config, PhysicsRateIsAMultipleOfControlRate) {
  expectError("physics_rate_hz: 10000.0", "physics_rate_hz: 1500",
              {"rates.physics_rate_hz must be a whole multiple of rates.control_rate_hz (1000)"});
}

TEST(Config, NonIntegerEncoder) {
  expectError("encoder_counts_per_rev: 16384", "encoder_counts_per_rev: 1.5",
              {"robot.winches[0].encoder_counts_per_rev must be an integer"});
}

TEST(Config, FkWinchesDistinct) {
  expectError("fk_winches: \\[1, 2, 3\\]", "fk_winches: [1, 1, 3]", {"robot.fk_winches must name 3 different"});
}

TEST(Config, UnknownCableModel) {
  expectError("cable_model: ideal", "cable_model: rubber", {"sim.cable_model must be 'ideal' or 'elastic', got 'rubber'"});
}

TEST(Config, BooleanMustBeTrueOrFalse) {
  expectError("compensate_tilt: true", "compensate_tilt: maybe",
              {"estimator.compensate_tilt must be true or false, got 'maybe'"});
}

TEST(Config, ComplianceIdentificationKeysAreValidated) {
  expectError("compliance_scale_min: 0.3", "compliance_scale_min: 1.5",
              {"estimator.compliance_scale_min must be in (0, 1]", "got 1.5"});
  expectError("compliance_scale_max: 3.0", "compliance_scale_max: 0.9",
              {"estimator.compliance_scale_max must be in [1, 100]", "got 0.9"});
  expectError("compliance_prior_sigma: 0.5", "compliance_prior_sigma: 0", {"estimator.compliance_prior_sigma must be > 0"});
  expectError("compliance_walk_per_sqrt_s: 0.01", "compliance_walk_per_sqrt_s: -1",
              {"estimator.compliance_walk_per_sqrt_s must be >= 0"});
  expectError("compliance_noise_m: 2.0e-5", "compliance_noise_m: 0", {"estimator.compliance_noise_m must be > 0"});
  expectError("identify_com_offset: true", "identify_com_offset: 3", {"estimator.identify_com_offset"});
  expectError("feedback_lowpass_hz: 30.0", "feedback_lowpass_hz: 5", {"control.feedback_lowpass_hz must be 0 (off) or in [10, 200] Hz"});
  expectError("feedback_lowpass_hz: 30.0", "feedback_lowpass_hz: 500", {"control.feedback_lowpass_hz must be 0 (off) or in [10, 200] Hz"});
  expectError("identify_compliance: true", "identify_compliance: often",
              {"estimator.identify_compliance must be true or false"});
  expectError("  identify_compliance: true\n", "\n", {"estimator.identify_compliance is missing"});
}

TEST(Config, VelocityFilterKeysAreValidated) {
  const LcdrConfig c = loadConfig(LCDR_DEFAULT_CONFIG);
  EXPECT_GT(c.estimator.disturbance_walk_mps2_per_sqrt_s, 0.0);
  EXPECT_GE(c.estimator.tension_sigma_n, 0.0);
  expectError("tension_sigma_n: 0.5 ", "tension_sigma_n: -0.1 ", {"estimator.tension_sigma_n must be in [0, 100] N", "got -0.1"});
  expectError("disturbance_walk_mps2_per_sqrt_s: 20.0", "disturbance_walk_mps2_per_sqrt_s: 0",
              {"estimator.disturbance_walk_mps2_per_sqrt_s must be in (0, 1e4]", "got 0"});
  expectError("  disturbance_walk_mps2_per_sqrt_s: 20.0\n", "\n", {"estimator.disturbance_walk_mps2_per_sqrt_s is missing"});
  EXPECT_GT(c.estimator.tension_blend_tau_s, 0.0);
  expectError("tension_blend_tau_s: 0.05", "tension_blend_tau_s: -0.01",
              {"estimator.tension_blend_tau_s must be in [0, 10] s", "got -0.01"});
  expectError("tension_blend_tau_s: 0.05", "tension_blend_tau_s: .nan",
              {"estimator.tension_blend_tau_s must be a finite number"});
  expectError("  tension_blend_tau_s: 0.05\n", "\n", {"estimator.tension_blend_tau_s is missing"});
  EXPECT_EQ(parseConfig(std::regex_replace(defaultText(), std::regex("tension_blend_tau_s: 0.05"),
                                    "tension_blend_tau_s: 0"),
                        "test.yaml")
                .estimator.tension_blend_tau_s,
            0.0);
  // The filter without an input had a process noise; a config that still sets it is told why.
  expectError("  tension_sigma_n: 0.5 ", "  accel_noise_mps2: 20.0\n  tension_sigma_n: 0.5 ",
              {"estimator.accel_noise_mps2 is no longer read", "estimator.disturbance_walk_mps2_per_sqrt_s"});
}

TEST(Config, MissingSection) {
  expectError("\nrates:(.|\n)*", "\n", {"rates is missing"});
  expectError("\nsim:(.|\n)*", "\n", {"sim is missing"});
}

TEST(Config, DrivesSectionLoads) {
  const LcdrConfig c = loadConfig(LCDR_DEFAULT_CONFIG);
  ASSERT_TRUE(c.drives.present);
  EXPECT_EQ(c.drives.node_ids, (std::vector<int>{1, 2, 3, 4, 5, 6}));
  EXPECT_DOUBLE_EQ(c.drives.rated_torque_nm, 2.5);
  EXPECT_EQ(c.drives.zero_offset_counts.size(), 6u);
  EXPECT_GT(c.actuator.watchdog_ms, 0.0);
}

TEST(Config, DrivesSectionIsOptional) {
  const std::string text = defaultText();
  const auto at = text.find("\ndrives:");
  ASSERT_NE(at, std::string::npos);
  const LcdrConfig c = parseConfig(text.substr(0, at + 1), "test.yaml");
  EXPECT_FALSE(c.drives.present);
}

TEST(Config, DrivesErrorsNameKeyAndValue) {
  expectError("node_ids: \\[1, 2, 3, 4, 5, 6\\]", "node_ids: [1, 2, 3, 4, 5]",
              {"drives.node_ids must be a list of 6 numbers"});
  expectError("node_ids: \\[1, 2, 3, 4, 5, 6\\]", "node_ids: [1, 2, 3, 4, 5, 128]",
              {"drives.node_ids[5] must be a CANopen node id", "got 128"});
  expectError("node_ids: \\[1, 2, 3, 4, 5, 6\\]", "node_ids: [1, 2, 3, 4, 5, 1]",
              {"drives.node_ids[5] must differ", "got 1 twice"});
  expectError("rated_torque_nm: 2.5", "rated_torque_nm: -1", {"drives.rated_torque_nm must be > 0, got -1"});
  expectError("heartbeat_producer_ms: 20", "heartbeat_producer_ms: 70000",
              {"drives.heartbeat_producer_ms must be a whole number of ms 1..65535", "got 70000"});
  expectError("gear_ratio: 1.0", "gear_ratio: 1.0\n  gear_ration: 2", {"drives.gear_ration is not a known key"});
  expectError("rpdo_transmission_type: 1", "rpdo_transmission_type: 254",
              {"drives.rpdo_transmission_type must be 1 (synchronous", "got 254"});
  expectError("zero_offset_counts: \\[0, 0, 0, 0, 0, 0\\]", "zero_offset_counts: [0, 0, 0.5, 0, 0, 0]",
              {"drives.zero_offset_counts[2] must be a whole number", "got 0.5"});
}

TEST(Config, ActuatorSectionAndItsOldKeys) {
  const LcdrConfig c = loadConfig(LCDR_DEFAULT_CONFIG);
  EXPECT_GE(c.actuator.watchdog_ms, 2.0);
  expectError("watchdog_ms: 5.0", "watchdog_ms: 1.0", {"actuator.watchdog_ms must be in [2 control periods", "got 1"});
  expectError("hold_grace_ms: 15.0", "hold_grace_ms: -1", {"actuator.hold_grace_ms must be in [0, 1000]", "got -1"});
  expectError("stop_bandwidth_radps: 25.0", "stop_bandwidth_radps: 5000",
              {"actuator.stop_bandwidth_radps must be > 0", "got 5000"});
  expectError("stop_jerk_mps3: 1000.0", "stop_jerk_mps3: 0", {"actuator.stop_jerk_mps3 must be > 0", "got 0"});
  expectError("\nactuator:(.|\n)*?stop_jerk_mps3: 1000.0[^\n]*\n", "\n", {"actuator is missing"});
  // The keys the actuator section replaced are refused, naming the new ones.
  expectError("heartbeat_rate_hz: 10.0", "heartbeat_rate_hz: 10.0\n  command_watchdog_ms: 50.0",
              {"rates.command_watchdog_ms is no longer read", "actuator.watchdog_ms"});
  expectError("heartbeat_rate_hz: 10.0", "heartbeat_rate_hz: 10.0\n  estimate_stale_ms: 5.0",
              {"rates.estimate_stale_ms is no longer read", "control.estimate_wait_ms"});
  expectError("tpdo_timeout_cycles: 5", "tpdo_timeout_cycles: 5\n  command_timeout_ms: 20.0",
              {"drives.command_timeout_ms is no longer read", "actuator.watchdog_ms"});
  expectError("tpdo_timeout_cycles: 5", "tpdo_timeout_cycles: 5\n  hold_grace_ms: 30.0",
              {"drives.hold_grace_ms is no longer read", "actuator.hold_grace_ms"});
}

TEST(Config, EncoderZeroOffsetIsOptionalAndValidated) {
  const LcdrConfig plain = loadConfig(LCDR_DEFAULT_CONFIG);
  EXPECT_EQ(plain.sim.encoder_zero_offset_m, std::vector<double>(6, 0.0));
  const std::string text = std::regex_replace(
      defaultText(), std::regex("\nsim:\n"), "\nsim:\n  encoder_zero_offset_m: [0.001, -0.0005, 0, 0, 0.0002, -0.001]\n",
      std::regex_constants::format_first_only);
  const LcdrConfig c = parseConfig(text, "test.yaml");
  EXPECT_EQ(c.sim.encoder_zero_offset_m, (std::vector<double>{0.001, -0.0005, 0, 0, 0.0002, -0.001}));
  expectError("\nsim:\n", "\nsim:\n  encoder_zero_offset_m: [0.001, 0, 0]\n",
              {"sim.encoder_zero_offset_m must be a list of 6 numbers"});
  expectError("\nsim:\n", "\nsim:\n  encoder_zero_offset_m: [0, 0, 0.5, 0, 0, 0]\n",
              {"sim.encoder_zero_offset_m[2] must be within +-0.1 m", "got 0.5"});
}

TEST(Config, EncoderFaultIsOptionalAndValidated) {
  EXPECT_FALSE(loadConfig(LCDR_DEFAULT_CONFIG).sim.encoder_fault.has_value());
  const auto with = [](const std::string& fault) {
    return std::regex_replace(defaultText(), std::regex("\nsim:\n"), "\nsim:\n  encoder_fault: " + fault + "\n",
                              std::regex_constants::format_first_only);
  };
  const LcdrConfig stuck = parseConfig(with("{winch: 2, kind: stuck, at_s: 2.5, duration_s: 0}"), "test.yaml");
  ASSERT_TRUE(stuck.sim.encoder_fault.has_value());
  EXPECT_EQ(stuck.sim.encoder_fault->kind, EncoderFault::Kind::kStuck);
  EXPECT_EQ(stuck.sim.encoder_fault->winch, 1);   // 1-based in the file
  EXPECT_EQ(stuck.sim.encoder_fault->at_s, 2.5);
  EXPECT_EQ(stuck.sim.encoder_fault->duration_s, 0.0);
  const LcdrConfig jump = parseConfig(with("{winch: 6, kind: jump, at_s: 0, duration_s: 1.5, offset_m: -0.02}"), "test.yaml");
  ASSERT_TRUE(jump.sim.encoder_fault.has_value());
  EXPECT_EQ(jump.sim.encoder_fault->kind, EncoderFault::Kind::kJump);
  EXPECT_EQ(jump.sim.encoder_fault->winch, 5);
  EXPECT_EQ(jump.sim.encoder_fault->duration_s, 1.5);
  EXPECT_EQ(jump.sim.encoder_fault->offset_m, -0.02);

  const auto refused = [&](const std::string& fault, const std::vector<std::string>& parts) {
    expectError("\nsim:\n", "\nsim:\n  encoder_fault: " + fault + "\n", parts);
  };
  refused("{winch: 0, kind: stuck, at_s: 1, duration_s: 0}", {"sim.encoder_fault.winch must be >= 1, got 0"});
  refused("{winch: 7, kind: stuck, at_s: 1, duration_s: 0}", {"sim.encoder_fault.winch must be a winch of the robot, 1..6, got 7"});
  refused("{winch: 2.5, kind: stuck, at_s: 1, duration_s: 0}", {"sim.encoder_fault.winch must be an integer"});
  refused("{winch: 1, kind: frozen, at_s: 1, duration_s: 0}", {"sim.encoder_fault.kind must be 'stuck' or 'jump', got 'frozen'"});
  refused("{winch: 1, kind: stuck, at_s: -0.1, duration_s: 0}", {"sim.encoder_fault.at_s must be in [0,", "got -0.1"});
  refused("{winch: 1, kind: stuck, at_s: .nan, duration_s: 0}", {"sim.encoder_fault.at_s must be a finite number"});
  refused("{winch: 1, kind: stuck, at_s: 1, duration_s: -1}", {"sim.encoder_fault.duration_s must be in [0,", "got -1"});
  refused("{winch: 1, kind: stuck, at_s: 1}", {"sim.encoder_fault.duration_s is missing"});
  refused("{winch: 1, kind: jump, at_s: 1, duration_s: 0}", {"sim.encoder_fault.offset_m is missing"});
  refused("{winch: 1, kind: jump, at_s: 1, duration_s: 0, offset_m: 0}", {"sim.encoder_fault.offset_m must be non-zero"});
  refused("{winch: 1, kind: jump, at_s: 1, duration_s: 0, offset_m: 2}", {"sim.encoder_fault.offset_m must be non-zero and within +-1 m", "got 2"});
  refused("{winch: 1, kind: stuck, at_s: 1, duration_s: 0, offset_m: 0.01}", {"sim.encoder_fault.offset_m is for kind 'jump' only"});
  refused("{winch: 1, kind: stuck, at_s: 1, duration_s: 0, start_s: 1}", {"sim.encoder_fault.start_s is not a known key"});
  refused("[1, stuck]", {"sim.encoder_fault must be a map"});
}

TEST(Config, EncoderFaultRoundTripsThroughItsYamlAndASimConfig) {
  EncoderFault f;
  f.kind = EncoderFault::Kind::kJump;
  f.winch = 3;
  f.at_s = 2.123456789012345;
  f.duration_s = 0.1;
  f.offset_m = 0.0123456789;
  const EncoderFault back = parseEncoderFault(encoderFaultYaml(f), "encoder_fault", 6);
  EXPECT_EQ(back.kind, f.kind);
  EXPECT_EQ(back.winch, f.winch);
  EXPECT_EQ(back.at_s, f.at_s);
  EXPECT_EQ(back.duration_s, f.duration_s);
  EXPECT_EQ(back.offset_m, f.offset_m);
  // The scenario's key name is in its messages.
  try {
    parseEncoderFault("{winch: 9, kind: stuck, at_s: 1, duration_s: 0}", "encoder_fault", 6);
    ADD_FAILURE() << "winch 9 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("encoder_fault.winch must be a winch of the robot, 1..6, got 9"), std::string::npos)
        << e.what();
  }
  // A simulator's config: the same robot, plus the fault, without dds:.
  const std::string text = simConfigWithEncoderFault(defaultText(), f, "lcdr.yaml");
  const LcdrConfig plain = parseConfig(defaultText(), "lcdr.yaml");
  const LcdrConfig sim = parseConfig(text, "sim.yaml");
  ASSERT_TRUE(sim.sim.encoder_fault.has_value());
  EXPECT_EQ(sim.sim.encoder_fault->offset_m, f.offset_m);
  EXPECT_EQ(sim.sim.encoder_fault->at_s, f.at_s);
  EXPECT_EQ(sim.robot.mass_kg, plain.robot.mass_kg);
  EXPECT_EQ(sim.robot.cables[4].p_OA, plain.robot.cables[4].p_OA);
  EXPECT_EQ(sim.estimator.fault_threshold_sigma, plain.estimator.fault_threshold_sigma);
  EXPECT_EQ(text.find("dds:"), std::string::npos);
  EXPECT_THROW(simConfigWithEncoderFault("robot: {}\n", f, "x.yaml"), ConfigError);
}

TEST(Config, WinchLengthOffsetIsOptionalAndValidated) {
  EXPECT_EQ(loadConfig(LCDR_DEFAULT_CONFIG).robot.winches[2].length_offset_m, 0.0);
  const std::string text = std::regex_replace(
      defaultText(), std::regex("encoder_counts_per_rev: 16384\\}"), "encoder_counts_per_rev: 16384, length_offset_m: -0.0012}",
      std::regex_constants::format_first_only);
  const LcdrConfig c = parseConfig(text, "test.yaml");
  EXPECT_EQ(c.robot.winches[0].length_offset_m, -0.0012);
  EXPECT_EQ(c.robot.winches[1].length_offset_m, 0.0);
  expectError("encoder_counts_per_rev: 16384\\}", "encoder_counts_per_rev: 16384, length_offset_m: 0.2}",
              {"robot.winches[0].length_offset_m must be within +-0.1 m", "got 0.2"});
}

}  // namespace
}  // namespace lcdr::config
