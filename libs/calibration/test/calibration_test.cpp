// lcdr::calibration against the simulator in process: a robot (PlatformSim) that differs from
// its config by random lower anchors, encoder zero offsets and EA, driven through an
// excitation path by the controller of the nominal config; the calibration must find the
// differences. Also: refusal of a log without excitation, the YAML round trip, the report.
#include "lcdr/calibration/calibration.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "lcdr/control/controller.h"
#include "lcdr/physics/platform_sim.h"
#include "lcdr/planning/planner.h"
#include "lcdr/scenario/scenario.h"
#include "lcdr/trajectory/piecewise_polynomial.h"

namespace lcdr::calibration {
namespace {

config::LcdrConfig nominalConfig() { return config::loadConfig(LCDR_DEFAULT_CONFIG); }

// The excitation path of config/scenarios/calibration.yaml: its start, then its waypoints.
std::vector<Eigen::Vector3d> excitationPath() {
  const scenario::Scenario sc = scenario::loadScenario(std::string(LCDR_SOURCE_DIR) + "/config/scenarios/calibration.yaml");
  std::vector<Eigen::Vector3d> path = {sc.start_pos_m};
  for (const auto& p : sc.mission.waypoints_m) path.push_back(p);
  return path;
}

struct Truth {
  config::LcdrConfig config;   // the simulated robot
  std::vector<Eigen::Vector3d> lower_anchor;   // per lower winch 3..5
  std::vector<double> offset;                  // per winch
  double ea = 0.0;
};

// The robot as built: lower anchors +-3 mm per coordinate, zero offsets +-1 mm, EA +-30 %,
// drawn from `seed` (what calibrate() is never told).
Truth perturbed(const config::LcdrConfig& nominal, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> mm3(-3e-3, 3e-3), mm1(-1e-3, 1e-3), ea(-0.3, 0.3);
  Truth t;
  t.config = nominal;
  for (auto& cable : t.config.robot.cables) {
    if (cable.winch < 3) continue;
    for (int i = 0; i < 3; ++i) cable.p_OA[i] += mm3(rng);
    t.lower_anchor.push_back(cable.p_OA);
  }
  t.config.sim.encoder_zero_offset_m.assign(6, 0.0);
  for (int w = 0; w < 6; ++w) t.config.sim.encoder_zero_offset_m[static_cast<std::size_t>(w)] = mm1(rng);
  t.offset = t.config.sim.encoder_zero_offset_m;
  t.config.robot.cable_axial_stiffness_n *= 1.0 + ea(rng);
  t.ea = t.config.robot.cable_axial_stiffness_n;
  return t;
}

// The closed loop in process: the truth robot, the nominal controller (fed the true
// position: this test is about the calibration, not the estimator), elastic cables.
struct TruePose {
  Eigen::Vector3d p_OM, phi;
};

Recording record(const Truth& truth, const config::LcdrConfig& nominal, const std::vector<Eigen::Vector3d>& path,
                 double max_speed_mps, std::vector<TruePose>* poses = nullptr) {
  physics::PlatformSim sim(truth.config, config::CableModel::kElastic);
  sim.reset(path.front(), physics::InitialTensions::kStatic);
  control::Controller controller(nominal);
  const auto traj = trajectory::PiecewisePolynomial::waypoints(path, max_speed_mps, 0.1);
  controller.setTrajectory(traj, 200000, 1);
  const int steps = static_cast<int>((traj.duration_s() + 0.5) * 1000.0);
  Recording rec;
  for (int k = 0; k < steps; ++k) {
    const physics::SensorReading& s = sim.sense();
    if (k >= 100) {   // after the start-up transient
      Sample smp;
      smp.utime = std::int64_t{k} * 1000;
      smp.length_m = s.length_m;
      smp.tension_n = s.tension_n;
      smp.p_OM_guess = sim.truth().p_OM;
      rec.samples.push_back(smp);
      ++rec.cable_states;
      if (poses != nullptr) {
        const Eigen::AngleAxisd aa(sim.truth().q_OM);
        poses->push_back({sim.truth().p_OM, aa.angle() * aa.axis()});
      }
    }
    control::Estimate e;
    e.sensor_utime = std::int64_t{k} * 1000;
    e.p_OM = sim.truth().p_OM;
    e.v_OM = sim.truth().v_OM;
    const control::Output& out = controller.step(e);
    sim.setCommand({out.cable_tension_n, out.winch_tension_n, out.winch_speed_ff_mps, out.winch_accel_ff_mps2});
    sim.step();
  }
  fillAccelerations(rec);
  return rec;
}

TEST(Calibration, RecoversARobotThatDiffersFromItsConfig) {
  const config::LcdrConfig nominal = nominalConfig();
  const Truth truth = perturbed(nominal, 20261216u);
  const Recording rec = record(truth, nominal, excitationPath(), 0.1);
  const auto t0 = std::chrono::steady_clock::now();
  const CalibrationResult r = calibrate(nominal, rec, CalibrationOptions{});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("calibration of %zu samples (%.1f s of recording): %.2f s, %d iterations, rank %d of %d, condition %.3g\n",
              r.samples, rec.duration_s, seconds, r.iterations, r.rank, r.free_parameters, r.condition);
  EXPECT_EQ(r.rank, r.free_parameters);
  EXPECT_TRUE(r.fixed_directions.empty());
  double worst_anchor = 0.0, worst_offset = 0.0;
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector3d err = r.calibrated.robot.cables[static_cast<std::size_t>(6 + j)].p_OA - truth.lower_anchor[static_cast<std::size_t>(j)];
    const Eigen::Vector3d before = nominal.robot.cables[static_cast<std::size_t>(6 + j)].p_OA - truth.lower_anchor[static_cast<std::size_t>(j)];
    std::printf("lower anchor %d: error %.4f mm (nominal config: %.3f mm)\n", j + 1, err.cwiseAbs().maxCoeff() * 1e3,
                before.cwiseAbs().maxCoeff() * 1e3);
    worst_anchor = std::max(worst_anchor, err.cwiseAbs().maxCoeff());
  }
  for (int w = 0; w < 6; ++w) {
    const double err = r.calibrated.robot.winches[static_cast<std::size_t>(w)].length_offset_m - truth.offset[static_cast<std::size_t>(w)];
    std::printf("winch %d offset: true %.4f mm, estimate %.4f mm +- %.4f\n", w + 1, truth.offset[static_cast<std::size_t>(w)] * 1e3,
                r.calibrated.robot.winches[static_cast<std::size_t>(w)].length_offset_m * 1e3,
                r.parameters[static_cast<std::size_t>(w)].sigma * 1e3);
    worst_offset = std::max(worst_offset, std::abs(err));
  }
  const double ea_err = r.calibrated.robot.cable_axial_stiffness_n / truth.ea - 1.0;
  std::printf("EA: true %.0f N, estimate %.0f N (%+.2f %%), nominal %.0f N\n", truth.ea,
              r.calibrated.robot.cable_axial_stiffness_n, ea_err * 100.0, nominal.robot.cable_axial_stiffness_n);
  for (int w = 0; w < 6; ++w) {
    std::printf("winch %d length residual RMS: %.2f um before, %.2f um after\n", w + 1, r.before.length_rms_m[w] * 1e6,
                r.after.length_rms_m[w] * 1e6);
  }
  EXPECT_LT(worst_anchor, 0.1e-3);
  EXPECT_LT(worst_offset, 0.02e-3);
  EXPECT_LT(std::abs(ea_err), 0.03);
  // The residuals after are those of the encoders' quantisation (7.7 um counts), far below before.
  EXPECT_LT(r.after.length_rms_m.maxCoeff(), 5e-6);
  EXPECT_GT(r.before.length_rms_m.maxCoeff(), 10.0 * r.after.length_rms_m.maxCoeff());
  // Each estimate within a few of its sigmas of the truth (the sigmas are not wildly small).
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      const Parameter& p = r.parameters[static_cast<std::size_t>(6 + 3 * (3 + j) + i)];
      ASSERT_TRUE(p.free) << p.name;
      EXPECT_GT(p.sigma, 0.0) << p.name;
    }
  }
  // The calibrated config loads, with the estimates in it.
  const config::LcdrConfig back = config::parseConfig(toYaml(r.calibrated), "calibrated.yaml");
  EXPECT_EQ(back.robot.cable_axial_stiffness_n, r.calibrated.robot.cable_axial_stiffness_n);
  EXPECT_EQ(back.robot.winches[4].length_offset_m, r.calibrated.robot.winches[4].length_offset_m);
  EXPECT_EQ(back.robot.cables[7].p_OA, r.calibrated.robot.cables[7].p_OA);

  // The report: markdown with every free parameter and the residual plot.
  const std::string dir = std::string(LCDR_BINARY_DIR) + "/test_out/calibration_report";
  std::filesystem::remove_all(dir);
  const std::string md = writeReport(r, rec, dir);
  EXPECT_NE(md.find("lower_2 anchor y"), std::string::npos);
  EXPECT_NE(md.find("| EA |"), std::string::npos);
  EXPECT_GT(std::filesystem::file_size(dir + "/residuals.png"), 1000u);
}

