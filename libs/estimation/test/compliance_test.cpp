// Tests of the online cable-compliance identification (ComplianceIdentifier, and the
// Estimator that uses it) against independent references: encoder pay-outs generated from
// the inverse kinematics with a known stiffness EA_true (l_w = L_w / (1 + T_w / (n_w EA_true)),
// quantised, noisy), and the ODE simulator's elastic cables with its EA scaled. The
// identified scale must be c = EA_model / EA_true. Random cases use fixed seeds.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <gtest/gtest.h>

#include "lcdr/config/config.h"
#include "lcdr/control/controller.h"
#include "lcdr/estimation/compliance.h"
#include "lcdr/estimation/estimator.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/physics/platform_sim.h"
#include "lcdr/trajectory/circle.h"
#include "lcdr/trajectory/piecewise_polynomial.h"
#include "lcdr/testing/workspace.h"

namespace lcdr::estimation {
namespace {

constexpr std::int64_t kPeriodUs = 1000;

config::LcdrConfig defaultConfig() { return config::loadConfig(LCDR_DEFAULT_CONFIG); }

// Elastic encoders of our own: the pay-out that stretches to the geometric length under the
// winch tension with stiffness ea_true, in whole counts after Gaussian noise.
class ElasticEncoders {
 public:
  ElasticEncoders(const config::LcdrConfig& c, double ea_true, double noise_counts, std::uint64_t seed)
      : model_(c.robot), ea_true_(ea_true), noise_counts_(noise_counts), rng_(seed) {
    for (const auto& w : c.robot.winches) counts_per_m_.push_back(w.encoder_counts_per_rev / (2.0 * M_PI * w.drum_radius_m));
  }
  Eigen::VectorXd read(const Eigen::Vector3d& p_OM, const Eigen::VectorXd& tension_n) {
    Eigen::VectorXd L;
    model_.winchLengths(p_OM, L);
    for (int w = 0; w < L.size(); ++w) {
      const double n = static_cast<double>(model_.winchCables()[static_cast<std::size_t>(w)].size());
      const double payout = L[w] / (1.0 + tension_n[w] / (n * ea_true_));
      double counts = payout * counts_per_m_[static_cast<std::size_t>(w)];
      if (noise_counts_ > 0.0) counts += noise_counts_ * normal_(rng_);
      L[w] = std::round(counts) / counts_per_m_[static_cast<std::size_t>(w)];
    }
    return L;
  }

