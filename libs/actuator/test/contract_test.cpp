#include "lcdr/actuator/contract.h"
#include "lcdr/actuator/counters.h"

#include <functional>
#include <limits>

#include <gtest/gtest.h>

#include "lcdr/cable_state_t.hpp"

namespace lcdr::actuator {
namespace {

using State = ActuatorContract::State;
using Decision = ActuatorContract::Decision;

class ContractTest : public ::testing::Test {
 protected:
  ContractTest()
      : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)), model_(config_.robot), contract_(config_, model_) {
    watchdog_us_ = static_cast<std::int64_t>(config_.actuator.watchdog_ms * 1000.0);
    grace_us_ = static_cast<std::int64_t>(config_.actuator.hold_grace_ms * 1000.0);
    contract_.sampleTaken(0);
  }

  // Cable tensions `tension`, winch setpoints their sums.
  cable_cmd_t command(std::int8_t mode, std::int64_t sensor_utime, double tension = 30.0) const {
    cable_cmd_t c{};
    c.mode = mode;
    c.sensor_utime = sensor_utime;
    c.num_cables = 9;
    c.cable_tension_n.assign(9, tension);
    c.num_winches = 6;
    Eigen::VectorXd tw;
    model_.winchTensions(Eigen::VectorXd::Constant(9, tension), tw);
    c.winch_tension_n.assign(tw.data(), tw.data() + 6);
    c.winch_speed_ff_mps.assign(6, 0.0);
    c.winch_accel_ff_mps2.assign(6, 0.0);
    return c;
  }

  // One step boundary of a 1 kHz front end: latch, then sample k taken at k ms.
  void boundary() {
    now_ += 1000;
    contract_.latch(now_);
    contract_.sampleTaken(now_);
  }

  config::LcdrConfig config_;
  model::RobotModel model_;
  ActuatorContract contract_;
  std::int64_t now_ = 0, watchdog_us_ = 0, grace_us_ = 0;
};

TEST_F(ContractTest, CommandForSampleKAppliesFromTheNextBoundary) {
  contract_.sampleTaken(0);
  EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_TRACK, 0, 42.0), 100), Decision::kAccepted);
  EXPECT_EQ(contract_.state(), State::kStartup);   // not before the boundary
  boundary();
  EXPECT_EQ(contract_.state(), State::kActive);
  EXPECT_EQ(contract_.applied().cable_tension_n[3], 42.0);
  EXPECT_EQ(contract_.applied().winch_tension_n[0], 84.0);   // an upper pair: two cables
  EXPECT_EQ(contract_.applied().sensor_utime, 0);
  EXPECT_EQ(contract_.actuatorMode(), cable_state_t::ACT_TRACK);
  EXPECT_EQ(contract_.faultBits(), 0);
  // Jitter inside the period changes nothing: early or late in it, the same boundary.
  for (std::int64_t offset : {10, 990}) {
    EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_TRACK, now_, 40.0 + offset * 1e-3), now_ + offset),
              Decision::kAccepted);
    boundary();
    EXPECT_EQ(contract_.applied().sensor_utime, now_ - 1000);
  }
  EXPECT_EQ(contract_.missedSteps(), 0);
}

TEST_F(ContractTest, LateCommandsAreCountedAndTheNewestValidOneWins) {
  contract_.sampleTaken(0);
  contract_.offer(command(cable_cmd_t::MODE_HOLD, 0), 10);
  boundary();   // sample 1000 taken
  boundary();   // its answer did not come: a missed step; sample 2000 taken
  EXPECT_EQ(contract_.missedSteps(), 1);
  // The answer to 1000 arrives now, after its step: late, but the newest valid command.
  EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_HOLD, 1000, 35.0), now_ + 100), Decision::kLate);
  EXPECT_EQ(contract_.lateCommands(), 1);
  // An even older one after it is never replayed.
  EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_HOLD, 0, 50.0), now_ + 200), Decision::kOutOfOrder);
  boundary();
  EXPECT_EQ(contract_.applied().sensor_utime, 1000);
  EXPECT_EQ(contract_.applied().cable_tension_n[0], 35.0);
  EXPECT_EQ(contract_.missedSteps(), 2);   // 2000 was not answered either
  EXPECT_EQ(contract_.outOfOrder(), 1);
}