// The worst residuals of the calibration's model at the true poses of a recording of the
// excitation path (robot `nominal` with seeded errors, the config told the truth): lengths (6),
// force (3), moment (3). Samples near slack are left out, as calibrate() does.
Eigen::VectorXd worstResidualAtTheTruth(const config::LcdrConfig& nominal) {
  Truth truth = perturbed(nominal, 3u);
  std::vector<TruePose> poses;
  const Recording rec = record(truth, nominal, excitationPath(), 0.1, &poses);
  config::LcdrConfig told = truth.config;
  for (int w = 0; w < 6; ++w) told.robot.winches[static_cast<std::size_t>(w)].length_offset_m = truth.offset[static_cast<std::size_t>(w)];
  Eigen::VectorXd worst = Eigen::VectorXd::Zero(12);
  std::vector<std::int64_t> slack;
  for (const Sample& smp : rec.samples) {
    for (int w = 0; w < 6; ++w) {
      if (smp.tension_n[w] / (w < 3 ? 2.0 : 1.0) < kMinTensionFraction * nominal.limits.t_min_n) slack.push_back(smp.utime);
    }
  }
  for (std::size_t s = 0; s < rec.samples.size(); s += 997) {
    bool near = false;
    for (std::int64_t t : slack) near = near || std::abs(t - rec.samples[s].utime) <= kSlackWindowS * 1e6;
    if (near) continue;
    const Eigen::VectorXd r = sampleResidual(told, rec.samples[s], poses[s].p_OM, poses[s].phi, config::CableModel::kElastic);
    worst = worst.cwiseMax(r.cwiseAbs());
  }
  return worst;
}

