#include "lcdr/physics/platform_sim.h"

#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

namespace lcdr::physics {
namespace {

using config::CableModel;

config::LcdrConfig loadDefault() { return config::loadConfig(LCDR_DEFAULT_CONFIG); }

const Eigen::Vector3d kHold(0.0, 0.0, -0.4);   // the circle's start, docs/model.md §5

double rotationAngle(const Truth& truth) {
  return Eigen::AngleAxisd(truth.q_OM).angle();
}

ActuatorCommand staticCommand(const PlatformSim& sim, const Eigen::VectorXd& t) {
  ActuatorCommand c;
  c.cable_tension_n = t;
  sim.model().winchTensions(t, c.winch_tension_n);
  c.winch_speed_ff_mps.setZero(sim.model().numWinches());
  c.winch_accel_ff_mps2.setZero(sim.model().numWinches());
  return c;
}

TEST(PlatformSim, FreeFallWithZeroTensionsMatchesHalfGTSquared) {
  PlatformSim sim(loadDefault(), CableModel::kIdeal);
  sim.reset(kHold, InitialTensions::kZero);
  const int steps = 300;   // 0.3 s at 1 kHz
  for (int i = 0; i < steps; ++i) sim.step();
  const double t = sim.time();
  const double h = sim.controlPeriod() / sim.substeps();
  // Semi-implicit Euler (v first, then x) with step h gives z = -g h^2 N (N + 1) / 2,
  // i.e. the exact 1/2 g t^2 plus 1/2 g t h: that is the accepted error.
  const double drop = kHold.z() - sim.truth().p_OM.z();
  EXPECT_NEAR(drop, 0.5 * 9.81 * t * t, 0.5 * 9.81 * t * h + 1e-12);
  EXPECT_NEAR(sim.truth().v_OM.z(), -9.81 * t, 1e-9);
  EXPECT_NEAR(sim.truth().p_OM.head<2>().norm(), 0.0, 1e-15);
  EXPECT_EQ(sim.truth().cable_tension_n.maxCoeff(), 0.0);
}

TEST(PlatformSim, IdealStaticHoldDriftsLessThanOneMicrometrePerSecond) {
  PlatformSim sim(loadDefault(), CableModel::kIdeal);
  sim.reset(kHold, InitialTensions::kStatic);
  double max_rotation = 0.0;
  for (int i = 0; i < 1000; ++i) {
    sim.step();
    max_rotation = std::max(max_rotation, rotationAngle(sim.truth()));
  }
  EXPECT_LE((sim.truth().p_OM - kHold).norm(), 1e-6);
  EXPECT_LE(max_rotation, 1e-6);
  Eigen::VectorXd t0;
  ASSERT_TRUE(sim.staticTensions(kHold, t0));
  EXPECT_NEAR(sim.truth().cable_tension_n[0], t0[0], 1e-9);
}

TEST(PlatformSim, ElasticStaticHoldSettlesWithoutRotation) {
  PlatformSim sim(loadDefault(), CableModel::kElastic);
  sim.reset(kHold, InitialTensions::kStatic);
  double max_rotation = 0.0;
  for (int i = 0; i < 1000; ++i) {
    sim.step();
    max_rotation = std::max(max_rotation, rotationAngle(sim.truth()));
  }
  EXPECT_LE(max_rotation, 1e-4);   // 0.1 mrad
  EXPECT_LE(sim.truth().v_OM.norm(), 1e-4);
  EXPECT_LE((sim.truth().p_OM - kHold).norm(), 1e-3);
  // The cables carry the static tensions they started with (the stack's static hold).
  Eigen::VectorXd t0;
  ASSERT_TRUE(sim.staticTensions(kHold, t0));
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(sim.truth().cable_tension_n[k], t0[k], 0.5) << k;
}

// The simulator starts at the bare static hold, without the controller's pair margins (see
// staticTensions): the model document's figures.
TEST(PlatformSim, StaticTensionsAreTheModelDocuments) {
  PlatformSim sim(loadDefault(), CableModel::kElastic);
  Eigen::VectorXd t0;
  ASSERT_TRUE(sim.staticTensions(kHold, t0));
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(t0[k], 20.0, 1e-9) << k;   // 20 N upper, 38.461 N lower (docs/model.md §5)
  for (int k = 6; k < 9; ++k) EXPECT_NEAR(t0[k], 38.461, 1e-3) << k;
}

// A small torque about x: the ideal cables' geometric stiffness (8.4 N m/rad about x,
// docs/model.md §5) gives an undamped oscillation about tau / K; elastic cables on
// shared drums (the parallelograms) are far stiffer.
TEST(PlatformSim, SmallTorqueGivesASmallRestoringRotation) {
  const double tau = 0.01;   // N m
  const Eigen::Vector3d torque(tau, 0, 0);
  double ideal_mean = 0.0, ideal_max = 0.0, elastic_max = 0.0;
  {
    PlatformSim sim(loadDefault(), CableModel::kIdeal);
    sim.reset(kHold, InitialTensions::kStatic);
    sim.setDisturbance(Eigen::Vector3d::Zero(), torque);
    const int steps = 500;
    for (int i = 0; i < steps; ++i) {
      sim.step();
      const Eigen::AngleAxisd aa(sim.truth().q_OM);
      const double about_x = aa.angle() * aa.axis().x();
      ideal_mean += about_x / steps;
      ideal_max = std::max(ideal_max, std::abs(about_x));
    }
  }
  const double expected = tau / 8.4;   // rad
  EXPECT_GT(ideal_mean, 0.0);          // rotates with the torque ...
  EXPECT_NEAR(ideal_mean, expected, 0.25 * expected);   // ... about tau / K on average
  EXPECT_LE(ideal_max, 2.2 * expected);                 // and stays bounded (restoring)
  {
    PlatformSim sim(loadDefault(), CableModel::kElastic);
    sim.reset(kHold, InitialTensions::kStatic);
    sim.setDisturbance(Eigen::Vector3d::Zero(), torque);
    for (int i = 0; i < 500; ++i) {
      sim.step();
      elastic_max = std::max(elastic_max, rotationAngle(sim.truth()));
    }
  }
  EXPECT_GT(elastic_max, 0.0);
  EXPECT_LT(elastic_max, 0.1 * expected);
  std::printf("rotation under %.3g N m: ideal mean %.3g rad (tau/K = %.3g), max %.3g; elastic max %.3g\n",
              tau, ideal_mean, expected, ideal_max, elastic_max);
}

TEST(PlatformSim, IdealCablesNeverPush) {
  PlatformSim sim(loadDefault(), CableModel::kIdeal);
  sim.reset(kHold, InitialTensions::kStatic);
  Eigen::VectorXd t = Eigen::VectorXd::Constant(9, -50.0);   // "push": applied as 0
  sim.setCommand(staticCommand(sim, t));
  for (int i = 0; i < 100; ++i) sim.step();
  EXPECT_EQ(sim.truth().cable_tension_n.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_NEAR(sim.truth().v_OM.z(), -9.81 * 0.1, 1e-9);   // it falls, nothing pushes it
}

TEST(PlatformSim, ElasticCablesGoSlackInsteadOfPushing) {
  PlatformSim sim(loadDefault(), CableModel::kElastic);
  sim.reset(kHold, InitialTensions::kStatic);
  // Lift the platform hard, faster than the torque-controlled drums can reel in
  // (their cable acceleration is at most r^2 T_set / J ~ 280 m/s^2; 1 kN on 2 kg is
  // 500 m/s^2): the upper cables go slack and must report exactly 0.
  sim.setDisturbance(Eigen::Vector3d(0, 0, 1000.0), Eigen::Vector3d::Zero());
  bool saw_slack = false;
  for (int i = 0; i < 20; ++i) {
    sim.step();
    EXPECT_GE(sim.truth().cable_tension_n.minCoeff(), 0.0);
    saw_slack = saw_slack || sim.truth().cable_tension_n.head<6>().minCoeff() == 0.0;
    const SensorReading& r = sim.sense();
    EXPECT_GE(r.tension_n.minCoeff(), 0.0);
  }
  EXPECT_TRUE(saw_slack);
}

TEST(PlatformSim, SameInputsGiveBitIdenticalTruth) {
  auto run = [](std::vector<double>& trace) {
    config::LcdrConfig c = loadDefault();
    c.sim.encoder_noise_counts = 0.7;
    c.sim.tension_noise_n = 0.2;
    PlatformSim sim(c, CableModel::kElastic);
    sim.reset(kHold, InitialTensions::kStatic);
    Eigen::VectorXd t;
    ASSERT_TRUE(sim.staticTensions(kHold, t));
    for (int i = 0; i < 300; ++i) {
      if (i == 100) sim.setDisturbance(Eigen::Vector3d(2, 0, 0), Eigen::Vector3d::Zero());
      sim.setCommand(staticCommand(sim, t * (1.0 + 0.001 * (i % 7))));
      sim.step();
      const SensorReading& r = sim.sense();
      for (int k = 0; k < 3; ++k) trace.push_back(sim.truth().p_OM[k]);
      trace.push_back(sim.truth().q_OM.x());
      for (int w = 0; w < 6; ++w) trace.push_back(r.length_m[w]);
      for (int w = 0; w < 6; ++w) trace.push_back(r.tension_n[w]);
    }
  };
  std::vector<double> a, b;
  run(a);
  run(b);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double)));
}

