// One actuator contract, two front ends: the same command sequences (valid, late, out of
// order, invalid, below t_min, missing until the watchdog holds and stops, the restart
// procedure) go through the simulator's path (SimulatorNode, CABLE_CMD over memq://, one
// stepOnce() per step) and the drive gateway's path (DriveGateway::offerCommand and
// sendCycle against six emulated drives), in process, step by step on the same clock.
// Every decision, state, latched command and counter must be identical.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "harness.h"
#include "lcdr/channels.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/simulator/simulator_node.h"
#include "lcdr/tension/tension_solver.h"

namespace lcdr::drive_gateway {
namespace {

using Decision = actuator::ActuatorContract::Decision;

enum class Kind { kValid, kNotFinite, kSlack };
struct Offer {
  std::int8_t mode;
  int sample_offset;   // 0: answers the current sample, -1 the previous one, ...
  Kind kind = Kind::kValid;
};

// What one front end decided in one step.
struct Record {
  std::vector<Decision> decisions;
  actuator::ActuatorContract::State state;
  std::int64_t applied_sensor_utime;
  std::int8_t act_mode;
  std::int32_t fault_bits;
  std::vector<std::int64_t> counters;
  bool operator==(const Record& o) const {
    return decisions == o.decisions && state == o.state && applied_sensor_utime == o.applied_sensor_utime &&
           act_mode == o.act_mode && fault_bits == o.fault_bits && counters == o.counters;
  }
};

std::string describe(const Record& r) {
  std::string s = std::string(actuator::toString(r.state)) + " applied " + std::to_string(r.applied_sensor_utime) +
                  " mode " + std::to_string(r.act_mode) + " faults " + std::to_string(r.fault_bits) + " decisions";
  for (Decision d : r.decisions) s += std::string(" ") + actuator::toString(d);
  s += " counters";
  for (auto c : r.counters) s += " " + std::to_string(c);
  return s;
}

Record snapshot(const actuator::ActuatorContract& c, std::vector<Decision> decisions) {
  return {std::move(decisions), c.state(), c.applied().sensor_utime, c.actuatorMode(), c.faultBits(),
          {c.accepted(), c.rejected(), c.lateCommands(), c.outOfOrder(), c.refused(), c.missedSteps(),
           c.watchdogHolds(), c.safeStops()}};
}

// The script: what the "controller" sends in each step.
std::vector<std::vector<Offer>> script() {
  constexpr std::int8_t T = cable_cmd_t::MODE_TRACK, H = cable_cmd_t::MODE_HOLD, D = cable_cmd_t::MODE_DISABLED;
  std::vector<std::vector<Offer>> s(90);
  for (int k = 0; k < 20; ++k) s[static_cast<std::size_t>(k)] = {{T, 0}};
  s[20] = {{T, 0, Kind::kSlack}};                 // below t_min: refused by both
  s[21] = {{T, 0, Kind::kNotFinite}};
  s[22] = {};                                     // its answer comes late, in the next step
  s[23] = {{T, -1}, {T, 0}};
  s[24] = {{T, 0}, {T, -4}};                      // a stale one after the newest: dropped
  for (int k = 25; k < 30; ++k) s[static_cast<std::size_t>(k)] = {{T, 0}};
  // 30..59: silence (hold, then the safe stop).
  s[60] = {{T, 0}};                               // refused: the stop is latched
  s[61] = {{D, 0}};                               // taken, changes nothing
  s[62] = {{T, 0}, {H, -1}};                      // TRACK, and a late HOLD: refused
  s[63] = {{H, 0}};                               // a HOLD for the current sample resumes
  for (int k = 64; k < 70; ++k) s[static_cast<std::size_t>(k)] = {{T, 0}};
  // 70..72: a gap shorter than the watchdog (actuator.watchdog_ms, 5 ms).
  for (int k = 73; k < 90; ++k) s[static_cast<std::size_t>(k)] = {{T, 0}};
  return s;
}

class FrontEnds : public ::testing::Test {
 protected:
  FrontEnds() : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)), model_(config_.robot) {
    tension::TensionSolver solver(9, config_.limits.t_min_n, config_.limits.t_max_n);
    EXPECT_TRUE(solver.solve(model_.wrenchMatrix(p0_), model_.requiredWrench(Eigen::Vector3d::Zero()), t_).ok());
  }