TEST_F(ContractTest, InvalidCommandsAreRejectedAndThePreviousStays) {
  contract_.sampleTaken(0);
  ASSERT_EQ(contract_.offer(command(cable_cmd_t::MODE_HOLD, 0, 42.0), 0), Decision::kAccepted);
  boundary();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double t_min = config_.limits.t_min_n;
  std::vector<std::pair<cable_cmd_t, std::string>> bad;
  const auto add = [&](const std::function<void(cable_cmd_t&)>& change, const std::string& reason) {
    cable_cmd_t c = command(cable_cmd_t::MODE_HOLD, now_, 50.0);
    change(c);
    bad.emplace_back(c, reason);
  };
  add([&](cable_cmd_t& c) { c.cable_tension_n[4] = nan; }, "cable_tension_n[4] is not finite");
  add([&](cable_cmd_t& c) { c.num_cables = 8; c.cable_tension_n.resize(8); }, "num_cables = 8, expected 9");
  add([&](cable_cmd_t& c) { c.cable_tension_n[0] = 2500.0; c.winch_tension_n[0] = 2550.0; }, "cable_tension_n[0] = 2500");
  // Below t_min in HOLD: a slack cable is refused, in the simulator as on the drives.
  add([&](cable_cmd_t& c) { c.cable_tension_n[8] = t_min - 1.0; c.winch_tension_n[5] = t_min - 1.0; },
      "cable_tension_n[8] = " + std::to_string(static_cast<int>(t_min - 1.0)));
  add([&](cable_cmd_t& c) { c.winch_tension_n[0] = 4500.0; }, "winch_tension_n[0] = 4500");
  // A winch setpoint that is not the sum of its cables.
  add([&](cable_cmd_t& c) { c.winch_tension_n[1] += 5.0; }, "winch_tension_n[1] = 105 is not the sum of its cables");
  add([&](cable_cmd_t& c) { c.winch_speed_ff_mps[2] = std::numeric_limits<double>::infinity(); },
      "winch_speed_ff_mps[2] is not finite");
  add([&](cable_cmd_t& c) { c.winch_accel_ff_mps2[1] = 5000.0; }, "winch_accel_ff_mps2[1] = 5000");
  add([&](cable_cmd_t& c) { c.mode = 7; }, "unknown mode 7");
  add([&](cable_cmd_t& c) { c.num_winches = 5; }, "num_winches = 5");
  add([&](cable_cmd_t& c) { c.sensor_utime = now_ + 1000; }, "newer than any sample taken");
  for (const auto& [cmd, reason] : bad) {
    EXPECT_EQ(contract_.offer(cmd, now_ + 10), Decision::kRejected) << reason;
    EXPECT_NE(contract_.lastRejection().find(reason), std::string::npos) << contract_.lastRejection();
    EXPECT_TRUE(contract_.faultBits() & cable_state_t::FAULT_COMMS);
  }
  boundary();
  EXPECT_EQ(contract_.applied().cable_tension_n[0], 42.0);   // unchanged
  EXPECT_EQ(contract_.rejected(), static_cast<std::int64_t>(bad.size()));
  EXPECT_EQ(contract_.state(), State::kActive);
  // DISABLED may carry zero tensions.
  EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_DISABLED, now_, 0.0), now_ + 10), Decision::kAccepted);
  boundary();
  EXPECT_EQ(contract_.state(), State::kDisabled);
  EXPECT_TRUE(contract_.brakesOn());
}