TEST(PlatformSim, EncodersReadWholeCountsOfTheCableLength) {
  for (CableModel model : {CableModel::kIdeal, CableModel::kElastic}) {
    config::LcdrConfig c = loadDefault();
    PlatformSim sim(c, model);
    sim.reset(kHold, InitialTensions::kStatic);
    const SensorReading& r = sim.sense();
    const model::InverseKinematics ik = sim.model().inverseKinematics(kHold);
    const double resolution = 2.0 * M_PI * 0.02 / 16384.0;   // m per count
    for (int w = 0; w < 6; ++w) {
      const double counts = r.length_m[w] / resolution;
      EXPECT_NEAR(counts, std::round(counts), 1e-6) << w;
      // Elastic: the encoder reads the unstretched pay-out, short of the geometric
      // length by the stretch T L / EA (~0.1 mm at 20 N).
      const double stretch = (model == CableModel::kElastic)
          ? r.tension_n[w] / sim.model().winchCables()[w].size() * ik.winch_lengths_m[w] / 1e5 : 0.0;
      EXPECT_NEAR(r.length_m[w] + stretch, ik.winch_lengths_m[w], 0.5 * resolution + 1e-9) << w;
    }
  }
}

TEST(PlatformSim, EncoderZeroOffsetShiftsEveryReading) {
  for (CableModel model : {CableModel::kIdeal, CableModel::kElastic}) {
    config::LcdrConfig c = loadDefault();
    PlatformSim plain(c, model);
    plain.reset(kHold, InitialTensions::kStatic);
    const Eigen::VectorXd before = plain.sense().length_m;
    // Whole counts, so that quantisation leaves the shift exact.
    const double resolution = 2.0 * M_PI * 0.02 / 16384.0;
    c.sim.encoder_zero_offset_m = {3 * resolution, -5 * resolution, 0.0, 130 * resolution, -1 * resolution, 7 * resolution};
    PlatformSim shifted(c, model);
    shifted.reset(kHold, InitialTensions::kStatic);
    const Eigen::VectorXd after = shifted.sense().length_m;
    for (int w = 0; w < 6; ++w) {
      EXPECT_NEAR(after[w] - before[w], c.sim.encoder_zero_offset_m[static_cast<std::size_t>(w)], 1e-9) << w;
    }
    // The physics is not changed by what the encoder reads.
    EXPECT_EQ(shifted.truth().p_OM, plain.truth().p_OM);
  }
  config::LcdrConfig bad = loadDefault();
  bad.sim.encoder_zero_offset_m = {0.0, 0.0};
  EXPECT_THROW(PlatformSim(bad, CableModel::kElastic), std::invalid_argument);
}