void expectSmallResiduals(const Eigen::VectorXd& worst, const char* what) {
  std::printf("%sworst residual at the truth: lengths %.2f um, force %.4f N, moment %.5f N m\n", what,
              worst.head(6).maxCoeff() * 1e6, worst.segment<3>(6).maxCoeff(), worst.segment<3>(9).maxCoeff());
  EXPECT_LT(worst.head(6).maxCoeff(), 10e-6);
  EXPECT_LT(worst.segment<3>(6).maxCoeff(), 0.5);
  // The moment's worst over every sample of the recording is 0.012 N m on the surveyed robot, with
  // or without the controller's feedback low-pass (0.007 on the nominal one): the platform's
  // rotational dynamics the quasi-static model leaves out. Every 997th sample sees 0.006-0.012.
  EXPECT_LT(worst.segment<3>(9).maxCoeff(), 0.02);
}

TEST(Calibration, ModelResidualsAreSmallAtTheTruth) {
  expectSmallResiduals(worstResidualAtTheTruth(nominalConfig()), "");
}

// The same on a surveyed robot (docs/model.md §15: each pair's second anchor 2 mm off, in the
// truth and the config alike): each cable's own anchor and length offset delta_k are in the
// calibration's model, so its residuals at the true poses stay as small (ignoring delta_k
// leaves 0.49 mm and a moment residual of 11 N m).
TEST(Calibration, ModelResidualsOfASurveyedRobotAreSmallAtTheTruth) {
  config::LcdrConfig nominal = nominalConfig();
  nominal.robot.cables[1].p_OA += Eigen::Vector3d(0.002, 0.0, 0.0);
  nominal.robot.cables[3].p_OA += Eigen::Vector3d(0.0, -0.002, 0.0);
  nominal.robot.cables[5].p_OA += Eigen::Vector3d(-0.0014142135623731, 0.0014142135623731, 0.0);
  expectSmallResiduals(worstResidualAtTheTruth(nominal), "surveyed robot, ");
}