TEST_F(ContractTest, WatchdogHoldsThenStopsAndOnlyAHoldForTheCurrentSampleResumes) {
  boundary();   // not armed before the first command
  for (int i = 0; i < 100; ++i) boundary();
  EXPECT_EQ(contract_.state(), State::kStartup);
  contract_.offer(command(cable_cmd_t::MODE_TRACK, now_), now_);
  const std::int64_t last_cmd = now_;
  boundary();
  ASSERT_EQ(contract_.state(), State::kActive);
  while (now_ - last_cmd <= watchdog_us_) {
    EXPECT_EQ(contract_.state(), State::kActive) << now_ - last_cmd;
    boundary();
  }
  EXPECT_EQ(contract_.state(), State::kHolding);
  EXPECT_TRUE(contract_.faultBits() & cable_state_t::FAULT_WATCHDOG);
  EXPECT_FALSE(contract_.brakesOn());
  EXPECT_EQ(contract_.applied().cable_tension_n[0], 30.0);   // the last safe tensions
  while (now_ - last_cmd <= watchdog_us_ + grace_us_) boundary();
  EXPECT_EQ(contract_.state(), State::kStopping);
  EXPECT_EQ(contract_.actuatorMode(), cable_state_t::ACT_BRAKED);
  EXPECT_FALSE(contract_.brakesOn());   // tension-controlled, never a brake lock
  EXPECT_EQ(contract_.safeStops(), 1);
  // Latched: TRACK does not resume, nor does a HOLD for an older sample; DISABLED changes nothing.
  EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_TRACK, now_), now_ + 1), Decision::kResumeRefused);
  EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_HOLD, now_ - 1000), now_ + 1), Decision::kResumeRefused);
  boundary();
  EXPECT_EQ(contract_.state(), State::kStopping);
  EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_DISABLED, now_, 0.0), now_ + 1), Decision::kAccepted);
  boundary();
  EXPECT_EQ(contract_.state(), State::kStopping);
  EXPECT_FALSE(contract_.brakesOn());
  EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_HOLD, now_ - 1000), now_ + 1), Decision::kResumeRefused);
  boundary();
  EXPECT_EQ(contract_.state(), State::kStopping);
  // A HOLD answering the current sample on time resumes.
  EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_HOLD, now_, 33.0), now_ + 1), Decision::kAccepted);
  boundary();
  EXPECT_EQ(contract_.state(), State::kActive);
  EXPECT_EQ(contract_.applied().cable_tension_n[0], 33.0);
  EXPECT_EQ(contract_.refused(), 3);
  EXPECT_EQ(contract_.faultBits(), 0);
}

TEST_F(ContractTest, ACommandDuringTheHoldResumesWithoutLatching) {
  contract_.offer(command(cable_cmd_t::MODE_TRACK, now_), now_);
  const std::int64_t last_cmd = now_;
  boundary();
  while (contract_.state() != State::kHolding) boundary();
  EXPECT_LE(now_ - last_cmd, watchdog_us_ + 1000);
  EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_TRACK, now_, 31.0), now_ + 1), Decision::kAccepted);
  boundary();
  EXPECT_EQ(contract_.state(), State::kActive);
  EXPECT_EQ(contract_.watchdogHolds(), 1);
  EXPECT_EQ(contract_.safeStops(), 0);
}

TEST_F(ContractTest, SafeStopTensionsAreTautBalancedAndBrakeTheMotion) {
  const Eigen::Vector3d p(-0.05, 0.02, -0.42);
  const model::InverseKinematics ik = model_.inverseKinematics(p);
  contract_.offer(command(cable_cmd_t::MODE_TRACK, now_), now_);
  boundary();
  while (!contract_.stopping()) boundary();
  // At rest at the stop point: the static balance, every cable within [t_min, t_max].
  Eigen::VectorXd speed = Eigen::VectorXd::Zero(6);
  const Setpoint& rest = contract_.stopSetpoint(ik.winch_lengths_m, speed);
  EXPECT_NEAR((contract_.stopPoint() - p).norm(), 0.0, 1e-9);
  const Eigen::VectorXd t_rest = rest.cable_tension_n;
  EXPECT_GE(t_rest.minCoeff(), config_.limits.t_min_n - 1e-9);
  EXPECT_LE(t_rest.maxCoeff(), config_.limits.t_max_n + 1e-9);
  const model::Vector6d w_rest = model_.wrenchMatrix(p) * t_rest;
  const model::Vector6d w_static = model_.requiredWrench(Eigen::Vector3d::Zero());
  EXPECT_LT((w_rest - w_static).head<3>().norm(), 1e-6);
  Eigen::VectorXd sums;
  model_.winchTensions(t_rest, sums);
  EXPECT_LT((sums - rest.winch_tension_n).norm(), 1e-9);
  // Moving at +x: the cables' force decelerates it (opposes the velocity).
  const Eigen::Vector3d v(0.2, 0.0, 0.0);
  Eigen::MatrixX3d J;
  model_.winchLengthJacobian(p, J);
  speed = J * v;
  for (int k = 0; k < 20; ++k) contract_.stopSetpoint(ik.winch_lengths_m, speed);   // jerk-limited build-up
  const Setpoint& braking = contract_.stopSetpoint(ik.winch_lengths_m, speed);
  const Eigen::Vector3d f = (model_.wrenchMatrix(p) * braking.cable_tension_n).head<3>() - w_static.head<3>();
  EXPECT_LT(f.x(), -0.1 * config_.robot.mass_kg * 2.0 * config_.actuator.stop_bandwidth_radps * v.x());
  EXPECT_GE(braking.cable_tension_n.minCoeff(), config_.limits.t_min_n - 1e-9);
  EXPECT_TRUE(braking.winch_speed_ff_mps.isZero());
}