 private:
  model::RobotModel model_;
  double ea_true_, noise_counts_;
  std::vector<double> counts_per_m_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

// Winch tensions that vary smoothly along a path (the loop's tensions do), 20..200 N per cable.
Eigen::VectorXd tensionsAt(double t_s, const Eigen::VectorXd& phase, const config::LcdrConfig& c) {
  Eigen::VectorXd T(6);
  for (int w = 0; w < 6; ++w) {
    int n = 0;
    for (const auto& cable : c.robot.cables) n += cable.winch == w ? 1 : 0;
    T[w] = n * (110.0 + 90.0 * std::sin(2.0 * M_PI * 0.7 * t_s + phase[w]));
  }
  return T;
}

// The estimator's config for elastic readings without the tilt (the synthetic readings above
// have none): stretch compensation with the model's EA, the encoder's own sigma.
config::LcdrConfig stretchConfig(double noise_counts) {
  auto c = defaultConfig();
  c.estimator.compensate_stretch = true;
  c.estimator.compensate_tilt = false;
  c.estimator.identify_compliance = true;
  c.estimator.encoder_sigma_counts = std::sqrt(1.0 / 12.0 + noise_counts * noise_counts);
  return c;
}

// ---- Convergence -------------------------------------------------------------------------

TEST(Compliance, ConvergesToTheTrueScaleOverRandomCases) {
  // 40 seeded cases: the true scale anywhere in 0.4..2.5, encoder noise 0..1 count, a random
  // smooth path through the workspace centre, tensions varying along it. After 2 s the scale
  // must be within 1 % (and its own 4 sigma plus 0.2 %) of EA_model / EA_true, every sample
  // OK: model error alone is never a fault.
  std::mt19937_64 rng(20261217);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double worst = 0.0;
  for (int trial = 0; trial < 40; ++trial) {
    const double c_true = 0.4 * std::pow(2.5 / 0.4, unit(rng));
    const double noise = unit(rng);
    const auto c = stretchConfig(noise);
    Estimator est(c);
    ElasticEncoders enc(c, c.robot.cable_axial_stiffness_n / c_true, noise, 100 + trial);
    Eigen::VectorXd phase(6);
    for (int w = 0; w < 6; ++w) phase[w] = 2.0 * M_PI * unit(rng);
    const Eigen::Vector3d centre(0.04 * (unit(rng) - 0.5), 0.04 * (unit(rng) - 0.5), -0.4 + 0.1 * (unit(rng) - 0.5));
    const Eigen::Vector3d amp(0.03 * unit(rng), 0.03 * unit(rng), 0.02 * unit(rng));
    int not_ok = 0;
    for (int i = 0; i <= 2000; ++i) {
      const double t = i * 1e-3;
      const Eigen::Vector3d p = centre + Eigen::Vector3d(amp.x() * std::sin(2.1 * t), amp.y() * std::cos(1.7 * t),
                                                         amp.z() * std::sin(1.3 * t + 0.5));
      const Eigen::VectorXd T = tensionsAt(t, phase, c);
      const Estimate& e = est.update(i * kPeriodUs, enc.read(p, T), T);
      if (e.health != Health::kOk) ++not_ok;
    }
    const ComplianceIdentifier& id = est.compliance();
    const double err = std::abs(id.scale() - c_true);
    worst = std::max(worst, err / c_true);
    EXPECT_LE(err, 0.01 * c_true) << "trial " << trial << ": c_true " << c_true << ", noise " << noise;
    EXPECT_LE(err, 4.0 * id.sigma() + 0.002 * c_true) << "trial " << trial << ": sigma " << id.sigma();
    EXPECT_EQ(not_ok, 0) << "trial " << trial << ": c_true " << c_true;
    EXPECT_GT(id.used(), 1000) << "trial " << trial;
  }
  std::printf("worst relative scale error after 2 s: %.3g\n", worst);
}

TEST(Compliance, SimulatorsElasticCablesGiveTheirScale) {
  // The ODE simulator's elastic cables at rest at random static poses, its EA x 0.5 and x 2
  // (the robustness suite's extremes): c = 2 and 0.5.
  for (double ea_scale : {0.5, 2.0}) {
    auto c = stretchConfig(0.0);
    auto c_sim = c;
    c_sim.robot.cable_axial_stiffness_n *= ea_scale;
    c_sim.sim.quantize_encoders = true;
    c_sim.sim.encoder_noise_counts = 0.0;
    c_sim.sim.tension_noise_n = 0.0;
    physics::PlatformSim sim(c_sim, config::CableModel::kElastic);
    std::mt19937_64 rng(31);
    int used = 0;
    std::int64_t utime = 0;
    // One estimator for all poses: each is re-acquired from the closed form (a jump), the
    // scale is kept.
    Estimator tracker(c);
    while (used < 300) {
      const Eigen::Vector3d p = lcdr::testing::randomWorkspacePoint(c, rng);
      try {
        sim.reset(p, physics::InitialTensions::kStatic);
      } catch (const std::invalid_argument&) {
        continue;
      }
      ++used;
      const physics::SensorReading& s = sim.sense();
      utime += 100 * kPeriodUs;   // beyond kMaxFilterGapS: every pose from the closed form
      const Estimate& e = tracker.update(utime, s.length_m, s.tension_n);
      ASSERT_NE(e.health, Health::kLost) << "at " << p.transpose();
    }
    const double c_true = 1.0 / ea_scale;
    EXPECT_NEAR(tracker.compliance().scale(), c_true, 0.01 * c_true) << "EA x " << ea_scale;
    // The velocity filter follows a softer robot (sigma_d / c^1.5 for c > 1), not a stiffer one.
    EXPECT_DOUBLE_EQ(tracker.filter().disturbanceWalk(),
                     c.estimator.disturbance_walk_mps2_per_sqrt_s /
                         std::pow(std::max(1.0, tracker.last().compliance_scale), 1.5))
        << "EA x " << ea_scale;
    std::printf("simulator EA x %.2f: identified scale %.4f (true %.4f), sigma %.2g, %ld used, %ld gated\n", ea_scale,
                tracker.compliance().scale(), c_true, tracker.compliance().sigma(), tracker.compliance().used(),
                tracker.compliance().gated());
  }
}

// The loop closed on the true pose (so the motion does not depend on the estimator) on the
// simulator's elastic circle with EA x 0.5, tilt correction on: the identified scale makes the
// stretch and the tilt right again.
TEST(Compliance, ElasticCircleWithSoftCablesIsEstimatedAccurately) {
  auto run = [](bool identify, double* scale) {
    auto c = defaultConfig();
    config::applyCableModel(c, config::CableModel::kElastic);
    c.estimator.identify_compliance = identify;
    auto c_sim = c;
    c_sim.robot.cable_axial_stiffness_n *= 0.5;
    physics::PlatformSim sim(c_sim, config::CableModel::kElastic);
    sim.reset(Eigen::Vector3d(0, 0, -0.4), physics::InitialTensions::kStatic);
    control::Controller controller(c);
    Estimator est(c);
    const auto circle = trajectory::paperCircle();
    controller.setTrajectory(
        trajectory::PiecewisePolynomial::hermiteFit([&](double t) { return circle.evaluate(t); }, 5.0, 0.01), 0, 1);
    double sum_sq = 0.0;
    int n = 0;
    for (int k = 0; k <= 5000; ++k) {
      const physics::SensorReading& s = sim.sense();
      const Estimate& e = est.update(k * 1000, s.length_m, s.tension_n);
      if (k >= 1000) {   // after the first second
        sum_sq += (e.p_OM - sim.truth().p_OM).squaredNorm();
        ++n;
      }
      control::Estimate ce;
      ce.sensor_utime = k * 1000;
      ce.p_OM = sim.truth().p_OM;
      ce.v_OM = sim.truth().v_OM;
      const control::Output& out = controller.step(ce);
      sim.setCommand(physics::ActuatorCommand{out.cable_tension_n, out.winch_tension_n, out.winch_speed_ff_mps,
                                              out.winch_accel_ff_mps2});
      sim.step();
    }
    *scale = est.compliance().scale();
    return std::sqrt(sum_sq / n);
  };
  double c_on = 0.0, c_off = 0.0;
  const double with = run(true, &c_on);
  const double without = run(false, &c_off);
  std::printf("elastic circle, EA x 0.5: RMS estimation error %.3g m with identification (scale %.4f), %.3g m "
              "without\n", with, c_on, without);
  EXPECT_NEAR(c_on, 2.0, 0.04);
  EXPECT_EQ(c_off, 1.0);
  EXPECT_LT(with, 10e-6);            // as with the right EA (a few encoder counts)
  EXPECT_GT(without, 3.0 * with);
}

// ---- Faults ------------------------------------------------------------------------------

// Converges on a smooth path with c_true = 2 for 1 s, then runs `samples` more with `corrupt`
// applied to the readings; returns the estimator for inspection.
struct FaultRun {
  double scale_before = 0.0, scale_min = 1e9, scale_max = -1e9;
  std::vector<double> scale;   // per sample from the fault on
  int degraded_right = 0, degraded_wrong = 0, lost = 0;
  double max_err_m = 0.0;
};

template <class Corrupt>
FaultRun runWithFault(const config::LcdrConfig& c, double c_true, int bad, Corrupt corrupt) {
  FaultRun out;
  Estimator est(c);
  ElasticEncoders enc(c, c.robot.cable_axial_stiffness_n / c_true, 0.0, 7 + bad);
  Eigen::VectorXd phase(6);
  for (int w = 0; w < 6; ++w) phase[w] = 1.1 * w;
  const auto circle = trajectory::paperCircle();
  for (int i = 0; i <= 5000; ++i) {
    const double t = i * 1e-3;
    const Eigen::Vector3d p = circle.evaluate(t).p_OM;
    const Eigen::VectorXd T = tensionsAt(t, phase, c);
    Eigen::VectorXd L = enc.read(p, T);
    if (i == 1000) out.scale_before = est.compliance().scale();
    if (i >= 1000) corrupt(i, L);
    const Estimate& e = est.update(i * kPeriodUs, L, T);
    if (i < 1000) continue;
    out.scale.push_back(est.compliance().scale());
    out.scale_min = std::min(out.scale_min, est.compliance().scale());
    out.scale_max = std::max(out.scale_max, est.compliance().scale());
    if (e.health == Health::kLost) ++out.lost;
    if (e.health == Health::kDegraded) (e.excluded_winch == bad ? out.degraded_right : out.degraded_wrong)++;
    out.max_err_m = std::max(out.max_err_m, (e.p_OM - p).norm());
  }
  return out;
}

TEST(Compliance, StuckEncoderDoesNotMoveTheScaleAndIsStillIsolated) {
  // The paper's circle with a winch stuck from t = 1 s: its error grows slowly through the
  // range where the fault isolation cannot see it yet. The scale must follow the same course
  // as in the healthy run (the random walk lets it wander by a few 1e-3 there too), and the
  // stuck winch must be excluded once its error is large.
  const auto c = stretchConfig(0.0);
  double worst = 0.0;
  for (double c_true : {0.5, 2.0}) {
    const FaultRun healthy = runWithFault(c, c_true, 0, [](int, Eigen::VectorXd&) {});
    for (int stuck = 0; stuck < 6; ++stuck) {
      double frozen = 0.0;
      const FaultRun r = runWithFault(c, c_true, stuck, [&](int i, Eigen::VectorXd& L) {
        if (i == 1000) frozen = L[stuck];
        L[stuck] = frozen;
      });
      EXPECT_NEAR(r.scale_before, c_true, 0.01 * c_true) << "winch " << stuck;
      ASSERT_EQ(r.scale.size(), healthy.scale.size());
      double drift = 0.0;
      for (std::size_t i = 0; i < r.scale.size(); ++i) drift = std::max(drift, std::abs(r.scale[i] - healthy.scale[i]));
      worst = std::max(worst, drift);
      // 1 % of the scale, as the convergence above: 2 um of length at 0.2 mm of stretch. What
      // the gate lets through before the stuck error is large enough to be refused.
      EXPECT_LE(drift, 0.01) << "winch " << stuck << ", c_true " << c_true;
      EXPECT_GE(r.scale_min, c.estimator.compliance_scale_min);
      EXPECT_LE(r.scale_max, c.estimator.compliance_scale_max);
      EXPECT_GT(r.degraded_right, 0) << "winch " << stuck << ", c_true " << c_true;
      EXPECT_EQ(r.degraded_wrong, 0) << "winch " << stuck << ", c_true " << c_true;
      EXPECT_EQ(r.lost, 0) << "winch " << stuck << ", c_true " << c_true;
      EXPECT_LE(r.max_err_m, 30e-6) << "winch " << stuck << ", c_true " << c_true;
    }
  }
  std::printf("stuck encoder: largest difference of the scale from the healthy run %.3g\n", worst);
}

TEST(Compliance, JumpingEncoderIsIsolatedWhenTheScaleIsOff) {
  // EA of the robot half the model's (c = 2): a reading that jumps by 0.5 mm or -2 mm is
  // excluded from the first sample on, and the scale stays put.
  const auto c = stretchConfig(0.0);
  for (int bad = 0; bad < 6; ++bad) {
    for (double jump_m : {0.5e-3, -2e-3}) {
      const FaultRun r = runWithFault(c, 2.0, bad, [&](int i, Eigen::VectorXd& L) {
        if (i >= 2000 && i < 3000) L[bad] += jump_m;   // 1 s of a jumped reading
      });
      EXPECT_EQ(r.degraded_right, 1000) << "winch " << bad << ", jump " << jump_m;
      EXPECT_EQ(r.degraded_wrong, 0) << "winch " << bad;
      EXPECT_EQ(r.lost, 0) << "winch " << bad;
      EXPECT_NEAR(r.scale_min, 2.0, 0.02) << "winch " << bad;
      EXPECT_NEAR(r.scale_max, 2.0, 0.02) << "winch " << bad;
    }
  }
}

TEST(Compliance, WithoutIdentificationTheWrongEaReadsAsAFault) {
  // The reference for the two tests above: the same healthy readings (c = 2) with the
  // identification off exceed the fault threshold of the encoder's own sigma.
  auto c = stretchConfig(0.0);
  c.estimator.identify_compliance = false;
  const FaultRun r = runWithFault(c, 2.0, 0, [](int, Eigen::VectorXd&) {});
  EXPECT_GT(r.lost + r.degraded_right + r.degraded_wrong, 100);
}

// ---- The identifier alone ----------------------------------------------------------------

TEST(Compliance, IdentifierRecoversAScaleFromExactLinearResiduals) {
  // r = (c^ - c) P g exactly (the first-order model the filter assumes), random J and g:
  // one sample with a tiny noise level moves c^ onto c.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    ComplianceSettings s;
    s.noise_m = 1e-9;
    ComplianceIdentifier id(6, Eigen::VectorXd::Zero(6), s);
    Eigen::MatrixX3d J(6, 3);
    Eigen::VectorXd g(6), r(6);
    for (int w = 0; w < 6; ++w) {
      J.row(w) = Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized().transpose();
      g[w] = 1e-4 * (1.0 + n01(rng));
    }
    const double c_true = std::exp(0.5 * n01(rng));
    if (c_true < s.scale_min || c_true > s.scale_max) continue;
    // Residuals of the least-squares fit at c^ = 1: (1 - c_true) g minus its best translation.
    const Eigen::VectorXd d = (1.0 - c_true) * g;
    const Eigen::Vector3d x = (J.transpose() * J).ldlt().solve(J.transpose() * d);
    r = d - J * x;
    ASSERT_TRUE(id.update(0.001, r, g, J, Eigen::VectorXd::Ones(6)));
    EXPECT_NEAR(id.scale(), c_true, 1e-6 * c_true) << "trial " << trial;
    EXPECT_LT(id.sigma(), 1e-3);
  }
}

// With the centre of mass the filter has three states for the three redundant directions of six
// winches: one sample of exact, nearly noise-free residuals must give the scale and the offset
// that solve the full system [J, g, G] (p, c, r) = lengths, here solved directly (6 x 6, an
// independent reference), for 200 seeded random geometries and truths.
TEST(Compliance, IdentifierRecoversScaleAndCentreOfMassFromExactLinearResiduals) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    ComplianceSettings s;
    s.noise_m = 1e-10;
    s.com_radius_m = 0.05;
    ComplianceIdentifier id(6, Eigen::VectorXd::Zero(6), s);
    Eigen::MatrixX3d J(6, 3), G(6, 3);
    for (int w = 0; w < 6; ++w) {
      J.row(w) = Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized().transpose();
      G(w, 0) = 1e-4 * (1.0 + n01(rng));            // dz/dc [m]
      G(w, 1) = 4e-3 * n01(rng);                    // dz/dr_x [m/m]
      G(w, 2) = 4e-3 * n01(rng);
    }
    const Eigen::Vector3d truth(std::exp(0.3 * n01(rng)), 0.01 * n01(rng), 0.01 * n01(rng));
    if (truth[0] < s.scale_min || truth[0] > s.scale_max || truth.tail<2>().norm() > s.com_radius_m) continue;
    // Residuals of the least-squares fit at x^ = (1, 0, 0): z(x^) - z(truth) less its best translation.
    const Eigen::VectorXd d = G * (Eigen::Vector3d(1.0, 0.0, 0.0) - truth);
    const Eigen::VectorXd r = d - J * (J.transpose() * J).ldlt().solve(J.transpose() * d);
    // The reference: the square system [J, G] [dp; x^ - x] = r solved as it stands.
    Eigen::MatrixXd full(6, 6);
    full << J, G;
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(full);
    if (!lu.isInvertible() || lu.rcond() < 1e-6) continue;
    const Eigen::VectorXd sol = lu.solve(r);
    const Eigen::Vector3d reference = Eigen::Vector3d(1.0, 0.0, 0.0) - sol.tail<3>();
    ASSERT_TRUE(id.updateWithCom(0.001, r, G, J, Eigen::VectorXd::Ones(6))) << "trial " << trial;
    EXPECT_NEAR(id.scale(), reference[0], 1e-6 * reference[0]) << "trial " << trial;
    EXPECT_NEAR(id.comOffset().x(), reference[1], 1e-7) << "trial " << trial;
    EXPECT_NEAR(id.comOffset().y(), reference[2], 1e-7) << "trial " << trial;
    EXPECT_NEAR(reference[0], truth[0], 1e-9 * truth[0]);   // the reference is the truth here
    ++checked;
  }
  EXPECT_GT(checked, 150);
}