// Two sims of the same robot pushed by the same force, one with sim.encoder_fault: the steps
// (time, readings of both) of `steps` control periods; reading 0 is at t = 0.
struct FaultRun {
  std::vector<double> t;
  std::vector<SensorReading> plain, faulty;
  std::vector<Eigen::Vector3d> p_plain, p_faulty;
};

FaultRun runWithEncoderFault(config::LcdrConfig c, CableModel model, const config::EncoderFault& fault, int steps) {
  PlatformSim plain(c, model);
  c.sim.encoder_fault = fault;
  PlatformSim faulty(c, model);
  FaultRun run;
  for (PlatformSim* s : {&plain, &faulty}) {
    s->reset(kHold, InitialTensions::kStatic);
    s->setDisturbance(Eigen::Vector3d(6.0, -3.0, 2.0), Eigen::Vector3d::Zero());   // every drum turns
  }
  for (int k = 0; k <= steps; ++k) {
    if (k > 0) {
      plain.step();
      faulty.step();
    }
    run.t.push_back(faulty.time());
    run.plain.push_back(plain.sense());
    run.faulty.push_back(faulty.sense());
    run.p_plain.push_back(plain.truth().p_OM);
    run.p_faulty.push_back(faulty.truth().p_OM);
  }
  return run;
}

