// Tests of lcdr::estimation::Estimator against independent references: the true pose
// the lengths were generated from (inverse kinematics, quantised and noisy encoders of
// our own or from PlatformSim), a finite-difference Jacobian for the covariance, and the
// velocity of the trajectory. Random cases use fixed seeds.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "lcdr/config/config.h"
#include "lcdr/control/controller.h"
#include "lcdr/estimation/estimator.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/physics/platform_sim.h"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/trajectory/circle.h"
#include "lcdr/trajectory/piecewise_polynomial.h"
#include "lcdr/testing/workspace.h"

namespace lcdr::estimation {
namespace {

constexpr std::int64_t kPeriodUs = 1000;   // 1 kHz, rates.control_rate_hz
// Noise-free: Ceres stops at a step below 1e-10 * |p| (~5e-11 m); lengths ~1 m, so
// rounding is ~1e-15 m.
constexpr double kExactTolM = 1e-9;

config::LcdrConfig defaultConfig() { return config::loadConfig(LCDR_DEFAULT_CONFIG); }

using lcdr::testing::randomWorkspacePoint;

// Our own encoder: whole counts of (length + Gaussian noise in counts).
class Encoders {
 public:
  Encoders(const config::LcdrConfig& c, double noise_counts, std::uint64_t seed)
      : model_(c.robot), noise_counts_(noise_counts), rng_(seed) {
    for (const auto& w : c.robot.winches) counts_per_m_.push_back(w.encoder_counts_per_rev / (2.0 * M_PI * w.drum_radius_m));
  }
  Eigen::VectorXd read(const Eigen::Vector3d& p_OM) {
    Eigen::VectorXd L;
    model_.winchLengths(p_OM, L);
    for (int w = 0; w < L.size(); ++w) {
      double counts = L[w] * counts_per_m_[static_cast<std::size_t>(w)];
      if (noise_counts_ > 0.0) counts += noise_counts_ * normal_(rng_);
      L[w] = std::round(counts) / counts_per_m_[static_cast<std::size_t>(w)];
    }
    return L;
  }
  double countM(int w) const { return 1.0 / counts_per_m_[static_cast<std::size_t>(w)]; }

 private:
  model::RobotModel model_;
  double noise_counts_;
  std::vector<double> counts_per_m_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

bool allFinite(const Estimate& e) {
  return e.p_OM.allFinite() && e.v_OM.allFinite() && e.cov_p_OM.allFinite() && e.cov_v_OM.allFinite() &&
         e.residual_m.allFinite() && e.length_m.allFinite() && std::isfinite(e.solve_time_us);
}

const Eigen::VectorXd& zeros6() {
  static const Eigen::VectorXd z = Eigen::VectorXd::Zero(6);
  return z;
}

// ---- Exactness --------------------------------------------------------------------------

TEST(Estimator, NoiseFreeLengthsGiveTheExactPoseAtStartUp) {
  const auto c = defaultConfig();
  const model::RobotModel model(c.robot);
  Estimator est(c);
  std::mt19937_64 rng(20240611);
  Eigen::VectorXd L;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p = randomWorkspacePoint(c, rng);
    model.winchLengths(p, L);
    est.reset();   // every point from the closed form + Ceres
    const Estimate& e = est.update(0, L, zeros6());
    ASSERT_EQ(e.health, Health::kOk) << "at " << p.transpose();
    ASSERT_LE((e.p_OM - p).norm(), kExactTolM) << "at " << p.transpose();
    EXPECT_EQ(e.excluded_winch, -1);
    EXPECT_LE(e.residual_m.cwiseAbs().maxCoeff(), kExactTolM);
  }
}

TEST(Estimator, NoiseFreeLengthsGiveTheExactPoseWhileTracking) {
  // A random walk (steps up to 1 mm per sample, 1 m/s at 1 kHz): every sample after
  // the first starts from the filter's prediction.
  const auto c = defaultConfig();
  const model::RobotModel model(c.robot);
  Estimator est(c);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> step(-0.5e-3, 0.5e-3);
  Eigen::Vector3d p(0.0, 0.0, -0.4);
  Eigen::VectorXd L;
  for (int i = 0; i < 3000; ++i) {
    for (int d = 0; d < 3; ++d) p[d] = std::clamp(p[d] + step(rng), c.limits.workspace_min_m[d], c.limits.workspace_max_m[d]);
    model.winchLengths(p, L);
    const Estimate& e = est.update(i * kPeriodUs, L, zeros6());
    ASSERT_EQ(e.health, Health::kOk) << "sample " << i;
    ASSERT_LE((e.p_OM - p).norm(), kExactTolM) << "sample " << i;
  }
}

// A surveyed geometry (docs/model.md §15: each pair's second anchor 2 mm off): the fit on
// the general pair model, from the closed form and while tracking.
config::LcdrConfig surveyedConfig() {
  config::LcdrConfig c = defaultConfig();
  c.robot.cables[1].p_OA += Eigen::Vector3d(0.002, 0.0, 0.0);
  c.robot.cables[3].p_OA += Eigen::Vector3d(0.0, -0.002, 0.0);
  c.robot.cables[5].p_OA += Eigen::Vector3d(-0.0014142135623731, 0.0014142135623731, 0.0);
  return c;
}

TEST(Estimator, NoiseFreeLengthsOfASurveyedGeometryGiveTheExactPose) {
  const auto c = surveyedConfig();
  const model::RobotModel model(c.robot);
  ASSERT_FALSE(model.isParallelogram());
  Estimator est(c);
  std::mt19937_64 rng(20261217);
  Eigen::VectorXd L;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p = randomWorkspacePoint(c, rng);
    model.winchLengths(p, L);
    est.reset();
    const Estimate& e = est.update(0, L, zeros6());
    ASSERT_EQ(e.health, Health::kOk) << "at " << p.transpose();
    ASSERT_LE((e.p_OM - p).norm(), kExactTolM) << "at " << p.transpose();
    EXPECT_LE(e.residual_m.cwiseAbs().maxCoeff(), kExactTolM);
  }
  // While tracking: a random walk, each sample from the filter's prediction.
  std::uniform_real_distribution<double> step(-0.5e-3, 0.5e-3);
  Eigen::Vector3d p(0.0, 0.0, -0.4);
  est.reset();
  for (int i = 0; i < 1000; ++i) {
    for (int d = 0; d < 3; ++d) p[d] = std::clamp(p[d] + step(rng), c.limits.workspace_min_m[d], c.limits.workspace_max_m[d]);
    model.winchLengths(p, L);
    const Estimate& e = est.update(i * kPeriodUs, L, zeros6());
    ASSERT_EQ(e.health, Health::kOk) << "sample " << i;
    ASSERT_LE((e.p_OM - p).norm(), kExactTolM) << "sample " << i;
  }
  // The drawn (parallelogram) model misreads the same lengths by far more.
  Estimator drawn(defaultConfig());
  model.winchLengths(Eigen::Vector3d(-0.2, 0.1, -0.3), L);
  const Estimate& e = drawn.update(0, L, zeros6());
  EXPECT_GT((e.p_OM - Eigen::Vector3d(-0.2, 0.1, -0.3)).norm() + e.residual_m.cwiseAbs().maxCoeff(), 1e-5);
}

TEST(Estimator, RandomJumpsAreReacquiredExactly) {
  // Not physical (1 kHz samples of a robot do not jump), but the re-acquisition path
  // (closed form after a fit from the prediction fails) must find the pose.
  const auto c = defaultConfig();
  const model::RobotModel model(c.robot);
  Estimator est(c);
  std::mt19937_64 rng(11);
  Eigen::VectorXd L;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d p = randomWorkspacePoint(c, rng);
    model.winchLengths(p, L);
    const Estimate& e = est.update(i * kPeriodUs, L, zeros6());
    ASSERT_EQ(e.health, Health::kOk) << "sample " << i;
    ASSERT_LE((e.p_OM - p).norm(), kExactTolM) << "sample " << i;
  }
}