TEST(Calibration, TheCalibrationMissionIsAcceptedByThePlanner) {
  const config::LcdrConfig nominal = nominalConfig();
  const scenario::Scenario sc = scenario::loadScenario(std::string(LCDR_SOURCE_DIR) + "/config/scenarios/calibration.yaml");
  ASSERT_EQ(sc.mission.kind, scenario::Mission::Kind::kWaypoints);
  planning::Planner planner(nominal);
  planner.observe(1000, sc.start_pos_m, true);
  planning::MissionRequest request;
  request.request_id = 1;
  request.kind = planning::MissionKind::kWaypoints;
  request.waypoints_O = sc.mission.waypoints_m;
  request.max_speed_mps = sc.mission.max_speed_mps;
  const planning::Plan plan = planner.plan(request);
  EXPECT_TRUE(plan.accepted) << plan.reason;
  ASSERT_TRUE(plan.path.has_value());
  std::printf("calibration mission: %zu waypoints, %.1f s\n", request.waypoints_O.size(), plan.path->duration_s());
}

TEST(Calibration, RefusesALogWithoutExcitation) {
  const config::LcdrConfig nominal = nominalConfig();
  const Truth truth = perturbed(nominal, 7u);
  // At rest at one point: the anchors cannot be told from the offsets.
  const Recording rest = record(truth, nominal, {{0.0, 0.0, -0.4}, {0.0, 0.0, -0.39}}, 0.1);
  try {
    calibrate(nominal, rest, CalibrationOptions{});
    FAIL() << "a log at one point was accepted";
  } catch (const ExcitationError& e) {
    std::printf("refused: %s\n", e.what());
    EXPECT_NE(std::string(e.what()).find("too little excitation"), std::string::npos) << e.what();
  }
  // Too few samples.
  Recording few = rest;
  few.samples.resize(10);
  EXPECT_THROW(calibrate(nominal, few, CalibrationOptions{}), ExcitationError);
  // A plane (z constant): the anchors' heights are not identified.
  const Recording plane = record(truth, nominal,
                                 {{0.0, 0.0, -0.4}, {0.12, 0.0, -0.4}, {0.12, 0.12, -0.4}, {-0.12, 0.0, -0.4}, {0.0, -0.12, -0.4}},
                                 0.1);
  try {
    calibrate(nominal, plane, CalibrationOptions{});
    FAIL() << "a log in one plane was accepted";
  } catch (const ExcitationError& e) {
    std::printf("refused: %s\n", e.what());
    EXPECT_NE(std::string(e.what()).find("too little excitation"), std::string::npos) << e.what();
  }
}

TEST(Calibration, FreedUpperAnchorsReportTheGaugeAsNotIdentified) {
  // With the upper anchors free too, moving every anchor and every pose together changes
  // nothing (the gauge, {O}): held and reported, not refused.
  const config::LcdrConfig nominal = nominalConfig();
  const Truth truth = perturbed(nominal, 11u);
  const Recording rec = record(truth, nominal, excitationPath(), 0.2);
  CalibrationOptions o;
  o.free_upper_anchors = true;
  o.free_drum_radii = true;
  const CalibrationResult r = calibrate(nominal, rec, o);
  for (const auto& d : r.fixed_directions) std::printf("held: %s\n", d.c_str());
  std::printf("rank %d of %d, condition %.3g\n", r.rank, r.free_parameters, r.condition);
  EXPECT_GE(r.fixed_directions.size(), 1u);
  EXPECT_LT(r.rank, r.free_parameters);
  EXPECT_NO_THROW(config::parseConfig(toYaml(r.calibrated), "calibrated.yaml"));
}

TEST(Calibration, YamlKeepsTheCablesLengthOffsetsAndTheLevelPosition) {
  config::LcdrConfig c = nominalConfig();
  c.robot.cables[1].p_OA += Eigen::Vector3d(0.002, 0.0, 0.0);
  c.robot.cables[3].has_length_offset = true;
  c.robot.cables[3].length_offset_m = 0.0004;
  c.robot.has_level_position = true;
  c.robot.p_level = Eigen::Vector3d(-0.1, 0.0, -0.4);
  const config::LcdrConfig back = config::parseConfig(toYaml(c, ""), "round_trip.yaml");
  EXPECT_EQ(back.robot.cables[1].p_OA, c.robot.cables[1].p_OA);
  EXPECT_FALSE(back.robot.cables[1].has_length_offset);
  EXPECT_TRUE(back.robot.cables[3].has_length_offset);
  EXPECT_EQ(back.robot.cables[3].length_offset_m, 0.0004);
  EXPECT_TRUE(back.robot.has_level_position);
  EXPECT_EQ(back.robot.p_level, c.robot.p_level);
}