TEST(PlatformSim, StuckEncoderFreezesItsReadingForItsWindowOnly) {
  const double resolution = 2.0 * M_PI * 0.02 / 16384.0;
  for (CableModel model : {CableModel::kIdeal, CableModel::kElastic}) {
    config::EncoderFault f;
    f.kind = config::EncoderFault::Kind::kStuck;
    f.winch = 4;   // a lower winch
    f.at_s = 0.05;
    f.duration_s = 0.1;
    const FaultRun run = runWithEncoderFault(loadDefault(), model, f, 200);
    const int first = 50, last = 149;   // the steps of [0.05, 0.15)
    ASSERT_NEAR(run.t[first], 0.05, 1e-9);
    for (std::size_t k = 0; k < run.t.size(); ++k) {
      const int ki = static_cast<int>(k);
      const SensorReading &p = run.plain[k], &q = run.faulty[k];
      EXPECT_EQ(run.p_faulty[k], run.p_plain[k]) << "the physics does not depend on the encoder, step " << k;
      EXPECT_EQ(q.encoder_flagged, 0u) << "a stuck encoder is not flagged, step " << k;
      for (int w = 0; w < 6; ++w) {
        EXPECT_EQ(q.tension_n[w], p.tension_n[w]) << k << " " << w;
        if (w != f.winch || ki < first || ki > last) {
          EXPECT_EQ(q.length_m[w], p.length_m[w]) << "step " << k << " winch " << w;
          EXPECT_EQ(q.speed_mps[w], p.speed_mps[w]) << "step " << k << " winch " << w;
        } else {
          EXPECT_EQ(q.length_m[w], run.plain[first].length_m[w]) << "frozen at its value at at_s, step " << k;
          EXPECT_EQ(q.speed_mps[w], 0.0) << k;
        }
      }
    }
    // The winch did move meanwhile: the frozen reading is wrong by many counts at the end.
    EXPECT_GT(std::abs(run.plain[last].length_m[f.winch] - run.plain[first].length_m[f.winch]), 20 * resolution)
        << config::toString(model);
  }
}

TEST(PlatformSim, JumpingEncoderIsOffsetAndFlaggedWhenTheDriveCanSeeIt) {
  const double resolution = 2.0 * M_PI * 0.02 / 16384.0;
  const double period = 1e-3;
  for (CableModel model : {CableModel::kIdeal, CableModel::kElastic}) {
    for (double offset : {0.02, -0.02, 0.001}) {   // 20 mm in 1 ms: beyond any drum; 1 mm: not
      config::EncoderFault f;
      f.kind = config::EncoderFault::Kind::kJump;
      f.winch = 1;   // an upper (closed-form) winch
      f.at_s = 0.03;
      f.duration_s = 0.0;   // to the end
      f.offset_m = offset;
      const FaultRun run = runWithEncoderFault(loadDefault(), model, f, 80);
      const bool visible = std::abs(offset) > PlatformSim::kDriveEncoderStepLimitMps * period;
      EXPECT_EQ(visible, offset != 0.001);
      for (std::size_t k = 0; k < run.t.size(); ++k) {
        const bool active = k >= 30;
        const SensorReading &p = run.plain[k], &q = run.faulty[k];
        EXPECT_EQ(q.encoder_flagged, active && visible ? 1u << f.winch : 0u) << "step " << k << " offset " << offset;
        for (int w = 0; w < 6; ++w) {
          const double expected = p.length_m[w] + (active && w == f.winch ? offset : 0.0);
          // Whole counts of the offset reading: within one count of reading + offset.
          EXPECT_NEAR(q.length_m[w], expected, w == f.winch && active ? resolution : 0.0) << "step " << k << " winch " << w;
          EXPECT_EQ(q.speed_mps[w], p.speed_mps[w]) << k;
        }
      }
    }
  }
}