// ---- Noise and covariance --------------------------------------------------------------

struct Consistency {
  int samples = 0;
  int within_3_sigma = 0;   // axis errors within 3 sqrt(Sigma_ii), of 3 per sample
  double mean_nees = 0.0;   // mean of e^T Sigma^-1 e (3 for a consistent covariance)
  int not_ok = 0;
};

template <class Reader>
Consistency checkConsistency(const config::LcdrConfig& c, int count, std::uint64_t seed, Reader read) {
  Estimator est(c);
  std::mt19937_64 rng(seed);
  Consistency r;
  double nees_sum = 0.0;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d p = randomWorkspacePoint(c, rng);
    Eigen::VectorXd L, T;
    if (!read(p, L, T)) continue;
    est.reset();
    const Estimate& e = est.update(0, L, T);
    ++r.samples;
    if (e.health != Health::kOk) {
      ++r.not_ok;
      continue;
    }
    const Eigen::Vector3d err = e.p_OM - p;
    for (int d = 0; d < 3; ++d) r.within_3_sigma += std::abs(err[d]) <= 3.0 * std::sqrt(e.cov_p_OM(d, d)) ? 1 : 0;
    nees_sum += err.dot(e.cov_p_OM.ldlt().solve(err));
  }
  r.mean_nees = nees_sum / std::max(1, r.samples - r.not_ok);
  return r;
}

void expectConsistent(const Consistency& r) {
  ASSERT_GT(r.samples, 0);
  EXPECT_EQ(r.not_ok, 0);
  // >= 99 % of the axis errors within 3 sigma (Gaussian: 99.73 %).
  EXPECT_GE(r.within_3_sigma, 0.99 * 3 * r.samples) << r.within_3_sigma << " of " << 3 * r.samples;
  // Calibrated, not just large: E[NEES] = 3 for 3 dof (measured 3.02-3.12 here); a
  // covariance 2x too large or too small in variance would give 1.5 or 6.
  EXPECT_GT(r.mean_nees, 1.5);
  EXPECT_LT(r.mean_nees, 4.5);
}

TEST(Estimator, QuantisedLengthsAreWithinTheirCovariance) {
  auto c = defaultConfig();
  c.estimator.encoder_sigma_counts = 1.0 / std::sqrt(12.0);   // quantisation alone
  Encoders enc(c, 0.0, 1);
  const Consistency r = checkConsistency(c, 3000, 2, [&](const Eigen::Vector3d& p, Eigen::VectorXd& L, Eigen::VectorXd& T) {
    L = enc.read(p);
    T = zeros6();
    return true;
  });
  expectConsistent(r);
}

TEST(Estimator, QuantisedNoisyLengthsAreWithinTheirCovariance) {
  auto c = defaultConfig();
  const double noise_counts = 0.8;
  c.estimator.encoder_sigma_counts = std::sqrt(1.0 / 12.0 + noise_counts * noise_counts);
  Encoders enc(c, noise_counts, 3);
  const Consistency r = checkConsistency(c, 3000, 4, [&](const Eigen::Vector3d& p, Eigen::VectorXd& L, Eigen::VectorXd& T) {
    L = enc.read(p);
    T = zeros6();
    return true;
  });
  expectConsistent(r);
}

TEST(Estimator, PlatformSimReadingsAreWithinTheirCovariance) {
  // The simulator's own sensor model (ideal cables: the encoders read the geometric
  // length; quantised, with Gaussian noise) at rest at random feasible points.
  auto c = defaultConfig();
  c.sim.quantize_encoders = true;
  c.sim.encoder_noise_counts = 0.5;
  c.sim.tension_noise_n = 0.0;
  c.estimator.encoder_sigma_counts = std::sqrt(1.0 / 12.0 + 0.25);
  c.estimator.compensate_stretch = false;   // ideal cables do not stretch
  physics::PlatformSim sim(c, config::CableModel::kIdeal);
  const Consistency r = checkConsistency(c, 4000, 5, [&](const Eigen::Vector3d& p, Eigen::VectorXd& L, Eigen::VectorXd& T) {
    try {
      sim.reset(p, physics::InitialTensions::kStatic);
    } catch (const std::invalid_argument&) {
      return false;   // no static tensions there: not a workspace point
    }
    const physics::SensorReading& s = sim.sense();
    L = s.length_m;
    T = s.tension_n;
    return true;
  });
  EXPECT_GT(r.samples, 2000);
  expectConsistent(r);
}

TEST(Estimator, LengthOffsetRemovesTheEncodersZeroError) {
  // A simulated robot whose encoders read 0.4 .. 1.9 mm long: the estimator told the same
  // offsets (robot.winches[*].length_offset_m) finds the pose again, one not told is off.
  auto c = defaultConfig();
  c.sim.quantize_encoders = false;
  c.estimator.compensate_stretch = false;
  c.sim.encoder_zero_offset_m = {0.0004, 0.0019, -0.0011, 0.0007, -0.0015, 0.0012};
  physics::PlatformSim sim(c, config::CableModel::kIdeal);
  const Eigen::Vector3d p(0.05, -0.03, -0.45);
  sim.reset(p, physics::InitialTensions::kStatic);
  const physics::SensorReading& s = sim.sense();
  Estimator blind(c);
  const double blind_error = (blind.update(0, s.length_m, s.tension_n).p_OM - p).norm();
  for (int w = 0; w < 6; ++w) c.robot.winches[static_cast<std::size_t>(w)].length_offset_m = c.sim.encoder_zero_offset_m[static_cast<std::size_t>(w)];
  Estimator told(c);
  const Estimate& e = told.update(0, s.length_m, s.tension_n);
  std::printf("estimate error: %.3g m without the offsets, %.3g m with them\n", blind_error, (e.p_OM - p).norm());
  EXPECT_EQ(e.health, Health::kOk);
  EXPECT_LT((e.p_OM - p).norm(), 1e-9);
  EXPECT_GT(blind_error, 1e-4);
}