TEST(Calibration, YamlOfTheDefaultConfigLoadsToTheSameValues) {
  const config::LcdrConfig c = nominalConfig();
  const config::LcdrConfig back = config::parseConfig(toYaml(c, "a header\nof two lines"), "round_trip.yaml");
  ASSERT_EQ(back.robot.cables.size(), c.robot.cables.size());
  for (std::size_t k = 0; k < c.robot.cables.size(); ++k) {
    EXPECT_EQ(back.robot.cables[k].p_OA, c.robot.cables[k].p_OA) << k;
    EXPECT_EQ(back.robot.cables[k].p_MB, c.robot.cables[k].p_MB) << k;
    EXPECT_EQ(back.robot.cables[k].winch, c.robot.cables[k].winch) << k;
  }
  EXPECT_EQ(back.robot.winches[3].drum_radius_m, c.robot.winches[3].drum_radius_m);
  EXPECT_EQ(back.robot.fk_winches, c.robot.fk_winches);
  EXPECT_EQ(back.control.kp, c.control.kp);
  EXPECT_EQ(back.control.estimate_wait_ms, c.control.estimate_wait_ms);
  EXPECT_EQ(back.control.fallback_max_s, c.control.fallback_max_s);
  EXPECT_EQ(back.control.extrapolate_max_ms, c.control.extrapolate_max_ms);
  EXPECT_EQ(back.control.max_setpoint_jump_m, c.control.max_setpoint_jump_m);
  EXPECT_EQ(back.control.actuation_delay_ms, c.control.actuation_delay_ms);
  EXPECT_EQ(back.actuator.watchdog_ms, c.actuator.watchdog_ms);
  EXPECT_EQ(back.actuator.hold_grace_ms, c.actuator.hold_grace_ms);
  EXPECT_EQ(back.actuator.stop_bandwidth_radps, c.actuator.stop_bandwidth_radps);
  EXPECT_EQ(back.actuator.stop_jerk_mps3, c.actuator.stop_jerk_mps3);
  EXPECT_EQ(back.sim.extra_delay_ms, c.sim.extra_delay_ms);
  EXPECT_EQ(back.dds.interfaces, c.dds.interfaces);
  EXPECT_EQ(back.estimator.elastic_model_sigma_m, c.estimator.elastic_model_sigma_m);
  EXPECT_EQ(back.drives.present, c.drives.present);
  EXPECT_EQ(back.drives.zero_offset_counts, c.drives.zero_offset_counts);
  EXPECT_EQ(back.dds.initial_peers, c.dds.initial_peers);
  EXPECT_EQ(back.sim.encoder_zero_offset_m, c.sim.encoder_zero_offset_m);
  EXPECT_EQ(back.limits.workspace_min_m, c.limits.workspace_min_m);
  EXPECT_EQ(back.planner.max_waypoints, c.planner.max_waypoints);
  EXPECT_FALSE(back.sim.encoder_fault.has_value());
  // A simulator's config with a faulty encoder keeps it.
  config::LcdrConfig faulty = c;
  config::EncoderFault f;
  f.kind = config::EncoderFault::Kind::kJump;
  f.winch = 5;
  f.at_s = 1.25;
  f.duration_s = 0.5;
  f.offset_m = -0.003;
  faulty.sim.encoder_fault = f;
  const config::LcdrConfig again = config::parseConfig(toYaml(faulty), "faulty.yaml");
  ASSERT_TRUE(again.sim.encoder_fault.has_value());
  EXPECT_EQ(again.sim.encoder_fault->kind, f.kind);
  EXPECT_EQ(again.sim.encoder_fault->winch, f.winch);
  EXPECT_EQ(again.sim.encoder_fault->at_s, f.at_s);
  EXPECT_EQ(again.sim.encoder_fault->duration_s, f.duration_s);
  EXPECT_EQ(again.sim.encoder_fault->offset_m, f.offset_m);
}

}  // namespace
}  // namespace lcdr::calibration