TEST(PlatformSim, EncoderFaultIsDeterministicAndLeavesTheNoiseAlone) {
  config::LcdrConfig c = loadDefault();
  c.sim.encoder_noise_counts = 0.7;
  c.sim.speed_noise_mps = 1e-4;
  c.sim.tension_noise_n = 0.05;
  c.sim.seed = 11;
  config::EncoderFault f;
  f.kind = config::EncoderFault::Kind::kStuck;
  f.winch = 0;
  f.at_s = 0.02;
  f.duration_s = 0.0;
  const FaultRun a = runWithEncoderFault(c, CableModel::kElastic, f, 60);
  const FaultRun b = runWithEncoderFault(c, CableModel::kElastic, f, 60);
  for (std::size_t k = 0; k < a.t.size(); ++k) {
    EXPECT_EQ(a.faulty[k].length_m, b.faulty[k].length_m) << k;
    EXPECT_EQ(a.faulty[k].speed_mps, b.faulty[k].speed_mps) << k;
    EXPECT_EQ(a.faulty[k].tension_n, b.faulty[k].tension_n) << k;
    for (int w = 1; w < 6; ++w) EXPECT_EQ(a.faulty[k].length_m[w], a.plain[k].length_m[w]) << "noise draws unchanged, " << k;
  }
  // A reset starts the encoder healthy again, and the fault repeats at the same step.
  config::LcdrConfig quiet = loadDefault();
  const FaultRun once = runWithEncoderFault(quiet, CableModel::kElastic, f, 60);
  quiet.sim.encoder_fault = f;
  PlatformSim sim(quiet, CableModel::kElastic);
  for (int round = 0; round < 2; ++round) {
    sim.reset(kHold, InitialTensions::kStatic);
    sim.setDisturbance(Eigen::Vector3d(6.0, -3.0, 2.0), Eigen::Vector3d::Zero());
    for (int k = 0; k <= 60; ++k) {
      if (k > 0) sim.step();
      EXPECT_EQ(sim.sense().length_m[0], once.faulty[static_cast<std::size_t>(k)].length_m[0]) << round << " " << k;
    }
  }
  EXPECT_NE(once.faulty[10].length_m[0], once.faulty[20].length_m[0]);   // it moved before it froze
  config::LcdrConfig bad = loadDefault();
  f.winch = 6;
  bad.sim.encoder_fault = f;
  EXPECT_THROW(PlatformSim(bad, CableModel::kElastic), std::invalid_argument);
}

TEST(PlatformSim, BrakesLockTheDrums) {
  PlatformSim sim(loadDefault(), CableModel::kElastic);
  sim.reset(kHold, InitialTensions::kStatic);
  sim.setBraked(true);
  // With the brakes on, a zero torque command changes nothing: the drums hold.
  ActuatorCommand zero = staticCommand(sim, Eigen::VectorXd::Zero(9));
  sim.setCommand(zero);
  const Eigen::VectorXd before = sim.sense().length_m;
  for (int i = 0; i < 200; ++i) sim.step();
  EXPECT_EQ(sim.sense().length_m, before);
  EXPECT_LE((sim.truth().p_OM - kHold).norm(), 1e-3);   // the platform hangs in the cables
  // Ideal model: brakes turn the cables into locked springs; the platform stays put.
  PlatformSim ideal(loadDefault(), CableModel::kIdeal);
  ideal.reset(kHold, InitialTensions::kStatic);
  ideal.setBraked(true);
  ideal.setCommand(zero);
  for (int i = 0; i < 200; ++i) ideal.step();
  EXPECT_LE((ideal.truth().p_OM - kHold).norm(), 1e-3);
  EXPECT_GT(ideal.truth().cable_tension_n.minCoeff(), 0.0);
}

TEST(PlatformSim, RefusesASubStepTooLongForTheStiffestCable) {
  config::LcdrConfig c = loadDefault();
  c.rates.physics_rate_hz = 1000.0;   // one sub-step per control step: omega h ~ 2
  try {
    PlatformSim sim(c, CableModel::kElastic);
    FAIL() << "accepted an unstable sub-step";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rates.physics_rate_hz"), std::string::npos) << e.what();
  }
  c.rates.physics_rate_hz = 10000.0;
  EXPECT_NO_THROW(PlatformSim(c, CableModel::kElastic));
}