TEST(Estimator, CovarianceIsTheGaussNewtonCovarianceOfTheFit) {
  // Independent reference: (J^T W J)^-1 with J by central differences of the IK.
  const auto c = defaultConfig();
  const model::RobotModel model(c.robot);
  Estimator est(c);
  std::mt19937_64 rng(9);
  constexpr double kStepM = 1e-6;   // central differences: error ~ h^2 |L'''| ~ 1e-12
  constexpr double kRelTol = 1e-6;
  Eigen::VectorXd L, Lp, Lm;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d p = randomWorkspacePoint(c, rng);
    model.winchLengths(p, L);
    est.reset();
    const Estimate& e = est.update(0, L, zeros6());
    ASSERT_EQ(e.health, Health::kOk);
    Eigen::MatrixXd J(6, 3);
    for (int d = 0; d < 3; ++d) {
      Eigen::Vector3d dp = Eigen::Vector3d::Zero();
      dp[d] = kStepM;
      model.winchLengths(p + dp, Lp);
      model.winchLengths(p - dp, Lm);
      J.col(d) = (Lp - Lm) / (2.0 * kStepM);
    }
    const Eigen::VectorXd w = est.sigma().array().square().inverse();
    const Eigen::Matrix3d reference = (J.transpose() * w.asDiagonal() * J).inverse();
    EXPECT_LE((e.cov_p_OM - reference).norm(), kRelTol * reference.norm()) << "at " << p.transpose();
  }
}

// ---- Stretch ------------------------------------------------------------------------------

TEST(Estimator, StretchCompensationMakesElasticReadingsAccurate) {
  // Elastic cables (PlatformSim): the encoders read the unstretched pay-out. At rest
  // under the static tensions the platform is where the translational model puts it.
  // The points lie on the z axis: there, by the mirror symmetry of each pair, the two
  // cables of a drum carry equal tensions, as the compensation assumes (see the next
  // test for what happens elsewhere).
  auto c = defaultConfig();
  c.sim.quantize_encoders = true;
  c.sim.encoder_noise_counts = 0.0;
  c.sim.tension_noise_n = 0.0;
  physics::PlatformSim sim(c, config::CableModel::kElastic);
  auto c_off = c;
  c_off.estimator.compensate_stretch = false;
  Estimator on(c), off(c_off);
  double worst_on = 0.0, best_off = std::numeric_limits<double>::infinity();
  for (double z = -0.78; z <= -0.16; z += 0.02) {
    const Eigen::Vector3d p(0.0, 0.0, z);
    sim.reset(p, physics::InitialTensions::kStatic);
    for (int k = 0; k < 20; ++k) sim.step();   // 20 ms on the springs
    const physics::SensorReading& s = sim.sense();
    const Eigen::Vector3d truth = sim.truth().p_OM;
    on.reset();
    off.reset();
    const Estimate& e_on = on.update(0, s.length_m, s.tension_n);
    ASSERT_EQ(e_on.health, Health::kOk) << "at z = " << z;
    const double err_on = (e_on.p_OM - truth).norm();
    // 4 sigma of the fit's largest axis: what quantisation alone leaves.
    EXPECT_LE(err_on, 4.0 * std::sqrt(e_on.cov_p_OM.eigenvalues().real().maxCoeff())) << "at z = " << z;
    worst_on = std::max(worst_on, err_on);
    const Estimate& e_off = off.update(0, s.length_m, s.tension_n);
    best_off = std::min(best_off, e_off.health == Health::kLost ? 1.0 : (e_off.p_OM - truth).norm());
  }
  // Without compensation every cable reads T L / EA (~0.1 mm) short.
  EXPECT_GT(best_off, 5.0 * worst_on) << "worst compensated " << worst_on << " m, best uncompensated " << best_off << " m";
}

TEST(Estimator, StretchCompensationUsesTheMeanTensionOfEachDrum) {
  // Off the symmetry axis the simulator's pair cables carry unequal tensions (fixed at
  // reset by the free lengths); a drum's encoder reads its pay-out, the mean free length
  // of its cables. The compensated length z_w = l_w (1 + T_w / (n_w EA)) then equals the
  // geometric one up to L var(T) / EA^2 (< 1 nm), i.e. to one encoder count, which is
  // checked here per winch over random static poses.
  auto c = defaultConfig();
  c.sim.quantize_encoders = true;
  c.sim.encoder_noise_counts = 0.0;
  c.sim.tension_noise_n = 0.0;
  // The simulator's reset gives each cable its own free length (so that the static
  // tensions hold without a tilt); the tilt correction assumes one free length per drum.
  c.estimator.compensate_tilt = false;
  physics::PlatformSim sim(c, config::CableModel::kElastic);
  Estimator est(c);
  const double ea = c.robot.cable_axial_stiffness_n;
  const double count_m = 2.0 * M_PI * c.robot.winches[0].drum_radius_m / c.robot.winches[0].encoder_counts_per_rev;
  std::mt19937_64 rng(13);
  int tried = 0;
  Eigen::VectorXd L_true;
  while (tried < 100) {
    const Eigen::Vector3d p = randomWorkspacePoint(c, rng);
    try {
      sim.reset(p, physics::InitialTensions::kStatic);
    } catch (const std::invalid_argument&) {
      continue;
    }
    ++tried;
    const physics::SensorReading& s = sim.sense();
    const Eigen::VectorXd& t = sim.truth().cable_tension_n;
    est.reset();
    const Estimate& e = est.update(0, s.length_m, s.tension_n);
    est.model().winchLengths(p, L_true);
    for (int w = 0; w < est.model().numWinches(); ++w) {
      const auto& cables = est.model().winchCables()[static_cast<std::size_t>(w)];
      double t_mean = 0.0, t_var = 0.0;
      for (int k : cables) t_mean += t[k];
      t_mean /= static_cast<double>(cables.size());
      for (int k : cables) t_var += (t[k] - t_mean) * (t[k] - t_mean) / static_cast<double>(cables.size());
      const double second_order = L_true[w] * t_var / (ea * ea);
      EXPECT_NEAR(e.length_m[w] - L_true[w], 0.0, count_m + second_order + 1e-8)
          << "winch " << w << " at " << p.transpose();
    }
  }
}