// Three states take all three redundant directions, so a sample's own best change of them
// explains any residual. The gate must test the filter's prediction instead: once converged, a
// 1 mm jump of one winch is refused, and with the offset not identified (one state) the same.
TEST(Compliance, AConvergedFilterWithTheCentreOfMassStillRefusesAJump) {
  Eigen::MatrixX3d J(6, 3), G(6, 3);
  J << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0.6, 0, 0.8, 0, 0.6, -0.8;
  G << 1e-4, 4e-3, -1e-3, 2e-4, -2e-3, 3e-3, 0.5e-4, 1e-3, 2e-3, 3e-4, -3e-3, -1e-3, 1.5e-4, 2e-3, -4e-3,
      0.2e-4, -1e-3, 1e-3;
  for (double radius : {0.01, 0.0}) {
    ComplianceSettings s;
    s.com_radius_m = radius;
    ComplianceIdentifier id(6, Eigen::VectorXd::Constant(6, 2e-6), s);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
    for (int i = 0; i < 1000; ++i) ASSERT_TRUE(id.updateWithCom(0.001, zero, G, J, Eigen::VectorXd::Ones(6)));
    Eigen::VectorXd d = Eigen::VectorXd::Zero(6);
    d[2] = 1e-3;
    const Eigen::VectorXd r = d - J * (J.transpose() * J).ldlt().solve(J.transpose() * d);
    const Eigen::Vector3d before(id.scale(), id.comOffset().x(), id.comOffset().y());
    EXPECT_FALSE(id.updateWithCom(0.001, r, G, J, Eigen::VectorXd::Ones(6))) << "radius " << radius;
    EXPECT_EQ(id.gated(), 1);
    EXPECT_EQ(Eigen::Vector3d(id.scale(), id.comOffset().x(), id.comOffset().y()), before);
    if (radius == 0.0) {
      EXPECT_EQ(id.comOffset(), Eigen::Vector2d::Zero());
    }
  }
}