// A centre of mass off M: gravity at G has the moment r_g x m g about M. Tensions that balance
// the platform for r_g = 0 (force balance, no cable moment about M) leave, about G, the moment
// -r_g x sum(f_k) = r_g x m g; from rest the platform starts turning with
// alpha = I^-1 (r_g x m g) and M moves with -alpha t x r_g. Computed here by hand, not by the model.
TEST(PlatformSim, ComOffsetGivesTheGravityMomentAboutM) {
  config::LcdrConfig centred = loadDefault();
  config::LcdrConfig offset = centred;
  offset.robot.p_MG = Eigen::Vector3d(0.01, 0.0, 0.0);
  PlatformSim reference(centred, CableModel::kIdeal);
  Eigen::VectorXd t0;
  ASSERT_TRUE(reference.staticTensions(kHold, t0));
  PlatformSim sim(offset, CableModel::kIdeal);
  sim.reset(kHold, InitialTensions::kZero);
  sim.setCommand(staticCommand(sim, t0));
  EXPECT_LE((sim.truth().p_OM - kHold).norm(), 1e-15);   // truth reports M, not G

  sim.step();   // 1 ms: the rotation (~5e-5 rad) barely turns the cable lines
  const double t = sim.time();
  const Eigen::Vector3d mg = offset.robot.mass_kg * offset.robot.gravity_mps2;
  const Eigen::Vector3d alpha = (offset.robot.p_MG.cross(mg)).cwiseQuotient(offset.robot.inertia_kgm2);
  const Eigen::Vector3d w_expected = alpha * t;
  const Eigen::Vector3d v_expected = -w_expected.cross(offset.robot.p_MG);
  // 1 % of the value: first order in t, the lines turn by ~w t / 2.
  constexpr double kRel = 1e-2;
  EXPECT_GT(w_expected.norm(), 0.05);   // the case is not trivial: ~0.1 rad/s
  EXPECT_LE((sim.truth().w_OM - w_expected).norm(), kRel * w_expected.norm())
      << sim.truth().w_OM.transpose() << " vs " << w_expected.transpose();
  EXPECT_LE((sim.truth().v_OM - v_expected).norm(), kRel * v_expected.norm())
      << sim.truth().v_OM.transpose() << " vs " << v_expected.transpose();

  // The same platform started with its own static tensions (the model's required wrench with
  // r_g, Eq. 16) holds still: physics and model agree on the moment.
  PlatformSim held(offset, CableModel::kIdeal);
  held.reset(kHold, InitialTensions::kStatic);
  double max_rotation = 0.0;
  for (int i = 0; i < 1000; ++i) {
    held.step();
    max_rotation = std::max(max_rotation, rotationAngle(held.truth()));
  }
  EXPECT_LE(max_rotation, 1e-6);
  EXPECT_LE((held.truth().p_OM - kHold).norm(), 1e-6);
  // ... and the tensions differ from the centred ones (the moment needs them).
  EXPECT_GT((held.command().cable_tension_n - t0).cwiseAbs().maxCoeff(), 0.1);
}

// sim.extra_delay_ms: a command set before step 0 with 3 ms of delay gives exactly the run of
// an undelayed simulator that holds the initial command for 3 steps and then gets it.
TEST(PlatformSim, ExtraDelayAppliesACommandWholePeriodsLater) {
  config::LcdrConfig delayed_config = loadDefault();
  delayed_config.sim.extra_delay_ms = 3.0;
  PlatformSim delayed(delayed_config, CableModel::kElastic);
  PlatformSim direct(loadDefault(), CableModel::kElastic);
  delayed.reset(kHold, InitialTensions::kStatic);
  direct.reset(kHold, InitialTensions::kStatic);
  ActuatorCommand c = delayed.command();
  c.winch_tension_n *= 1.2;   // pulls up and sideways
  c.cable_tension_n *= 1.2;
  delayed.setCommand(c);
  for (int k = 0; k < 3; ++k) {
    direct.step();
    delayed.step();
    EXPECT_NE(delayed.command().winch_tension_n, c.winch_tension_n) << "step " << k;
  }
  direct.setCommand(c);
  for (int k = 0; k < 200; ++k) {
    direct.step();
    delayed.step();
    ASSERT_EQ(delayed.command().winch_tension_n, c.winch_tension_n);
    ASSERT_EQ(std::memcmp(direct.truth().p_OM.data(), delayed.truth().p_OM.data(), 3 * sizeof(double)), 0)
        << "step " << k;
  }
  EXPECT_GT((direct.truth().p_OM - kHold).norm(), 1e-4);   // it moved: the comparison saw something

  config::LcdrConfig half = loadDefault();
  half.sim.extra_delay_ms = 0.5;   // not a whole control period (1 ms)
  EXPECT_THROW(PlatformSim(half, CableModel::kIdeal), std::invalid_argument);
}