// The elastic circle with the loop closed on the true pose, so that the motion is the same
// whatever the estimator does. `each` sees every estimate (winches in `bad_winches` marked
// invalid) beside the simulator's truth; it returns false to stop.
// The simulated robot is `robot` (the model's config when absent).
void elasticCircleOnTruth(config::LcdrConfig c, bool compensate_tilt, std::uint32_t bad_winches,
                          const std::function<bool(const Estimate&, const physics::PlatformSim&)>& each,
                          const config::LcdrConfig* robot = nullptr) {
  c.estimator.compensate_stretch = true;
  c.estimator.compensate_tilt = compensate_tilt;
  c.estimator.model_sigma_m = c.estimator.elastic_model_sigma_m;
  physics::PlatformSim sim(robot != nullptr ? *robot : c, config::CableModel::kElastic);
  sim.reset(Eigen::Vector3d(0, 0, -0.4), physics::InitialTensions::kStatic);
  control::Controller controller(c);
  Estimator est(c);
  const auto circle = trajectory::paperCircle();
  controller.setTrajectory(
      trajectory::PiecewisePolynomial::hermiteFit([&](double t) { return circle.evaluate(t); }, 5.0, 0.01), 0, 1);
  for (int k = 0; k <= 5000; ++k) {
    const physics::SensorReading& s = sim.sense();
    if (!each(est.update(k * 1000, s.length_m, s.tension_n, bad_winches), sim)) return;
    control::Estimate ce;
    ce.sensor_utime = k * 1000;
    ce.p_OM = sim.truth().p_OM;
    ce.v_OM = sim.truth().v_OM;
    const control::Output& out = controller.step(ce);
    physics::ActuatorCommand cmd{out.cable_tension_n, out.winch_tension_n, out.winch_speed_ff_mps,
                                 out.winch_accel_ff_mps2};
    sim.setCommand(cmd);
    sim.step();
  }
}

// The RMS estimation error of the elastic circle, and the worst error of the predicted tilt
// (about x and y) against the simulator's. The tilt is compared from 0.1 s on: the simulator
// starts at the bare static hold and the controller's first command adds the pair margins
// (tension::CableBounds), a step the pairs ring out from in a few tens of ms, while the
// prediction is quasi-static.
double tiltCircle(const config::LcdrConfig& c, bool compensate_tilt, double* max_tilt_error) {
  constexpr double kSettledS = 0.1;
  double sum_sq = 0.0, worst_tilt = 0.0;
  int n = 0;
  elasticCircleOnTruth(c, compensate_tilt, 0u, [&](const Estimate& e, const physics::PlatformSim& sim) {
    sum_sq += (e.p_OM - sim.truth().p_OM).squaredNorm();
    ++n;
    const Eigen::AngleAxisd aa(sim.truth().q_OM);
    if (compensate_tilt && sim.truth().time_s >= kSettledS) {
      worst_tilt = std::max(worst_tilt, (e.tilt_rad - aa.angle() * aa.axis()).head<2>().norm());
    }
    return true;
  });
  if (max_tilt_error != nullptr) *max_tilt_error = worst_tilt;
  return std::sqrt(sum_sq / n);
}

// With elastic cables on shared drums the platform tilts by a few mrad along the circle
// (the pairs can take the unequal tensions of Eq. 22 only through a tilt). The tilt
// predicted from the measured winch tensions must remove most of the length error this
// causes in the translation-only model.
TEST(Estimator, TiltCorrectionRemovesTheElasticPlatformsTiltError) {
  double tilt_error = 0.0;
  const double with = tiltCircle(defaultConfig(), true, &tilt_error);
  const double without = tiltCircle(defaultConfig(), false, nullptr);
  std::printf("elastic circle, RMS estimation error: %.3g m with the tilt correction, %.3g m without; "
              "worst tilt prediction error %.3g rad\n", with, without, tilt_error);
  EXPECT_LT(with, 10e-6);            // a few encoder counts
  EXPECT_GT(without, 3.0 * with);    // the correction is what makes the difference
  EXPECT_LT(tilt_error, 2e-4);       // predicted tilt vs the simulator's (about x and y)
}

// A centre of mass off M (robot.p_MG, r_g of Eq. 16) adds the gravity moment r_g x m g that
// the pairs' tension splits, and so the tilt, must balance. Model and simulator both know it
// here: the prediction must hold as without it.
TEST(Estimator, TiltCorrectionBalancesTheConfiguredCentreOfMassOffset) {
  auto c = defaultConfig();
  c.robot.p_MG = Eigen::Vector3d(0.01, 0.0, 0.0);
  double tilt_error = 0.0;
  const double with = tiltCircle(c, true, &tilt_error);
  std::printf("elastic circle, CoM 10 mm along x: RMS estimation error %.3g m; worst tilt prediction error %.3g rad\n",
              with, tilt_error);
  EXPECT_LT(with, 10e-6);
  EXPECT_LT(tilt_error, 2e-4);
}

// A centre of mass the model does not know (a payload off centre): the tilt correction then
// balances the wrong gravity moment, about 40 um of length error per winch at 10 mm. The
// identification (docs/model.md §10, "Centre of mass") must find the offset from the length
// redundancy and remove that error; with it off, the same robot is estimated worse. What it
// finds is the offset the quasi-static tilt needs, ~0.8 of the simulator's (docs/model.md §10):
// the test allows 0.35 of the offset. With no offset it must find none and cost nothing.
TEST(Estimator, IdentifiesACentreOfMassTheModelDoesNotKnow) {
  const auto model = defaultConfig();
  ASSERT_GT(model.robot.com_uncertainty_m, 0.0);
  for (const Eigen::Vector2d& offset : {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(0.01, 0.0), Eigen::Vector2d(-0.004, 0.007)}) {
    auto robot = model;
    robot.robot.p_MG = Eigen::Vector3d(offset.x(), offset.y(), 0.0);
    double rms[2] = {0.0, 0.0};
    Eigen::Vector2d identified = Eigen::Vector2d::Zero();
    for (int identify = 0; identify < 2; ++identify) {
      auto c = model;
      c.estimator.identify_com_offset = identify == 1;
      double sum_sq = 0.0;
      int n = 0;
      elasticCircleOnTruth(c, true, 0u, [&](const Estimate& e, const physics::PlatformSim& sim) {
        if (sim.truth().time_s >= 1.0) {   // after the identification's start-up
          sum_sq += (e.p_OM - sim.truth().p_OM).squaredNorm();
          ++n;
        }
        if (identify == 0) {
          EXPECT_EQ(e.com_offset_m, Eigen::Vector2d::Zero());
        }
        identified = e.com_offset_m;
        return true;
      }, &robot);
      rms[identify] = std::sqrt(sum_sq / n);
    }
    std::printf("elastic circle, CoM (%.1f, %.1f) mm unknown to the model: identified (%.2f, %.2f) mm; RMS "
                "estimation error %.3g m with the identification, %.3g m without\n",
                1e3 * offset.x(), 1e3 * offset.y(), 1e3 * identified.x(), 1e3 * identified.y(), rms[1], rms[0]);
    EXPECT_LT(rms[1], 10e-6);
    if (offset.isZero()) {
      EXPECT_LT(identified.norm(), 0.2e-3);
      EXPECT_LT(rms[1], 1.05 * rms[0]);
    } else {
      EXPECT_LT((identified - offset).norm(), 0.35 * offset.norm());
      EXPECT_GT(rms[0], 1.4 * rms[1]);
    }
  }
}

