#include "lcdr/control/controller.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include <gtest/gtest.h>

#include "lcdr/physics/platform_sim.h"
#include "lcdr/tension/cable_bounds.h"
#include "lcdr/trajectory/circle.h"

namespace lcdr::control {
namespace {

const Eigen::Vector3d kStart(0.0, 0.0, -0.4);

// These loops apply each command at once (no actuator timing): nothing to compensate.
config::LcdrConfig loadDefault() {
  config::LcdrConfig c = config::loadConfig(LCDR_DEFAULT_CONFIG);
  c.control.actuation_delay_ms = 0.0;
  return c;
}

trajectory::PiecewisePolynomial paperCircle() {
  const trajectory::CircleTrajectory circle = trajectory::paperCircle();
  return trajectory::PiecewisePolynomial::hermiteFit([&](double t) { return circle.evaluate(t); },
                                                     circle.duration_s(), 0.01);
}

Estimate fromTruth(const physics::PlatformSim& sim, std::int64_t utime) {
  Estimate e;
  e.sensor_utime = utime;
  e.p_OM = sim.truth().p_OM;
  e.v_OM = sim.truth().v_OM;
  return e;
}

physics::ActuatorCommand toCommand(const Output& out) {
  physics::ActuatorCommand c;
  c.cable_tension_n = out.cable_tension_n;
  c.winch_tension_n = out.winch_tension_n;
  c.winch_speed_ff_mps = out.winch_speed_ff_mps;
  c.winch_accel_ff_mps2 = out.winch_accel_ff_mps2;
  return c;
}

// Closed loop in one process: the ideal-cable physics, a perfect estimate (truth), and
// the controller, one step per millisecond. Returns the per-step errors.
struct LoopResult {
  std::vector<double> t_s, error_x_m, error_norm_m;
  double min_tension_n = std::numeric_limits<double>::infinity();
  int infeasible = 0;
};

LoopResult runLoop(config::CableModel model, double duration_s, const trajectory::PiecewisePolynomial* traj,
                   double disturbance_at_s = -1.0, const Eigen::Vector3d& force = Eigen::Vector3d::Zero(),
                   double feedback_lowpass_hz = -1.0) {
  config::LcdrConfig config = loadDefault();
  if (feedback_lowpass_hz >= 0.0) config.control.feedback_lowpass_hz = feedback_lowpass_hz;
  physics::PlatformSim sim(config, model);
  sim.reset(kStart, physics::InitialTensions::kStatic);
  Controller controller(config);
  LoopResult r;
  const int steps = static_cast<int>(std::lround(duration_s * 1000.0));
  for (int k = 0; k <= steps; ++k) {
    const std::int64_t utime = k * 1000;
    if (k == 0 && traj != nullptr) controller.setTrajectory(*traj, 0, 1);
    const Output& out = controller.step(fromTruth(sim, utime));
    // Truth vs desired, as the scenario metrics do.
    const Eigen::Vector3d desired = traj != nullptr ? traj->evaluate(utime * 1e-6).p_OM : kStart;
    const Eigen::Vector3d e = desired - sim.truth().p_OM;
    r.t_s.push_back(utime * 1e-6);
    r.error_x_m.push_back(e.x());
    r.error_norm_m.push_back(e.norm());
    r.min_tension_n = std::min(r.min_tension_n, sim.truth().cable_tension_n.minCoeff());
    r.infeasible += out.solve_status == SolveStatus::kInfeasible;
    sim.setCommand(toCommand(out));
    const double t = utime * 1e-6;
    sim.setDisturbance(disturbance_at_s >= 0.0 && t >= disturbance_at_s ? force : Eigen::Vector3d::Zero(),
                       Eigen::Vector3d::Zero());
    sim.step();
  }
  return r;
}

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

TEST(Controller, HoldAtTheCircleStartCommandsTheStaticTensions) {
  // The model document's figures (docs/model.md §5) hold for an exactly known centre of mass.
  config::LcdrConfig exact = loadDefault();
  exact.robot.com_uncertainty_m = 0.0;
  Controller c(exact);
  Estimate e;
  e.p_OM = kStart;
  const Output& out = c.step(e);
  EXPECT_EQ(out.mode, Mode::kHold);
  EXPECT_EQ(out.solve_status, SolveStatus::kOk);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(out.cable_tension_n[k], 20.0, 1e-9);
  for (int k = 6; k < 9; ++k) EXPECT_NEAR(out.cable_tension_n[k], 38.461, 1e-3);
  EXPECT_NEAR(out.winch_tension_n[0], 40.0, 1e-9);
  EXPECT_EQ(out.winch_speed_ff_mps.norm(), 0.0);
}

TEST(Controller, PairCablesKeepTheMarginForAnUnknownCentreOfMass) {
  // The shipped config allows for a centre of mass 10 mm off: at rest the pair cables sit on
  // their raised bound (tension::CableBounds), each drum commanding its pair's sum.
  const config::LcdrConfig config = loadDefault();
  ASSERT_GT(config.robot.com_uncertainty_m, 0.0);
  const model::RobotModel model(config.robot);
  tension::CableBounds bounds(model.numCables(), model.winchCables(), config.limits.t_min_n, config.limits.t_max_n,
                              model.massKg() * model.gravity(), config.robot.com_uncertainty_m);
  ASSERT_TRUE(bounds.update(model.wrenchMatrix(kStart)));
  Controller c(config);
  Estimate e;
  e.p_OM = kStart;
  const Output& out = c.step(e);
  ASSERT_EQ(out.solve_status, SolveStatus::kOk);
  for (int k = 0; k < 9; ++k) EXPECT_GE(out.cable_tension_n[k], bounds.lower()[k] - 1e-9) << k;
  for (int k = 0; k < 6; ++k) EXPECT_GT(bounds.lower()[k], config.limits.t_min_n + 4.0) << k;
  EXPECT_NEAR(out.winch_tension_n[0], out.cable_tension_n[0] + out.cable_tension_n[1], 1e-9);
  EXPECT_EQ(out.min_tension_n, out.cable_tension_n.minCoeff());
}

TEST(Controller, TracksThePaperCircleWithIdealCables) {
  const auto traj = paperCircle();
  const LoopResult r = runLoop(config::CableModel::kIdeal, 5.5, &traj);
  const double rms_error = rms(r.error_norm_m);
  std::printf("paper circle, ideal cables, perfect estimate: RMS error %.3g m, max %.3g m, min tension %.3f N\n",
              rms_error, *std::max_element(r.error_norm_m.begin(), r.error_norm_m.end()), r.min_tension_n);
  EXPECT_LE(rms_error, 0.05e-3);           // the bound the full chain must meet
  EXPECT_GE(r.min_tension_n, 20.0 - 1e-9);   // Fig. 9: all tensions above t_min
  EXPECT_EQ(r.infeasible, 0);
}

// The linearised loop of Eq. 21 with the triple pole at -omega: a step force f gives
// e(t) = -(a/2) t^2 exp(-omega t), a = f/m, peaking at t = 2/omega with |e| = 2 a e^-2 / omega^2
// (docs/model.md §6). The simulated loop must match that analytic response.
// The paper's law alone (no feedback low-pass): the closed form of docs/model.md §6.
TEST(Controller, StepDisturbanceResponseMatchesTheLinearisedLoop) {
  const double f = 20.0, m = 2.0, omega = 40.0, a = f / m;
  const LoopResult r = runLoop(config::CableModel::kIdeal, 1.0, nullptr, 0.2, Eigen::Vector3d(f, 0, 0), 0.0);
  double peak = 0.0, t_peak = 0.0, max_model_error = 0.0;
  for (std::size_t i = 0; i < r.t_s.size(); ++i) {
    const double tau = r.t_s[i] - 0.2;
    if (tau < 0) continue;
    // Desired minus actual: pushed along +x, the error is negative.
    const double expected = -(a / 2) * tau * tau * std::exp(-omega * tau);
    max_model_error = std::max(max_model_error, std::abs(r.error_x_m[i] - expected));
    if (std::abs(r.error_x_m[i]) > peak) {
      peak = std::abs(r.error_x_m[i]);
      t_peak = tau;
    }
  }
  const double peak_expected = 2 * a * std::exp(-2.0) / (omega * omega);
  EXPECT_NEAR(peak, peak_expected, 0.05 * peak_expected);
  EXPECT_NEAR(t_peak, 2.0 / omega, 0.003);
  EXPECT_LT(max_model_error, 0.05 * peak_expected);   // 1 kHz sampling vs the continuous model
  // Settling: |e| stays below 2% of its peak after about 0.22 s (docs/model.md §6).
  double settle = 0.0;
  for (std::size_t i = 0; i < r.t_s.size(); ++i) {
    if (r.t_s[i] > 0.2 && std::abs(r.error_x_m[i]) > 0.02 * peak) settle = r.t_s[i] - 0.2;
  }
  EXPECT_LE(settle, 0.3);
  EXPECT_NEAR(settle, 0.22, 0.02);
}

// With the feedback's low-pass (the shipped control.feedback_lowpass_hz): the step response
// must be that of the linear loop with the filter in it, x'' = a + Ki int(e) + f, f' = w_c (Kd e' +
// Kp e - f), e = -x, integrated here with RK4 at 10 us (an independent reference), and still
// settle within 0.3 s.
TEST(Controller, StepDisturbanceResponseWithTheFeedbackLowPassMatchesItsLinearModel) {
  const config::LcdrConfig c = loadDefault();
  ASSERT_GT(c.control.feedback_lowpass_hz, 0.0);
  const double f_n = 20.0, m = 2.0, a = f_n / m, wc = 2.0 * M_PI * c.control.feedback_lowpass_hz;
  const double kp = c.control.kp.x(), kd = c.control.kd.x(), ki = c.control.ki.x();
  const LoopResult r = runLoop(config::CableModel::kIdeal, 1.0, nullptr, 0.2, Eigen::Vector3d(f_n, 0, 0));
  // State: x, v, I = int(e), f (the filtered feedback); e = -x.
  using S = std::array<double, 4>;
  const auto deriv = [&](const S& s) {
    const double e = -s[0], e_dot = -s[1];
    return S{s[1], a + ki * s[2] + s[3], e, wc * (kd * e_dot + kp * e - s[3])};
  };
  S s{0.0, 0.0, 0.0, 0.0};
  const double h = 1e-5;
  std::vector<double> reference;   // e(t) every millisecond from the onset
  for (int k = 0; k <= 800; ++k) {
    reference.push_back(-s[0]);
    for (int i = 0; i < 100; ++i) {
      const S k1 = deriv(s);
      S t;
      for (int j = 0; j < 4; ++j) t[j] = s[j] + 0.5 * h * k1[j];
      const S k2 = deriv(t);
      for (int j = 0; j < 4; ++j) t[j] = s[j] + 0.5 * h * k2[j];
      const S k3 = deriv(t);
      for (int j = 0; j < 4; ++j) t[j] = s[j] + h * k3[j];
      const S k4 = deriv(t);
      for (int j = 0; j < 4; ++j) s[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
  }
  double peak = 0.0, peak_ref = 0.0, worst = 0.0, settle = 0.0;
  for (double e : reference) peak_ref = std::max(peak_ref, std::abs(e));
  for (std::size_t i = 0; i < r.t_s.size(); ++i) {
    const long k = std::lround((r.t_s[i] - 0.2) * 1000.0);
    if (k < 0 || k >= static_cast<long>(reference.size())) continue;
    peak = std::max(peak, std::abs(r.error_x_m[i]));
    worst = std::max(worst, std::abs(r.error_x_m[i] - reference[static_cast<std::size_t>(k)]));
  }
  for (std::size_t i = 0; i < r.t_s.size(); ++i) {
    if (r.t_s[i] > 0.2 && std::abs(r.error_x_m[i]) > 0.02 * peak) settle = r.t_s[i] - 0.2;
  }
  std::printf("20 N step, feedback low-pass %.0f Hz: peak %.3f mm (linear model %.3f mm), worst difference %.1f um, "
              "settled in %.3f s\n", c.control.feedback_lowpass_hz, peak * 1e3, peak_ref * 1e3, worst * 1e6, settle);
  EXPECT_NEAR(peak, peak_ref, 0.05 * peak_ref);
  EXPECT_LT(worst, 0.06 * peak_ref);   // 1 kHz sampling and the command's one-step hold
  EXPECT_GT(peak_ref, 2 * a * std::exp(-2.0) / (40.0 * 40.0));   // the filter costs some peak
  EXPECT_LE(settle, 0.3);
}

// With the chain's actuator timing (the command answering sample k acts over step k + 1, 1.5 ms
// after the sample on average, as control.actuation_delay_ms says), a constant force must
// leave no offset once the integral has taken it up: the delay prediction must not count the
// integral's share of the command as acceleration (it cancels the force; the platform does not
// feel it). Counting it held the platform ki int(E) d^2 / 2 = 13 um off under 20 N (11 um
// measured here). What is left, ~2 um, is the velocity prediction's share: it keeps the whole
// command, and its offset reaches the expected acceleration through kd (controller.cpp).
TEST(Controller, AConstantForceLeavesAtMostTheVelocityPredictionsOffset) {
  config::LcdrConfig config = config::loadConfig(LCDR_DEFAULT_CONFIG);
  ASSERT_EQ(config.control.actuation_delay_ms, 1.5);
  config.sim.extra_delay_ms = 1.0;
  physics::PlatformSim sim(config, config::CableModel::kIdeal);
  sim.reset(kStart, physics::InitialTensions::kStatic);
  Controller controller(config);
  const Eigen::Vector3d force(20.0, 0.0, 0.0);
  double peak = 0.0, settle = 0.0, late_sum = 0.0;
  int late_n = 0;
  for (int k = 0; k <= 1500; ++k) {
    const std::int64_t utime = k * 1000;
    const double t = utime * 1e-6;
    const Output& out = controller.step(fromTruth(sim, utime));
    const double e = kStart.x() - sim.truth().p_OM.x();
    if (t >= 0.2) {
      peak = std::max(peak, std::abs(e));
      if (std::abs(e) > 0.02 * peak) settle = t - 0.2;
    }
    if (t >= 1.0) {
      late_sum += e;
      ++late_n;
    }
    sim.setCommand(toCommand(out));
    sim.setDisturbance(t >= 0.2 ? force : Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    sim.step();
  }
  const double offset = late_sum / late_n;
  std::printf("20 N step with the actuator delay: peak %.3f mm, settling %.3f s, offset after 0.8 s %.2f um\n",
              peak * 1e3, settle, offset * 1e6);
  EXPECT_LT(std::abs(offset), 3e-6);
  EXPECT_LE(settle, 0.3);
}

TEST(Controller, ElasticCablesTrackTheCircle) {
  const auto traj = paperCircle();
  const LoopResult r = runLoop(config::CableModel::kElastic, 5.5, &traj);
  std::printf("paper circle, elastic cables, perfect estimate: RMS error %.3g m, min tension %.3f N\n",
              rms(r.error_norm_m), r.min_tension_n);
  EXPECT_LE(rms(r.error_norm_m), 0.5e-3);
  EXPECT_GT(r.min_tension_n, 0.0);   // no slack cable
}

// The feedforward of the paper's circle against central differences of the model's winch
// lengths along the path.
void expectFeedforwardMatchesFiniteDifferences(const config::LcdrConfig& config) {
  const model::RobotModel model(config.robot);
  const auto traj = paperCircle();
  Controller c(config);
  Estimate e;
  e.p_OM = kStart;
  c.step(e);
  c.setTrajectory(traj, 0, 7);
  ASSERT_EQ(c.mode(), Mode::kTrack);
  constexpr double h = 1e-4;   // s; central differences, error ~ h^2 L''''
  Eigen::VectorXd lp, l0, lm;
  for (double t = 0.3; t < 4.8; t += 0.37) {
    e.sensor_utime = static_cast<std::int64_t>(std::llround(t * 1e6));
    const double ts = e.sensor_utime * 1e-6;
    e.p_OM = traj.evaluate(ts).p_OM;
    const Output& out = c.step(e);
    model.winchLengths(traj.evaluate(ts + h).p_OM, lp);
    model.winchLengths(traj.evaluate(ts).p_OM, l0);
    model.winchLengths(traj.evaluate(ts - h).p_OM, lm);
    const Eigen::VectorXd speed = (lp - lm) / (2 * h);
    const Eigen::VectorXd accel = (lp - 2 * l0 + lm) / (h * h);
    EXPECT_LT((out.winch_speed_ff_mps - speed).cwiseAbs().maxCoeff(), 1e-6) << t;
    EXPECT_LT((out.winch_accel_ff_mps2 - accel).cwiseAbs().maxCoeff(), 1e-3) << t;
    EXPECT_EQ(out.trajectory_id, 7);
  }
}

TEST(Controller, FeedforwardMatchesFiniteDifferencesOfWinchLengths) {
  expectFeedforwardMatchesFiniteDifferences(loadDefault());
}

// The same for a surveyed geometry (docs/model.md §15: each pair's second anchor 2 mm off),
// whose winch lengths include the platform's rotation R_OM(p).
TEST(Controller, FeedforwardOfASurveyedGeometryMatchesFiniteDifferencesOfWinchLengths) {
  config::LcdrConfig config = loadDefault();
  config.robot.cables[1].p_OA += Eigen::Vector3d(0.002, 0.0, 0.0);
  config.robot.cables[3].p_OA += Eigen::Vector3d(0.0, -0.002, 0.0);
  config.robot.cables[5].p_OA += Eigen::Vector3d(-0.0014142135623731, 0.0014142135623731, 0.0);
  ASSERT_FALSE(model::RobotModel(config.robot).isParallelogram());
  expectFeedforwardMatchesFiniteDifferences(config);
}

TEST(Controller, InfeasibleKeepsTheLastFeasibleTensionsAndFreezesTheIntegrator) {
  config::LcdrConfig config = loadDefault();
  config.limits.t_max_n = 100.0;   // enough to hold (38.5 N), not to accelerate hard
  Controller c(config);
  Estimate e;
  e.p_OM = kStart;
  e.sensor_utime = 0;
  const Eigen::VectorXd good = c.step(e).cable_tension_n;
  // 5 cm from the hold point: Kp E = 240 m/s^2, ~480 N on 2 kg, beyond 9 x 100 N cables'
  // reach in that direction.
  e.sensor_utime = 1000;
  e.p_OM = kStart + Eigen::Vector3d(0.05, 0.0, 0.0);
  const Output& out = c.step(e);
  EXPECT_EQ(out.solve_status, SolveStatus::kInfeasible);
  EXPECT_EQ(out.cable_tension_n, good);
  EXPECT_EQ(out.integrator, Eigen::Vector3d::Zero());
}

TEST(Controller, FaultStopComesToRestSmoothlyWithTautCablesAndIsLatched) {
  // Closed loop on the ideal physics with the true state as feedback; a fault stop at
  // t = 1.5 s, the fastest part of the circle (~0.25 m/s).
  const config::LcdrConfig config = loadDefault();
  physics::PlatformSim sim(config, config::CableModel::kIdeal);
  sim.reset(kStart, physics::InitialTensions::kStatic);
  Controller c(config);
  const trajectory::PiecewisePolynomial circle = paperCircle();
  ASSERT_EQ(c.setTrajectory(circle, 0, 3), "");
  double max_setpoint_step_m = 0.0, min_tension_n = 1e9;
  Eigen::Vector3d previous = kStart;
  Eigen::Vector3d p_at_stop = Eigen::Vector3d::Zero();
  for (int k = 0; k <= 3000; ++k) {
    const std::int64_t utime = k * 1000;
    if (k == 1500) {
      c.stop("POSE_ESTIMATE LOST", true);
      p_at_stop = sim.truth().p_OM;
    }
    const Output& out = c.step(fromTruth(sim, utime));
    if (k > 0) max_setpoint_step_m = std::max(max_setpoint_step_m, (out.p_desired - previous).norm());
    previous = out.p_desired;
    if (k >= 1500) min_tension_n = std::min(min_tension_n, sim.truth().cable_tension_n.minCoeff());
    sim.setCommand(toCommand(out));
    sim.step();
  }
  // No jump: the setpoint moves at most the path speed times one step (0.25 m/s * 1 ms).
  EXPECT_LT(max_setpoint_step_m, 0.35e-3);
  EXPECT_EQ(c.mode(), Mode::kHold);
  EXPECT_TRUE(c.faultLatched());
  EXPECT_LT(sim.truth().v_OM.norm(), 1e-4);                    // at rest
  EXPECT_LT((sim.truth().p_OM - p_at_stop).norm(), 0.02);      // within a braking distance
  EXPECT_GE(min_tension_n, config.limits.t_min_n - 1.0);       // taut all the way
  // A new trajectory does not leave a fault stop; an explicit TRACK acknowledges it and holds.
  EXPECT_NE(c.setTrajectory(circle, 3'000'000, 4).find("fault stop latched"), std::string::npos);
  const Eigen::Vector3d rest = c.setpoint().p_OM;
  c.requestMode(Mode::kTrack, "operator");
  EXPECT_FALSE(c.faultLatched());
  EXPECT_EQ(c.step(fromTruth(sim, 3'001'000)).p_desired, rest);   // the expired circle is not resumed
}

TEST(Controller, AResumeNeverJumps) {
  const config::LcdrConfig config = loadDefault();
  Controller c(config);
  Estimate e;
  e.p_OM = kStart;
  c.step(e);   // holds kStart
  // The paper circle started 2 s ago would put the setpoint ~0.14 m away: refused.
  e.sensor_utime = 2'000'000;
  c.step(e);
  const std::string why = c.setTrajectory(paperCircle(), 0, 5);
  EXPECT_NE(why.find("mm from the current one"), std::string::npos) << why;
  EXPECT_EQ(c.mode(), Mode::kHold);
  // The same circle starting now begins at the setpoint: accepted.
  EXPECT_EQ(c.setTrajectory(paperCircle(), 2'000'000, 6), "");
  EXPECT_EQ(c.mode(), Mode::kTrack);
}

TEST(Controller, DisabledCommandsNoTension) {
  Controller c(loadDefault());
  Estimate e;
  e.p_OM = kStart;
  c.requestMode(Mode::kDisabled, "operator");
  const Output& out = c.step(e);
  EXPECT_EQ(out.mode, Mode::kDisabled);
  EXPECT_EQ(out.cable_tension_n.norm(), 0.0);
  c.requestMode(Mode::kHold, "operator");
  EXPECT_GE(c.step(e).cable_tension_n[0], 20.0);   // taut again (20 N plus its pair margin)
}

TEST(Controller, NoEstimateYetMeansDisabled) {
  Controller c(loadDefault());
  Estimate e;
  e.healthy = false;
  const Output& out = c.step(e);
  EXPECT_EQ(out.mode, Mode::kDisabled);
  EXPECT_EQ(out.cable_tension_n.norm(), 0.0);
}

}  // namespace
}  // namespace lcdr::control