  cable_cmd_t make(const Offer& o, std::int64_t sample_utime) const {
    cable_cmd_t c{};
    c.mode = o.mode;
    c.sensor_utime = sample_utime + o.sample_offset * 1000;
    c.num_cables = 9;
    Eigen::VectorXd t = o.mode == cable_cmd_t::MODE_DISABLED ? Eigen::VectorXd::Zero(9) : t_;
    if (o.kind == Kind::kSlack) t[7] = 0.5 * config_.limits.t_min_n;
    c.cable_tension_n.assign(t.data(), t.data() + 9);
    Eigen::VectorXd tw;
    model_.winchTensions(t, tw);
    c.num_winches = 6;
    c.winch_tension_n.assign(tw.data(), tw.data() + 6);
    c.winch_speed_ff_mps.assign(6, 0.0);
    c.winch_accel_ff_mps2.assign(6, 0.0);
    if (o.kind == Kind::kNotFinite) c.winch_speed_ff_mps[3] = std::numeric_limits<double>::quiet_NaN();
    return c;
  }

  std::vector<Record> throughSimulator() {
    lcmio::Node node("sim", "memq://");
    simulator::SimOptions options;
    options.mode = simulator::TimeMode::kLockstep;
    options.start_pos = p0_;
    simulator::SimulatorNode sim(config_, options, node);
    sim.start();
    std::vector<Record> out;
    std::int64_t sample = 0;
    for (const auto& step : script()) {
      std::vector<Decision> decisions;
      for (const Offer& o : step) {
        cable_cmd_t c = make(o, sample);
        node.publish(channels::CABLE_CMD, c);
        while (node.handleFor(0) > 0) {
        }
        decisions.push_back(sim.lastDecision());
      }
      sim.stepOnce();
      sample += 1000;
      out.push_back(snapshot(sim.contract(), decisions));
    }
    return out;
  }

  std::vector<Record> throughGateway() {
    Harness h(config_);
    const model::InverseKinematics ik = model_.inverseKinematics(p0_);
    for (std::size_t w = 0; w < 6; ++w) h.lengths[w] = ik.winch_lengths_m[static_cast<Eigen::Index>(w)];
    h.startup();
    h.cycle();   // sample 0
    std::vector<Record> out;
    for (const auto& step : script()) {
      std::vector<Decision> decisions;
      for (const Offer& o : step) {
        h.gateway->offerCommand(make(o, h.gateway->cycleUtime()), h.now);
        decisions.push_back(h.gateway->lastDecision());
      }
      h.cycle();
      out.push_back(snapshot(h.gateway->contract(), decisions));
    }
    return out;
  }

  config::LcdrConfig config_;
  model::RobotModel model_;
  const Eigen::Vector3d p0_{0.0, 0.0, -0.4};
  Eigen::VectorXd t_;
};

TEST_F(FrontEnds, IdenticalDecisionsForTheSameCommandSequences) {
  const std::vector<Record> sim = throughSimulator();
  const std::vector<Record> gw = throughGateway();
  ASSERT_EQ(sim.size(), gw.size());
  for (std::size_t k = 0; k < sim.size(); ++k) {
    EXPECT_TRUE(sim[k] == gw[k]) << "step " << k << "\n  simulator: " << describe(sim[k])
                                 << "\n  gateway:   " << describe(gw[k]);
  }
  // The sequences did exercise every path (so that agreeing means something).
  const Record& last = sim.back();
  using S = actuator::ActuatorContract::State;
  EXPECT_EQ(sim[19].state, S::kActive);
  EXPECT_EQ(sim[20].decisions, std::vector<Decision>{Decision::kRejected});
  EXPECT_EQ(sim[23].decisions, (std::vector<Decision>{Decision::kLate, Decision::kAccepted}));
  EXPECT_EQ(sim[24].decisions, (std::vector<Decision>{Decision::kAccepted, Decision::kOutOfOrder}));
  EXPECT_EQ(sim[45].state, S::kHolding);
  EXPECT_EQ(sim[59].state, S::kStopping);
  EXPECT_EQ(sim[60].decisions, std::vector<Decision>{Decision::kResumeRefused});
  EXPECT_EQ(sim[61].state, S::kStopping);
  EXPECT_EQ(sim[62].decisions, (std::vector<Decision>{Decision::kResumeRefused, Decision::kResumeRefused}));
  EXPECT_EQ(sim[63].state, S::kActive);
  EXPECT_EQ(sim[72].state, S::kActive);   // a short gap: missed steps, no hold
  EXPECT_EQ(last.state, S::kActive);
  EXPECT_EQ(last.counters[1], 2);   // rejected: slack, not finite
  EXPECT_EQ(last.counters[2], 1);   // late
  EXPECT_EQ(last.counters[3], 1);   // out of order
  EXPECT_EQ(last.counters[7], 1);   // one safe stop
}

}  // namespace
}  // namespace lcdr::drive_gateway