// Cables half as stiff (model and simulator alike): twice the tilt, up to ~9 mrad on the circle,
// where the tilted platform's moment arms (the cables' geometric stiffness) are no longer
// negligible against the stretch. The prediction on the tilted geometry (TiltCorrection's
// refinement steps) must hold the tilt as on the stiffer cables.
TEST(Estimator, TiltCorrectionHoldsOnSoftCables) {
  auto c = defaultConfig();
  c.robot.cable_axial_stiffness_n *= 0.5;
  double tilt_error = 0.0;
  const double with = tiltCircle(c, true, &tilt_error);
  std::printf("elastic circle, EA x 0.5: RMS estimation error %.3g m; worst tilt prediction error %.3g rad\n", with,
              tilt_error);
  EXPECT_LT(with, 10e-6);
  EXPECT_LT(tilt_error, 1.5e-4);
}

// ---- Faults -------------------------------------------------------------------------------

// A winch left out for its encoder (flagged, as the estimator node passes FAULT_ENCODER) keeps
// the tilt correction for the other five: the tilt comes from the tensions, which its drive still
// measures. Without it the five-winch estimate misses the tilt's length change (the six-winch
// figure without the correction above), and on the elastic circle with the loop closed on the
// estimate it was 0.6 mm off. Here the loop is closed on the true pose, as above.
TEST(Estimator, AWinchLeftOutForItsEncoderKeepsTheTiltCorrectionForTheOthers) {
  for (int left_out : {1, 4}) {   // an upper (closed-form) and a lower winch
    double sum_sq = 0.0, worst = 0.0;
    int n = 0, degraded = 0, k = 0;
    elasticCircleOnTruth(defaultConfig(), true, 1u << left_out, [&](const Estimate& e, const physics::PlatformSim& sim) {
      const double err = (e.p_OM - sim.truth().p_OM).norm();
      sum_sq += err * err;
      worst = std::max(worst, err);
      ++n;
      if (e.health == Health::kDegraded && e.excluded_winch == left_out) ++degraded;
      EXPECT_GT(e.tilt_rad.norm(), 0.0) << "no tilt correction at step " << k++;
      return e.tilt_rad.norm() != 0.0;
    });
    const double rms = std::sqrt(sum_sq / n);
    std::printf("elastic circle, winch %d left out: RMS estimation error %.3g m, worst %.3g m\n", left_out + 1, rms, worst);
    EXPECT_EQ(degraded, n);
    EXPECT_LT(rms, 20e-6) << "winch " << left_out + 1;
    EXPECT_LT(worst, 100e-6) << "winch " << left_out + 1;
  }
}

TEST(Estimator, StuckEncoderIsIsolatedAndTheEstimateStaysAccurate) {
  const auto c = defaultConfig();
  const auto circle = trajectory::paperCircle();
  const double threshold_m = c.estimator.fault_threshold_sigma;   // in sigmas, times sigma below
  // Before the fault is detected the robust loss bounds its pull; after, five winches
  // fit. Quantisation alone gives ~7 um (the bench's healthy maximum).
  constexpr double kMaxErrorM = 25e-6;
  for (int stuck = 0; stuck < 6; ++stuck) {
    Estimator est(c);
    Encoders enc(c, 0.0, 1);
    const double sigma = est.sigma()[stuck];
    double frozen = 0.0, max_err = 0.0;
    int degraded_right = 0, degraded_wrong = 0, lost = 0, missed = 0;
    const Eigen::VectorXd& T = zeros6();
    for (int i = 0; i <= 5000; ++i) {
      const Eigen::Vector3d p = circle.evaluate(i * 1e-3).p_OM;
      Eigen::VectorXd L = enc.read(p);
      Eigen::VectorXd L_true;
      est.model().winchLengths(p, L_true);
      if (i == 1000) frozen = L[stuck];   // stuck from t = 1 s
      if (i >= 1000) L[stuck] = frozen;
      const Estimate& e = est.update(i * kPeriodUs, L, T);
      max_err = std::max(max_err, (e.p_OM - p).norm());
      if (e.health == Health::kLost) ++lost;
      if (e.health == Health::kDegraded) (e.excluded_winch == stuck ? degraded_right : degraded_wrong)++;
      // A stuck reading off by clearly more than the threshold must be excluded.
      const double fault_sigmas = std::abs(L[stuck] - L_true[stuck]) / sigma;
      if (fault_sigmas > threshold_m + 5.0 && e.health != Health::kDegraded) ++missed;
    }
    EXPECT_GT(degraded_right, 0) << "winch " << stuck;
    EXPECT_EQ(degraded_wrong, 0) << "winch " << stuck;
    EXPECT_EQ(lost, 0) << "winch " << stuck;
    EXPECT_EQ(missed, 0) << "winch " << stuck;
    EXPECT_LE(max_err, kMaxErrorM) << "winch " << stuck;
  }
}

TEST(Estimator, JumpingEncoderIsIsolatedAtOnce) {
  const auto c = defaultConfig();
  const model::RobotModel model(c.robot);
  std::mt19937_64 rng(17);
  Encoders enc(c, 0.0, 2);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d p = randomWorkspacePoint(c, rng);
    for (int bad = 0; bad < 6; ++bad) {
      for (double jump_m : {0.5e-3, -2e-3}) {
        Estimator est(c);
        est.update(0, enc.read(p), zeros6());
        Eigen::VectorXd L = enc.read(p);
        L[bad] += jump_m;
        const Estimate& e = est.update(kPeriodUs, L, zeros6());
        ASSERT_EQ(e.health, Health::kDegraded) << "winch " << bad << " at " << p.transpose();
        EXPECT_EQ(e.excluded_winch, bad);
        EXPECT_LE((e.p_OM - p).norm(), 20e-6);
        EXPECT_NEAR(e.residual_m[bad], jump_m, 20e-6);   // reported for the excluded winch too
      }
    }
  }
}