// Braking starts with the watchdog, before the stop is latched, and its deceleration builds up
// at actuator.stop_jerk_mps3 at most (a torque step rings elastic cables towards slack).
TEST_F(ContractTest, BrakingStartsAtTheWatchdogAndItsDecelerationIsJerkLimited) {
  const Eigen::Vector3d p(-0.05, 0.02, -0.42);
  const model::InverseKinematics ik = model_.inverseKinematics(p);
  contract_.offer(command(cable_cmd_t::MODE_TRACK, now_), now_);
  boundary();
  while (contract_.state() != State::kHolding) boundary();
  EXPECT_TRUE(contract_.braking());
  EXPECT_FALSE(contract_.stopping());
  EXPECT_FALSE(contract_.following());
  // Moving at +x: the decelerating force grows by at most m * jerk * dt per step, up to the
  // critically damped law's (limited by limits.max_accel_mps2).
  const Eigen::Vector3d v(0.2, 0.0, 0.0);
  Eigen::MatrixX3d J;
  model_.winchLengthJacobian(p, J);
  const Eigen::VectorXd speed = J * v;
  const model::Vector6d w_static = model_.requiredWrench(Eigen::Vector3d::Zero());
  const double m = config_.robot.mass_kg;
  const double step_n = m * config_.actuator.stop_jerk_mps3 / config_.rates.control_rate_hz;
  const double full_n = m * std::min(2.0 * config_.actuator.stop_bandwidth_radps * v.x(), config_.limits.max_accel_mps2);
  double previous = 0.0, last = 0.0;
  for (int k = 0; k < 20; ++k) {
    const Setpoint& s = contract_.stopSetpoint(ik.winch_lengths_m, speed);
    const double f = -((model_.wrenchMatrix(p) * s.cable_tension_n).head<3>() - w_static.head<3>()).x();
    EXPECT_LE(f - previous, step_n * (1.0 + 1e-6) + 1e-6) << k;
    EXPECT_GE(s.cable_tension_n.minCoeff(), config_.limits.t_min_n - 1e-9);
    previous = last = f;
  }
  EXPECT_GT(step_n, 0.0);
  EXPECT_LT(step_n, 0.5 * full_n);   // the limit acts: more than two steps to full braking
  EXPECT_NEAR(last, full_n, 0.05 * full_n);
  // A valid command still resumes before the stop is latched.
  EXPECT_EQ(contract_.offer(command(cable_cmd_t::MODE_TRACK, now_), now_ + 1), Decision::kAccepted);
  boundary();
  EXPECT_EQ(contract_.state(), State::kActive);
  EXPECT_EQ(contract_.safeStops(), 0);
}

TEST_F(ContractTest, OperatorDisableBrakesFromAnyState) {
  contract_.offer(command(cable_cmd_t::MODE_TRACK, now_), now_);
  boundary();
  while (!contract_.stopping()) boundary();
  contract_.operatorDisable();
  EXPECT_EQ(contract_.state(), State::kDisabled);
  EXPECT_TRUE(contract_.brakesOn());
}