// A surveyed geometry (docs/model.md §15): each pair's second anchor 2 mm off the exact
// parallelogram, in the model and the simulator alike.
config::LcdrConfig surveyedConfig() {
  config::LcdrConfig c = loadDefault();
  c.robot.cables[1].p_OA += Eigen::Vector3d(0.002, 0.0, 0.0);
  c.robot.cables[3].p_OA += Eigen::Vector3d(0.0, -0.002, 0.0);
  c.robot.cables[5].p_OA += Eigen::Vector3d(-0.0014142135623731, 0.0014142135623731, 0.0);
  return c;
}

TEST(PlatformSim, SurveyedGeometryHoldsStillAtTheModelsRotationAndReadsItsWinchLengths) {
  config::LcdrConfig c = surveyedConfig();
  c.sim.quantize_encoders = false;
  const Eigen::Vector3d p(-0.1, 0.05, -0.4);   // off the level position: R(p) != I
  PlatformSim sim(c, CableModel::kIdeal);
  ASSERT_FALSE(sim.model().isParallelogram());
  sim.reset(p, InitialTensions::kStatic);
  const Eigen::Matrix3d R = sim.model().platformRotation(p);
  const double angle = Eigen::AngleAxisd(R).angle();
  std::printf("platform rotation of the surveyed geometry at the hold: %.3f mrad\n", 1e3 * angle);
  EXPECT_GT(angle, 1e-4);
  const model::InverseKinematics ik = sim.model().inverseKinematics(p);
  {
    const SensorReading& r = sim.sense();
    for (int w = 0; w < 6; ++w) EXPECT_NEAR(r.length_m[w], ik.winch_lengths_m[w], 1e-12) << w;
  }
  double max_turn = 0.0;
  for (int i = 0; i < 1000; ++i) {
    sim.step();
    max_turn = std::max(max_turn, Eigen::AngleAxisd(sim.truth().q_OM.toRotationMatrix() * R.transpose()).angle());
  }
  EXPECT_LE((sim.truth().p_OM - p).norm(), 1e-6);
  EXPECT_LE(max_turn, 1e-6);
  const SensorReading& r = sim.sense();
  for (int w = 0; w < 6; ++w) EXPECT_NEAR(r.length_m[w], ik.winch_lengths_m[w], 1e-6) << w;
}

TEST(PlatformSim, SurveyedGeometryElasticHoldSettlesAtTheModelsRotation) {
  config::LcdrConfig c = surveyedConfig();
  c.sim.quantize_encoders = false;
  const Eigen::Vector3d p(-0.1, 0.05, -0.4);
  PlatformSim sim(c, CableModel::kElastic);
  sim.reset(p, InitialTensions::kStatic);
  const Eigen::Matrix3d R = sim.model().platformRotation(p);
  const model::InverseKinematics ik = sim.model().inverseKinematics(p);
  {
    // The encoders read the unstretched pay-out: the model's winch length less the stretch.
    const SensorReading& r = sim.sense();
    for (int w = 0; w < 6; ++w) {
      const double n = static_cast<double>(sim.model().winchCables()[w].size());
      EXPECT_NEAR(r.length_m[w] + r.tension_n[w] / n * ik.winch_lengths_m[w] / 1e5, ik.winch_lengths_m[w], 2e-6) << w;
    }
  }
  double max_turn = 0.0;
  for (int i = 0; i < 1000; ++i) {
    sim.step();
    max_turn = std::max(max_turn, Eigen::AngleAxisd(sim.truth().q_OM.toRotationMatrix() * R.transpose()).angle());
  }
  // Reset gives each cable the free length of its static tension, so the platform stays at
  // R(p) as the parallelogram robot stays level (0.1 mrad).
  EXPECT_LE(max_turn, 1e-4);
  EXPECT_LE(sim.truth().v_OM.norm(), 1e-4);
  EXPECT_LE((sim.truth().p_OM - p).norm(), 1e-3);
}

}  // namespace
}  // namespace lcdr::physics