TEST(Estimator, FaultyEncoderAtStartUpIsIsolated) {
  // The closed form uses the three upper winches; one of them wrong gives a wrong guess.
  const auto c = defaultConfig();
  std::mt19937_64 rng(19);
  Encoders enc(c, 0.0, 3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d p = randomWorkspacePoint(c, rng);
    for (int bad = 0; bad < 6; ++bad) {
      Estimator est(c);
      Eigen::VectorXd L = enc.read(p);
      L[bad] += 1e-3;
      const Estimate& e = est.update(0, L, zeros6());
      ASSERT_EQ(e.health, Health::kDegraded) << "winch " << bad << " at " << p.transpose();
      EXPECT_EQ(e.excluded_winch, bad);
      EXPECT_LE((e.p_OM - p).norm(), 20e-6);
    }
  }
}

// Two jumps of +0.6 and -1.1 mm on winches a and b after a good fix at p_OM.
Health twoFaults(const config::LcdrConfig& c, Encoders& enc, const Eigen::Vector3d& p, int a, int b,
                 bool check_lost_behaviour) {
  Estimator est(c);
  const Estimate& good = est.update(0, enc.read(p), zeros6());
  EXPECT_EQ(good.health, Health::kOk);
  const Eigen::Vector3d p_good = good.p_OM;
  const double var_good = good.cov_p_OM.trace();
  Eigen::VectorXd L = enc.read(p);
  L[a] += 0.6e-3;
  L[b] -= 1.1e-3;
  const Health first = est.update(kPeriodUs, L, zeros6()).health;
  if (!check_lost_behaviour || first != Health::kLost) return first;
  for (int k = 2; k <= 4; ++k) {
    const Estimate& e = est.update(k * kPeriodUs, L, zeros6());
    EXPECT_EQ(e.health, Health::kLost);
    EXPECT_EQ(e.excluded_winch, -1);
    EXPECT_EQ(e.p_OM, p_good);   // the last good estimate, not updated
    EXPECT_TRUE(allFinite(e));
    EXPECT_GT(e.cov_p_OM.trace(), var_good);   // the filter predicted: it grew
  }
  // Healthy lengths again: back to OK, without a restart.
  const Estimate& back = est.update(10 * kPeriodUs, enc.read(p), zeros6());
  EXPECT_EQ(back.health, Health::kOk);
  EXPECT_LE((back.p_OM - p).norm(), 20e-6);
  return first;
}

TEST(Estimator, TwoFaultyEncodersGiveLostAndTheFilterOnlyPredicts) {
  const auto c = defaultConfig();
  Encoders enc(c, 0.0, 4);
  // At the paper's start point and circle centre: every pair.
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.0, 0.0, -0.4), Eigen::Vector3d(-0.1, 0.0, -0.4)}) {
    for (int a = 0; a < 6; ++a) {
      for (int b = a + 1; b < 6; ++b) {
        EXPECT_EQ(twoFaults(c, enc, p, a, b, true), Health::kLost) << "winches " << a << ", " << b << " at " << p.transpose();
      }
    }
  }
}

TEST(Estimator, TwoFaultyEncodersAreRarelyMistakenForOne) {
  // Observability limit: with 6 lengths for 3 unknowns, two faults can look like one
  // fault plus a displacement, within the fault threshold (1.2 % of these draws, mostly
  // an upper and a lower winch of one vertex near the workspace edge). They must never
  // pass as OK, and must be LOST in the vast majority of cases.
  const auto c = defaultConfig();
  Encoders enc(c, 0.0, 5);
  std::mt19937_64 rng(23);
  int lost = 0, ok = 0, total = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d p = randomWorkspacePoint(c, rng);
    for (int a = 0; a < 6; ++a) {
      for (int b = a + 1; b < 6; ++b) {
        const Health h = twoFaults(c, enc, p, a, b, false);
        ++total;
        if (h == Health::kLost) ++lost;
        if (h == Health::kOk) ++ok;
      }
    }
  }
  EXPECT_EQ(ok, 0);
  EXPECT_GE(lost, 0.97 * total) << lost << " of " << total;
}

TEST(Estimator, ReadingsMarkedInvalidAreExcluded) {
  const auto c = defaultConfig();
  Encoders enc(c, 0.0, 5);
  const Eigen::Vector3d p(0.05, -0.02, -0.45);
  Estimator est(c);
  const Estimate& e1 = est.update(0, enc.read(p), zeros6(), 1u << 2);
  EXPECT_EQ(e1.health, Health::kDegraded);
  EXPECT_EQ(e1.excluded_winch, 2);
  EXPECT_LE((e1.p_OM - p).norm(), 20e-6);
  EXPECT_EQ(e1.residual_m[2], 0.0);
  Eigen::VectorXd L = enc.read(p);
  L[4] = std::numeric_limits<double>::quiet_NaN();
  const Estimate& e2 = est.update(kPeriodUs, L, zeros6());
  EXPECT_EQ(e2.health, Health::kDegraded);
  EXPECT_EQ(e2.excluded_winch, 4);
  EXPECT_TRUE(allFinite(e2));
  const Estimate& e3 = est.update(2 * kPeriodUs, L, zeros6(), 1u << 1);   // two unusable
  EXPECT_EQ(e3.health, Health::kLost);
  EXPECT_TRUE(allFinite(e3));
}

TEST(Estimator, NeverReturnsANonFiniteEstimate) {
  const auto c = defaultConfig();
  Encoders enc(c, 0.0, 6);
  Estimator est(c);
  std::mt19937_64 rng(29);
  std::uniform_int_distribution<int> pick(0, 9);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::int64_t utime = 0;
  int lost = 0;
  for (int i = 0; i < 3000; ++i) {
    Eigen::VectorXd L = enc.read(Eigen::Vector3d(0.1 * unit(rng) - 0.05, 0.0, -0.4));
    Eigen::VectorXd T = Eigen::VectorXd::Constant(6, 40.0);
    for (int w = 0; w < 6; ++w) {
      switch (pick(rng)) {
        case 0: L[w] = nan; break;
        case 1: L[w] = (unit(rng) < 0.5 ? inf : -inf); break;
        case 2: L[w] = -L[w]; break;
        case 3: L[w] = 0.0; break;
        case 4: L[w] *= 1e6; break;
        case 5: T[w] = (unit(rng) < 0.5 ? nan : -5.0); break;
        case 6: T[w] = 1e300; break;
        default: break;
      }
    }
    utime += (pick(rng) == 0) ? -5000 : kPeriodUs;   // sometimes back in time
    const Estimate& e = (pick(rng) == 0) ? est.update(utime, L.head(5), T.head(5)) : est.update(utime, L, T);
    ASSERT_TRUE(allFinite(e)) << "sample " << i;
    ASSERT_GE(static_cast<int>(e.health), 0);
    ASSERT_LE(static_cast<int>(e.health), 2);
    if (e.health == Health::kLost) ++lost;
  }
  EXPECT_GT(lost, 0);   // the garbage did reach the LOST path
}

// ---- Velocity -------------------------------------------------------------------------------