TEST(Compliance, IdentifierIsBoundedGatedAndMasked) {
  ComplianceSettings s;
  Eigen::MatrixX3d J(6, 3);
  J << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0.6, 0, 0.8, 0, 0.6, -0.8;
  const Eigen::VectorXd g = (Eigen::VectorXd(6) << 1e-4, 2e-4, 0.5e-4, 3e-4, 1.5e-4, 0.2e-4).finished();
  // Bounded: residuals that ask for c = 10 leave it at scale_max, with a prior that allows it ...
  {
    ComplianceSettings wide = s;
    wide.prior_sigma = 10.0;
    ComplianceIdentifier id(6, Eigen::VectorXd::Constant(6, 2e-6), wide);
    const Eigen::VectorXd d = (1.0 - 10.0) * g;
    const Eigen::VectorXd r = d - J * (J.transpose() * J).ldlt().solve(J.transpose() * d);
    for (int i = 0; i < 100; ++i) id.update(0.001, r, g, J, Eigen::VectorXd::Ones(6));
    EXPECT_EQ(id.scale(), wide.scale_max);
  }
  // ... and gated with the default one (c = 1 +- 0.5): 18 sigmas off is not a compliance.
  {
    ComplianceIdentifier id(6, Eigen::VectorXd::Constant(6, 2e-6), s);
    const Eigen::VectorXd d = (1.0 - 10.0) * g;
    const Eigen::VectorXd r = d - J * (J.transpose() * J).ldlt().solve(J.transpose() * d);
    EXPECT_FALSE(id.update(0.001, r, g, J, Eigen::VectorXd::Ones(6)));
    EXPECT_EQ(id.scale(), 1.0);
    EXPECT_EQ(id.gated(), 1);
  }
  // Gated: one winch 1 mm off (a jumped encoder) is not a compliance.
  {
    ComplianceIdentifier id(6, Eigen::VectorXd::Constant(6, 2e-6), s);
    Eigen::VectorXd d = Eigen::VectorXd::Zero(6);
    d[2] = 1e-3;
    const Eigen::VectorXd r = d - J * (J.transpose() * J).ldlt().solve(J.transpose() * d);
    EXPECT_FALSE(id.update(0.001, r, g, J, Eigen::VectorXd::Ones(6)));
    EXPECT_EQ(id.scale(), 1.0);
    EXPECT_EQ(id.gated(), 1);
    // ... and with that winch out of the fit, the same residual of the others says nothing
    // new: the scale moves only by what the remaining five see (here nothing: r is 0 there
    // after their own fit).
    Eigen::VectorXd in = Eigen::VectorXd::Ones(6);
    in[2] = 0.0;
    Eigen::VectorXd r5 = Eigen::VectorXd::Zero(6);
    r5[2] = 5e-3;   // the excluded winch's residual must not enter
    EXPECT_TRUE(id.update(0.001, r5, g, J, in));
    EXPECT_NEAR(id.scale(), 1.0, 1e-12);
  }
  // Four winches: nothing left to test a sample with, no update.
  {
    ComplianceIdentifier id(6, Eigen::VectorXd::Constant(6, 2e-6), s);
    Eigen::VectorXd in = Eigen::VectorXd::Ones(6);
    in[0] = in[1] = 0.0;
    EXPECT_FALSE(id.update(0.001, g, g, J, in));
    EXPECT_EQ(id.scale(), 1.0);
  }
  // Non-finite input: skipped.
  {
    ComplianceIdentifier id(6, Eigen::VectorXd::Constant(6, 2e-6), s);
    Eigen::VectorXd r = g;
    r[1] = std::nan("");
    EXPECT_FALSE(id.update(0.001, r, g, J, Eigen::VectorXd::Ones(6)));
    EXPECT_EQ(id.scale(), 1.0);
    EXPECT_TRUE(std::isfinite(id.variance()));
  }
  // The random walk grows the variance up to the prior's, no further.
  {
    ComplianceIdentifier id(6, Eigen::VectorXd::Constant(6, 2e-6), s);
    EXPECT_FALSE(id.update(1e6, g, Eigen::VectorXd::Zero(6), J, Eigen::VectorXd::Ones(6)));
    EXPECT_DOUBLE_EQ(id.sigma(), s.prior_sigma);
  }
}

TEST(Compliance, IdentifierRejectsUnusableSettings) {
  ComplianceSettings s;
  const Eigen::VectorXd sig = Eigen::VectorXd::Constant(6, 2e-6);
  auto bad = [&](auto change) {
    ComplianceSettings t = s;
    change(t);
    EXPECT_THROW(ComplianceIdentifier(6, sig, t), std::invalid_argument);
  };
  bad([](ComplianceSettings& t) { t.scale_min = 1.2; });
  bad([](ComplianceSettings& t) { t.scale_max = 0.8; });
  bad([](ComplianceSettings& t) { t.scale_min = 0.0; });
  bad([](ComplianceSettings& t) { t.prior_sigma = 0.0; });
  bad([](ComplianceSettings& t) { t.walk_per_sqrt_s = -1.0; });
  bad([](ComplianceSettings& t) { t.noise_m = 0.0; });
  EXPECT_THROW(ComplianceIdentifier(6, Eigen::VectorXd::Constant(5, 2e-6), s), std::invalid_argument);
  EXPECT_NO_THROW(ComplianceIdentifier(6, sig, s));
}

}  // namespace
}  // namespace lcdr::estimation