// The counters the simulator and the drive gateway both report come from one function: the
// contract's and the meter's figures under the names lcdr-run reads.
TEST_F(ContractTest, ReportCountersPutsTheContractAndLatencyFiguresInHeartbeat) {
  contract_.sampleTaken(0);
  contract_.offer(command(cable_cmd_t::MODE_HOLD, 0), 10);
  boundary();
  boundary();
  contract_.offer(command(cable_cmd_t::MODE_HOLD, 1000, 35.0), now_ + 100);   // late
  contract_.offer(command(cable_cmd_t::MODE_HOLD, 0, 50.0), now_ + 200);      // out of order
  LatencyMeter meter;
  for (std::int64_t k = 0; k < 10; ++k) {
    meter.published(k * 1000, k * 10000);
    meter.answered(k * 1000, k * 10000 + 100 * (k + 1));
  }
  lcmio::Counters n;
  n["rx_CABLE_CMD"] = 7;   // a node's own counters stay
  reportCounters(contract_, meter, n);
  EXPECT_EQ(n.value("rx_CABLE_CMD"), 7);
  EXPECT_EQ(n.value("late_commands"), 1);
  EXPECT_EQ(n.value("out_of_order_cmds"), 1);
  EXPECT_EQ(n.value("refused_cmds"), contract_.refused());
  EXPECT_EQ(n.value("watchdog_holds"), contract_.watchdogHolds());
  EXPECT_EQ(n.value("safe_stops"), contract_.safeStops());
  const LatencyMeter::Figures all = meter.sinceStart(), win = meter.window();
  EXPECT_EQ(n.value("latency_samples"), 10);
  EXPECT_EQ(n.value("latency_max_us"), 1000);
  EXPECT_EQ(n.value("latency_p50_us"), all.p50_us);
  EXPECT_EQ(n.value("latency_p99_us"), all.p99_us);
  EXPECT_EQ(n.value("latency_window_p50_us"), win.p50_us);
  EXPECT_EQ(n.value("latency_window_p99_us"), win.p99_us);
  EXPECT_EQ(n.value("latency_window_max_us"), win.max_us);
  EXPECT_EQ(n.all().size(), 13u);   // 12 of its own, and nothing else
}

TEST(LatencyMeter, PercentilesOverTheWindowAndSinceStart) {
  LatencyMeter meter;
  // 2000 samples answered after 1..2000 us: since start p50 1000, p99 1980, max 2000; the
  // window holds the last 1000 (1001..2000): p50 1500, p99 1990.
  for (std::int64_t k = 0; k < 2000; ++k) {
    meter.published(k * 1000, k * 10000);
    EXPECT_TRUE(meter.answered(k * 1000, k * 10000 + k + 1));
    EXPECT_FALSE(meter.answered(k * 1000, k * 10000 + k + 2));   // the first answer only
  }
  const LatencyMeter::Figures all = meter.sinceStart();
  EXPECT_EQ(all.count, 2000);
  EXPECT_EQ(all.p50_us, 1000);
  EXPECT_EQ(all.p99_us, 1980);
  EXPECT_EQ(all.max_us, 2000);
  const LatencyMeter::Figures win = meter.window();
  EXPECT_EQ(win.count, LatencyMeter::kWindow);
  EXPECT_EQ(win.p50_us, 1500);
  EXPECT_EQ(win.p99_us, 1990);
  EXPECT_EQ(win.max_us, 2000);
  EXPECT_FALSE(meter.answered(-5, 0));   // never published
}

TEST(Pacer, AnOverrunSkipsToThePresentInsteadOfBursting) {
  const std::int64_t T = 1000;
  Pacer pacer(T, 0);
  std::int64_t last_served = 0;
  std::vector<std::int64_t> gaps;
  // On time, then stalls of 0.6, 0.9, 1.5 and 5 periods, each followed by on-time service.
  const std::vector<std::int64_t> lateness = {0, 0, 600, 0, 900, 0, 1500, 0, 5000, 0, 0, 20, 0};
  for (std::int64_t l : lateness) {
    const std::int64_t now = pacer.next() + l;
    pacer.served(now);
    gaps.push_back(now - last_served);
    last_served = now;
  }
  for (std::size_t i = 1; i < gaps.size(); ++i) EXPECT_GE(gaps[i], T / 2) << "step " << i << " came in a burst";
  EXPECT_EQ(pacer.overruns(), 4);   // 600, 900, 1500, 5000; 20 us is jitter, kept on the grid
}

}  // namespace
}  // namespace lcdr::actuator