struct VelocityErrors {
  double rms_filter = 0.0;   // |v - v_true|, RMS [m/s]
  double rms_diff = 0.0;     // raw differencing of the estimates, RMS [m/s]
  double mean_along = 0.0;   // mean of (v - v_true) . v_true / |v_true|: lag shows here
  double within_3_sigma = 0.0;   // fraction with every axis within 3 sqrt(cov_v_ii)
};

struct MotionSample {
  Eigen::Vector3d p_OM, v_OM, a_OM;
};
using Motion = std::function<MotionSample(double t)>;

Motion paperCircleMotion() {
  return [circle = trajectory::paperCircle()](double t) {
    const auto s = circle.evaluate(t);
    return MotionSample{s.p_OM, s.v_OM, s.a_OM};
  };
}

// 5 mm at 5 Hz along x and 3 mm at 3 Hz along z: up to 4.9 m/s^2, ten times the circle's.
Motion shakeMotion() {
  return [](double t) {
    const Eigen::Vector3d centre(-0.1, 0.0, -0.4);
    const double wx = 2.0 * M_PI * 5.0, wz = 2.0 * M_PI * 3.0;
    const Eigen::Vector3d p = centre + Eigen::Vector3d(5e-3 * std::sin(wx * t), 0.0, 3e-3 * std::sin(wz * t));
    const Eigen::Vector3d v(5e-3 * wx * std::cos(wx * t), 0.0, 3e-3 * wz * std::cos(wz * t));
    const Eigen::Vector3d a(-5e-3 * wx * wx * std::sin(wx * t), 0.0, -3e-3 * wz * wz * std::sin(wz * t));
    return MotionSample{p, v, a};
  };
}

// A motion (default: the paper's circle, peak speed 0.24 m/s, peak acceleration ~0.5 m/s^2)
// with quantised encoders at 1 kHz for 5 s, after the filter's start-up transient (0.1 s).
// The tensions read: none (zero: to the filter, a platform in free fall, which its unexplained
// acceleration d must take up from the fixes), or those that give the motion's acceleration
// (Eq. 16, solved by the tension distribution), as a robot's load cells would read them.
enum class Tensions { kZero, kOfTheMotion };

// How the motion's tensions reach the estimator: the load cells' Gaussian noise (per winch),
// and the setpoints (CABLE_STATE.setpoint_tension_n) or none. The setpoints are the motion's
// tensions minus setpoint_offset_n (a drum's friction, say, that the measured tensions see).
struct TensionReadings {
  double noise_n = 0.0;
  bool setpoints = false;
  double setpoint_offset_n = 0.0;
};

VelocityErrors circleVelocityErrors(config::LcdrConfig c, Tensions tensions = Tensions::kZero,
                                    const Motion& motion = paperCircleMotion(), const TensionReadings& readings = {}) {
  c.estimator.compensate_stretch = false;   // ideal encoders: the readings are the geometric lengths
  Estimator est(c);
  Encoders enc(c, 0.0, 7);
  const model::RobotModel& model = est.model();
  tension::TensionSolver solver(model.numCables(), c.limits.t_min_n, c.limits.t_max_n);
  Eigen::VectorXd t = Eigen::VectorXd::Zero(model.numCables()), T = zeros6(), measured = zeros6(), setpoint = zeros6();
  std::mt19937_64 rng(17);
  std::normal_distribution<double> normal(0.0, 1.0);
  double sq_filter = 0.0, sq_diff = 0.0, along = 0.0;
  int n = 0, within = 0, n_along = 0;
  Eigen::Vector3d p_prev = Eigen::Vector3d::Zero();
  for (int i = 0; i <= 5000; ++i) {
    const MotionSample s = motion(i * 1e-3);
    if (tensions == Tensions::kOfTheMotion) {
      EXPECT_TRUE(solver.solve(model.wrenchMatrix(s.p_OM), model.requiredWrench(s.a_OM), t).ok());
      model.winchTensions(t, T);
    }
    for (int w = 0; w < 6; ++w) {
      measured[w] = T[w] + readings.noise_n * normal(rng);
      setpoint[w] = T[w] - readings.setpoint_offset_n;
    }
    const Estimate& e = readings.setpoints ? est.update(i * kPeriodUs, enc.read(s.p_OM), measured, 0, setpoint)
                                           : est.update(i * kPeriodUs, enc.read(s.p_OM), measured);
    EXPECT_EQ(e.health, Health::kOk);
    if (i >= 100) {
      const Eigen::Vector3d err = e.v_OM - s.v_OM;
      sq_filter += err.squaredNorm();
      const Eigen::Vector3d v_diff = (e.p_OM - p_prev) / 1e-3;
      sq_diff += (v_diff - motion((i - 0.5) * 1e-3).v_OM).squaredNorm();
      bool in = true;
      for (int d = 0; d < 3; ++d) in = in && std::abs(err[d]) <= 3.0 * std::sqrt(e.cov_v_OM(d, d));
      within += in ? 1 : 0;
      if (s.v_OM.norm() > 0.05) {
        along += err.dot(s.v_OM.normalized());
        ++n_along;
      }
      ++n;
    }
    p_prev = e.p_OM;
  }
  VelocityErrors r;
  r.rms_filter = std::sqrt(sq_filter / n);
  r.rms_diff = std::sqrt(sq_diff / n);
  r.mean_along = along / std::max(1, n_along);
  r.within_3_sigma = static_cast<double>(within) / n;
  return r;
}

TEST(Estimator, FilterVelocityTracksAMovingPlatform) {
  // Default config, no tensions to go by: d takes up the whole acceleration from the fixes.
  // Consistent with its own covariance, no lag, a few mm/s of noise, far better than raw
  // differencing.
  const VelocityErrors r = circleVelocityErrors(defaultConfig());
  EXPECT_GE(r.within_3_sigma, 0.99);
  EXPECT_LT(std::abs(r.mean_along), 1e-3);   // no lag: < 0.5 % of the peak speed
  EXPECT_LT(r.rms_filter, 0.05 * 0.24);      // 5 % of the peak speed
  EXPECT_LT(r.rms_filter, 0.5 * r.rms_diff) << "filter " << r.rms_filter << " m/s, differencing " << r.rms_diff << " m/s";
}

TEST(Estimator, FilterVelocityFollowsTheTensionsAcceleration) {
  // A fast shake and a slow walk (0.5 m/s^2/sqrt(s)): from the fixes alone d follows the
  // changing acceleration late, and the velocity errs. With the tensions of the motion as the
  // input nothing is left for d to learn: several times less error, and no lag.
  auto c = defaultConfig();
  c.estimator.disturbance_walk_mps2_per_sqrt_s = 0.5;
  const VelocityErrors without = circleVelocityErrors(c, Tensions::kZero, shakeMotion());
  const VelocityErrors with = circleVelocityErrors(c, Tensions::kOfTheMotion, shakeMotion());
  std::printf("shake, velocity RMS error: %.3g m/s with the tensions, %.3g m/s without; mean along the motion %.2g m/s\n",
              with.rms_filter, without.rms_filter, with.mean_along);
  EXPECT_LT(with.rms_filter, 0.3 * without.rms_filter)
      << "with tensions " << with.rms_filter << " m/s, without " << without.rms_filter << " m/s";
  EXPECT_LT(std::abs(with.mean_along), 1e-4);   // 0.05 % of the peak speed
  EXPECT_GE(with.within_3_sigma, 0.99);
}

// The load cells' noise enters the velocity through the filter's input; the setpoints carry
// none. With the default walk the fixes' own noise is most of the velocity error, so what is
// compared is the noise's share, sqrt(rms_noisy^2 - rms_noise_free^2): blended (setpoints
// fast, measured slow) it is a fraction of the measured tensions' alone. A setpoint that misses
// the true tension by a constant (friction) is taken up by the measured ones: no lag.
TEST(Estimator, TheSetpointsKeepTheLoadCellsNoiseOutOfTheVelocity) {
  auto c = defaultConfig();
  c.estimator.tension_sigma_n = 1.0;
  ASSERT_GT(c.estimator.tension_blend_tau_s, 0.0);
  const auto share = [&](bool setpoints, double offset_n) {
    const Motion shake = shakeMotion();
    const VelocityErrors noisy = circleVelocityErrors(c, Tensions::kOfTheMotion, shake, {1.0, setpoints, offset_n});
    const VelocityErrors clean = circleVelocityErrors(c, Tensions::kOfTheMotion, shake, {0.0, setpoints, offset_n});
    EXPECT_GE(noisy.within_3_sigma, 0.99);
    EXPECT_LT(std::abs(noisy.mean_along), 1e-4);   // no lag: 0.05 % of the peak speed
    return std::sqrt(std::max(0.0, noisy.rms_filter * noisy.rms_filter - clean.rms_filter * clean.rms_filter));
  };
  const double measured = share(false, 0.0), blended = share(true, 0.0), offset = share(true, 5.0);
  std::printf("shake, the velocity error 1 N of load-cell noise adds: %.3g m/s measured alone, %.3g m/s blended, "
              "%.3g m/s blended with setpoints 5 N low\n", measured, blended, offset);
  EXPECT_GT(measured, 3e-4);
  EXPECT_LT(blended, 0.3 * measured);
  EXPECT_LT(offset, 0.3 * measured);
  // tension_blend_tau_s = 0: the setpoints are not read at all.
  const VelocityErrors alone = circleVelocityErrors(c, Tensions::kOfTheMotion, shakeMotion(), {1.0, false, 0.0});
  c.estimator.tension_blend_tau_s = 0.0;
  const VelocityErrors off = circleVelocityErrors(c, Tensions::kOfTheMotion, shakeMotion(), {1.0, true, 0.0});
  EXPECT_EQ(off.rms_filter, alone.rms_filter);
}

// A setpoint no actuator can have applied (0: a brake, negative, beyond the limit, not finite)
// leaves the input to the measured tensions, as if the sample carried none.
TEST(Estimator, ImplausibleSetpointsAreNotUsed) {
  const auto c = defaultConfig();
  const VelocityErrors measured = circleVelocityErrors(c, Tensions::kOfTheMotion, shakeMotion(), {1.0, false, 0.0});
  for (const double offset : {1e9, std::numeric_limits<double>::quiet_NaN()}) {
    const VelocityErrors r = circleVelocityErrors(c, Tensions::kOfTheMotion, shakeMotion(), {1.0, true, offset});
    EXPECT_EQ(r.rms_filter, measured.rms_filter) << offset;
  }
}

TEST(Estimator, TimeGoingBackwardsRestarts) {
  const auto c = defaultConfig();
  Encoders enc(c, 0.0, 8);
  Estimator est(c);
  for (int i = 0; i < 50; ++i) est.update(i * kPeriodUs, enc.read(Eigen::Vector3d(0.001 * i, 0, -0.4)), zeros6());
  EXPECT_GT(est.last().v_OM.x(), 0.5);   // 1 m/s along x
  const Estimate& e = est.update(0, enc.read(Eigen::Vector3d(0, 0, -0.4)), zeros6());   // a replay from the start
  EXPECT_EQ(e.health, Health::kOk);
  EXPECT_EQ(e.v_OM, Eigen::Vector3d::Zero());   // a fresh filter
  EXPECT_LE((e.p_OM - Eigen::Vector3d(0, 0, -0.4)).norm(), 20e-6);
}

// A stalled estimator (SIGSTOP, a restart) finds the platform elsewhere, moving fast and
// with the elastic platform's tensions: it must re-acquire at once, not stay LOST
// refining from a prediction that no longer means anything.
TEST(Estimator, ReacquiresAtOnceAfterAGap) {
  const auto c = defaultConfig();
  Encoders enc(c, 0.0, 9);
  Estimator est(c);
  Eigen::Vector3d p(0.0, 0.0, -0.4);
  std::int64_t utime = 0;
  for (int i = 0; i < 100; ++i, utime += kPeriodUs) {
    p.x() += 0.0002;   // 0.2 m/s along x
    est.update(utime, enc.read(p), zeros6());
  }
  std::mt19937_64 rng(21);
  for (int trial = 0; trial < 50; ++trial) {
    // 200 ms without samples; the platform is now somewhere else in the box.
    utime += 200'000;
    p = randomWorkspacePoint(c, rng);
    for (int i = 0; i < 5; ++i, utime += kPeriodUs) {
      p.y() -= 0.0003;   // and moving the other way
      const Estimate& e = est.update(utime, enc.read(p), zeros6());
      ASSERT_NE(e.health, Health::kLost) << "trial " << trial << ", sample " << i;
      ASSERT_LE((e.p_OM - p).norm(), 30e-6) << "trial " << trial << ", sample " << i;
    }
  }
}

TEST(Estimator, RejectsUnusableSettings) {
  auto c = defaultConfig();
  c.robot.winches[1].encoder_counts_per_rev = 0;
  EXPECT_THROW(Estimator{c}, std::invalid_argument);
  c = defaultConfig();
  c.estimator.encoder_sigma_counts = 0.0;
  EXPECT_THROW(Estimator{c}, std::invalid_argument);
  c = defaultConfig();
  c.robot.cable_axial_stiffness_n = 0.0;
  EXPECT_THROW(Estimator{c}, std::invalid_argument);
  c.estimator.compensate_stretch = false;
  EXPECT_NO_THROW(Estimator{c});
}

}  // namespace
}  // namespace lcdr::estimation
