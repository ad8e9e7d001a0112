// Message-level tests of the lcdr-sim process: the test plays the controller on a
// private LCM port, feeds CABLE_CMD and SIM_DISTURBANCE, and reads CABLE_STATE,
// SIM_TRUTH and HEARTBEAT. Every child process is stopped when the test ends.
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <limits>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/config/config.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/sim_disturbance_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

using testing::ChildProcess;
using testing::TempDir;

// LCM port slots of this file (see tests/CMakeLists.txt).
enum Slot {
  kLockstep = 1, kDeterminism = 2, kWatchdog = 3, kDisturbance = 4, kBadCommands = 5, kSafeStopIdeal = 6,
  kSafeStopElastic = 7, kEncoderFaultLockstep = 123, kEncoderFaultRealtime = 124,
};

struct Recorder {
  std::vector<cable_state_t> states;
  std::vector<sim_truth_t> truths;
  std::vector<heartbeat_t> beats;
};

class SimProcessTest : public ::testing::Test {
 protected:
  SimProcessTest() : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)), model_(config_.robot) {
    tension::TensionSolver solver(9, config_.limits.t_min_n, config_.limits.t_max_n);
    EXPECT_TRUE(solver
                    .solve(model_.wrenchMatrix(Eigen::Vector3d(0, 0, -0.4)),
                           model_.requiredWrench(Eigen::Vector3d::Zero()), static_tensions_)
                    .ok());
  }

  cable_cmd_t command(std::int8_t mode, std::int64_t sensor_utime, double scale = 1.0) const {
    cable_cmd_t c{};
    c.sensor_utime = sensor_utime;
    c.mode = mode;
    c.num_cables = 9;
    for (int k = 0; k < 9; ++k) c.cable_tension_n.push_back(scale * static_tensions_[k]);
    Eigen::VectorXd tw;
    model_.winchTensions(static_tensions_ * scale, tw);
    c.num_winches = 6;
    c.winch_tension_n.assign(tw.data(), tw.data() + 6);
    c.winch_speed_ff_mps.assign(6, 0.0);
    c.winch_accel_ff_mps2.assign(6, 0.0);
    return c;
  }

  std::unique_ptr<lcmio::Node> listen(const std::string& url, Recorder& rec) {
    auto node = std::make_unique<lcmio::Node>("test", url);
    node->subscribe<cable_state_t>(channels::CABLE_STATE, [&rec](const cable_state_t& m) { rec.states.push_back(m); });
    node->subscribe<sim_truth_t>(channels::SIM_TRUTH, [&rec](const sim_truth_t& m) { rec.truths.push_back(m); });
    node->subscribe<heartbeat_t>(channels::HEARTBEAT, [&rec](const heartbeat_t& m) { rec.beats.push_back(m); });
    return node;
  }

  // Plays a lockstep controller: answers every CABLE_STATE with `respond(state)` until
  // the process exits or `timeout` passes.
  template <class Respond>
  void serveLockstep(lcmio::Node& node, ChildProcess& sim, Recorder& rec, Respond respond,
                     std::chrono::seconds timeout = std::chrono::seconds(60)) {
    std::size_t answered = 0;
    std::int64_t last_answered = -1;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      node.handle(20);
      while (answered < rec.states.size()) {
        // Answer each step once, as the controller does (a repeat of an unanswered
        // CABLE_STATE carries the same utime).
        if (rec.states[answered].utime != last_answered) respond(node, rec.states[answered]);
        last_answered = rec.states[answered].utime;
        ++answered;
      }
      if (!sim.running()) {
        while (node.handle(50) > 0) {
        }
        return;
      }
    }
    ADD_FAILURE() << "lcdr-sim did not finish in time; log:\n" << sim.log();
  }

  config::LcdrConfig config_;
  model::RobotModel model_;
  Eigen::VectorXd static_tensions_;
  TempDir dir_;
};

TEST_F(SimProcessTest, LockstepAnswersEveryStepAndHolds) {
  const std::string url = testing::privateLcmUrl(kLockstep);
  Recorder rec;
  auto node = listen(url, rec);
  ChildProcess sim({testing::binary("lcdr-sim"), "--mode", "lockstep", "--duration", "0.2", "--lcm-url", url,
                    "--initial-tensions", "static", "--start-pos", "0,0,-0.4", "--lockstep-timeout-ms", "2000"},
                   dir_.path() + "/sim.log");
  serveLockstep(*node, sim, rec, [this](lcmio::Node& n, const cable_state_t& s) {
    cable_cmd_t c = command(cable_cmd_t::MODE_HOLD, s.utime);
    n.publish(channels::CABLE_CMD, c);
  });
  int code = -1;
  ASSERT_TRUE(sim.wait(std::chrono::seconds(5), &code));
  EXPECT_EQ(code, 0) << sim.log();
  ASSERT_EQ(rec.states.size(), 201u) << sim.log();   // steps 0..200
  ASSERT_EQ(rec.truths.size(), 201u);
  for (std::size_t k = 0; k < rec.states.size(); ++k) {
    EXPECT_EQ(rec.states[k].utime, static_cast<std::int64_t>(k) * 1000);
    EXPECT_EQ(rec.states[k].seq, static_cast<std::int64_t>(k));
    EXPECT_EQ(rec.truths[k].utime, rec.states[k].utime);
    EXPECT_EQ(rec.states[k].num_winches, 6);
    EXPECT_EQ(rec.states[k].source, cable_state_t::SOURCE_SIMULATOR);
    // The setpoints the step ran with: the start-up hold, then the test's HOLD (the same
    // static tensions), as the velocity filter reads them.
    const cable_cmd_t applied = command(cable_cmd_t::MODE_HOLD, 0);
    ASSERT_EQ(rec.states[k].setpoint_tension_n.size(), 6u);
    for (int w = 0; w < 6; ++w) EXPECT_NEAR(rec.states[k].setpoint_tension_n[w], applied.winch_tension_n[w], 1e-9) << k;
  }
  const cable_state_t& last = rec.states.back();
  EXPECT_EQ(last.missed_deadlines, 0);
  EXPECT_EQ(last.rejected_cmds, 0);
  EXPECT_EQ(last.actuator_mode, cable_state_t::ACT_HOLD);
  // Holding the static tensions, the platform stays put (ideal cables).
  const sim_truth_t& t = rec.truths.back();
  EXPECT_NEAR(t.position_m[2], -0.4, 1e-6);
  EXPECT_NEAR(t.tension_n[0], 20.0, 1e-9);
  // Encoder lengths match the inverse kinematics to within one count.
  const model::InverseKinematics ik = model_.inverseKinematics(Eigen::Vector3d(0, 0, -0.4));
  for (int w = 0; w < 6; ++w) EXPECT_NEAR(last.length_m[w], ik.winch_lengths_m[w], 8e-6);
  // It heart-beats under its name.
  ASSERT_FALSE(rec.beats.empty());
  EXPECT_EQ(rec.beats.front().name, "sim");
  EXPECT_EQ(rec.beats.back().state, heartbeat_t::STATE_STOPPING);
  // The sample -> command latency it measured itself, in the final HEARTBEAT and the exit summary.
  const heartbeat_t& hb = rec.beats.back();
  const auto counter = [&](const std::string& name) -> std::int64_t {
    for (int i = 0; i < hb.num_counters; ++i) {
      if (hb.counter_names[static_cast<std::size_t>(i)] == name) return hb.counter_values[static_cast<std::size_t>(i)];
    }
    ADD_FAILURE() << "no HEARTBEAT counter " << name;
    return -1;
  };
  EXPECT_GE(counter("latency_samples"), 200);   // every step answered once (the last may be in flight)
  EXPECT_LE(counter("latency_p50_us"), counter("latency_p99_us"));
  EXPECT_LE(counter("latency_p99_us"), counter("latency_max_us"));
  EXPECT_GT(counter("latency_max_us"), 0);
  EXPECT_EQ(counter("late_commands"), 0);   // lockstep: each answer came before its step
  EXPECT_EQ(counter("missed_steps"), 0);
  std::printf("lockstep sample -> command latency (the test answering): p50 %lld us, p99 %lld us, max %lld us\n",
              static_cast<long long>(counter("latency_p50_us")), static_cast<long long>(counter("latency_p99_us")),
              static_cast<long long>(counter("latency_max_us")));
  EXPECT_NE(sim.log().find("latency_p50_us"), std::string::npos) << sim.log();
}

TEST_F(SimProcessTest, LockstepRunsAreBitIdentical) {
  const std::string url = testing::privateLcmUrl(kDeterminism);
  auto run = [&](const std::string& tag) {
    Recorder rec;
    auto node = listen(url, rec);
    ChildProcess sim({testing::binary("lcdr-sim"), "--mode", "lockstep", "--duration", "0.15", "--lcm-url", url,
                      "--cable-model", "elastic", "--disturbance-start", "0.05", "--disturbance-duration", "0.05",
                      "--disturbance-force", "3,0,-1", "--lockstep-timeout-ms", "2000"},
                     dir_.path() + "/sim_" + tag + ".log");
    // Commands vary with the step, so the run has something to be identical about.
    serveLockstep(*node, sim, rec, [this](lcmio::Node& n, const cable_state_t& s) {
      cable_cmd_t c = command(cable_cmd_t::MODE_TRACK, s.utime, 1.0 + 0.01 * ((s.utime / 1000) % 5));
      n.publish(channels::CABLE_CMD, c);
    });
    // Each sample reports the setpoints of the command that governed the step it ends, not its
    // measured tensions (elastic: drums and stretch). The answer to sample k is latched at
    // boundary k + 1 (the actuator contract's constant timing), so it governs the step that
    // sample k + 2 ends; samples 0 and 1 end steps of the start-up hold.
    int differs = 0;
    for (const cable_state_t& st : rec.states) {
      if (st.utime < 2000) continue;
      const double scale = 1.0 + 0.01 * (((st.utime - 2000) / 1000) % 5);
      const cable_cmd_t applied = command(cable_cmd_t::MODE_TRACK, st.utime - 2000, scale);
      for (int w = 0; w < 6; ++w) {
        EXPECT_NEAR(st.setpoint_tension_n[w], applied.winch_tension_n[w], 1e-9) << "sample " << st.utime;
        if (std::abs(st.tension_n[w] - st.setpoint_tension_n[w]) > 0.01) ++differs;
      }
    }
    EXPECT_GT(differs, 0);
    std::vector<std::uint8_t> bytes;
    for (auto& t : rec.truths) {
      t.seq = 0;
      std::vector<std::uint8_t> b(static_cast<std::size_t>(t.getEncodedSize()));
      t.encode(b.data(), 0, static_cast<int>(b.size()));
      bytes.insert(bytes.end(), b.begin(), b.end());
    }
    EXPECT_EQ(rec.truths.size(), 151u);
    return bytes;
  };
  const auto a = run("a");
  const auto b = run("b");
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b);
}

TEST_F(SimProcessTest, RealtimeWatchdogStopsAndOnlyAHoldForTheCurrentSampleResumes) {
  const std::string url = testing::privateLcmUrl(kWatchdog);
  Recorder rec;
  auto node = listen(url, rec);
  ChildProcess sim({testing::binary("lcdr-sim"), "--mode", "realtime", "--duration", "3", "--lcm-url", url},
                   dir_.path() + "/sim.log");
  auto spin = [&](double seconds, const std::function<void()>& each) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      node->handle(2);
      if (each) each();
    }
  };
  auto latest = [&]() { return rec.states.empty() ? cable_state_t{} : rec.states.back(); };
  // 0.3 s of valid HOLD commands, at every received state.
  std::size_t seen = 0;
  auto answer = [&](std::int8_t mode) {
    return [&, mode]() {
      while (seen < rec.states.size()) {
        cable_cmd_t c = command(mode, rec.states[seen].utime);
        node->publish(channels::CABLE_CMD, c);
        ++seen;
      }
    };
  };
  spin(0.3, answer(cable_cmd_t::MODE_HOLD));
  ASSERT_FALSE(rec.states.empty()) << sim.log();
  EXPECT_EQ(latest().actuator_mode, cable_state_t::ACT_HOLD);
  EXPECT_EQ(latest().fault[0] & cable_state_t::FAULT_WATCHDOG, 0);
  // Silence: hold, then the latched safe stop (tension-controlled: no brake bit).
  spin(0.2, nullptr);
  EXPECT_EQ(latest().actuator_mode, cable_state_t::ACT_BRAKED);
  EXPECT_NE(latest().fault[0] & cable_state_t::FAULT_WATCHDOG, 0);
  EXPECT_EQ(latest().fault[0] & cable_state_t::FAULT_BRAKED, 0);
  for (double t : latest().setpoint_tension_n) EXPECT_GT(t, 0.0);   // the stop's own tension setpoints
  // TRACK does not resume; DISABLED changes nothing (no brake lock); a HOLD for the current
  // samples resumes.
  seen = rec.states.size();
  spin(0.05, answer(cable_cmd_t::MODE_TRACK));
  EXPECT_EQ(latest().actuator_mode, cable_state_t::ACT_BRAKED);
  seen = rec.states.size();
  spin(0.05, answer(cable_cmd_t::MODE_DISABLED));
  EXPECT_EQ(latest().actuator_mode, cable_state_t::ACT_BRAKED);
  EXPECT_EQ(latest().fault[0] & cable_state_t::FAULT_BRAKED, 0);
  seen = rec.states.size();
  spin(0.1, answer(cable_cmd_t::MODE_HOLD));
  EXPECT_EQ(latest().actuator_mode, cable_state_t::ACT_HOLD);
  EXPECT_EQ(latest().fault[0], 0);
  bool degraded = false;
  for (const auto& hb : rec.beats) degraded = degraded || hb.state == heartbeat_t::STATE_DEGRADED;
  EXPECT_TRUE(degraded) << "the heartbeat should report DEGRADED during the safe stop";
  const heartbeat_t& hb = rec.beats.back();
  std::int64_t stops = -1, refused = -1;
  for (int i = 0; i < hb.num_counters; ++i) {
    if (hb.counter_names[i] == "safe_stops") stops = hb.counter_values[i];
    if (hb.counter_names[i] == "refused_cmds") refused = hb.counter_values[i];
  }
  EXPECT_EQ(stops, 1);
  EXPECT_GT(refused, 0);
  sim.stop();
}

// The platform moving at 0.15 m/s when the commands stop: the actuator layer holds, then
// stops it tension-controlled. From SIM_TRUTH: it comes to rest within a few mm of where the
// last command was applied, and no true cable tension drops below 10 N. Then the documented
// restart: DISABLED (taken, still taut: no brake lock), then HOLD at the current position for
// the current sample resumes control without a jump. Lockstep (sim time), so that the figures do
// not depend on the machine's load: a missing command costs --lockstep-timeout-ms of wall.
class SafeStopTest : public SimProcessTest, public ::testing::WithParamInterface<const char*> {};

TEST_P(SafeStopTest, StopsMidMotionTautAndANewControllerResumesFromRest) {
  const std::string model_name = GetParam();
  const std::string url = testing::privateLcmUrl(model_name == "ideal" ? kSafeStopIdeal : kSafeStopElastic);
  Recorder rec;
  auto node = listen(url, rec);
  const double stop_s = 0.3, end_s = 1.3;
  ChildProcess sim({testing::binary("lcdr-sim"), "--mode", "lockstep", "--duration", std::to_string(end_s), "--lcm-url",
                    url, "--cable-model", model_name, "--lockstep-timeout-ms", "5"},
                   dir_.path() + "/sim.log");
  tension::TensionSolver solver(9, config_.limits.t_min_n, config_.limits.t_max_n);
  const Eigen::Vector3d p0(0.0, 0.0, -0.4);
  const double accel = 1.0, t_accel = 0.15;   // then 0.15 m/s along +x
  const auto desired = [&](double t, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a) {
    const double ta = std::min(t, t_accel);
    p = p0 + Eigen::Vector3d(0.5 * accel * ta * ta + accel * t_accel * std::max(0.0, t - t_accel), 0, 0);
    v = Eigen::Vector3d(accel * ta, 0, 0);
    a = Eigen::Vector3d(t < t_accel ? accel : 0.0, 0, 0);
  };
  // A truth-fed PD controller (the test's own; the stack's controller is not under test).
  std::int8_t mode = cable_cmd_t::MODE_TRACK;
  Eigen::Vector3d hold_p = p0;
  const auto respond = [&](const sim_truth_t& truth) {
    const double t = truth.utime * 1e-6;
    const Eigen::Vector3d p(truth.position_m[0], truth.position_m[1], truth.position_m[2]);
    const Eigen::Vector3d v(truth.velocity_mps[0], truth.velocity_mps[1], truth.velocity_mps[2]);
    Eigen::Vector3d pd = hold_p, vd = Eigen::Vector3d::Zero(), ad = Eigen::Vector3d::Zero();
    if (mode == cable_cmd_t::MODE_TRACK) desired(t, pd, vd, ad);
    const Eigen::Vector3d a_cmd = ad + 40.0 * (vd - v) + 400.0 * (pd - p);
    Eigen::VectorXd tk;
    cable_cmd_t c{};
    c.sensor_utime = truth.utime;
    c.mode = mode;
    if (mode == cable_cmd_t::MODE_DISABLED) {
      tk.setZero(9);
    } else if (!solver.solve(model_.wrenchMatrix(p), model_.requiredWrench(a_cmd), tk).ok()) {
      ADD_FAILURE() << "no tensions at t = " << t;
      return;
    }
    c.num_cables = 9;
    c.cable_tension_n.assign(tk.data(), tk.data() + 9);
    Eigen::VectorXd tw;
    model_.winchTensions(tk, tw);
    c.num_winches = 6;
    c.winch_tension_n.assign(tw.data(), tw.data() + 6);
    Eigen::MatrixX3d J;
    model_.winchLengthJacobian(p, J);
    const Eigen::VectorXd sff = J * vd, aff = J * ad;
    c.winch_speed_ff_mps.assign(sff.data(), sff.data() + 6);
    c.winch_accel_ff_mps2.assign(aff.data(), aff.data() + 6);
    node->publish(channels::CABLE_CMD, c);
  };
  // Phases in sim time: track until stop_s, silence until 1.0 s, then one DISABLED, then HOLD.
  const double disable_s = 1.0;
  std::size_t answered = 0;
  std::int64_t last_cmd_utime = -1;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  while (sim.running() && std::chrono::steady_clock::now() < give_up) {
    node->handle(5);
    for (; answered < rec.truths.size(); ++answered) {
      const sim_truth_t& truth = rec.truths[answered];
      const double t = truth.utime * 1e-6;
      if (t < stop_s) {
        respond(truth);
        last_cmd_utime = truth.utime;
      } else if (t >= disable_s && t < disable_s + 0.0015) {
        mode = cable_cmd_t::MODE_DISABLED;
        respond(truth);
      } else if (t >= disable_s + 0.0015) {
        if (mode != cable_cmd_t::MODE_HOLD) {
          mode = cable_cmd_t::MODE_HOLD;
          hold_p = Eigen::Vector3d(truth.position_m[0], truth.position_m[1], truth.position_m[2]);
        }
        respond(truth);
      }
    }
  }
  ASSERT_TRUE(sim.wait(std::chrono::seconds(10))) << sim.log();
  ASSERT_GT(rec.truths.size(), 1000u) << sim.log();
  const auto at = [&](std::int64_t utime) -> const sim_truth_t& {
    for (const auto& tr : rec.truths) {
      if (tr.utime == utime) return tr;
    }
    ADD_FAILURE() << "no SIM_TRUTH at " << utime;
    return rec.truths.front();
  };
  // The command answering the last sample applies over the next step: its end is the reference.
  const sim_truth_t& last = at(last_cmd_utime + 2000);
  const Eigen::Vector3d p_last(last.position_m[0], last.position_m[1], last.position_m[2]);
  const double speed_last = std::hypot(last.velocity_mps[0], last.velocity_mps[1], last.velocity_mps[2]);
  EXPECT_GT(speed_last, 0.1) << "the platform should be moving when the commands stop";
  double min_t = 1e9, max_speed_late = 0.0;
  Eigen::Vector3d p_rest = p_last;
  for (const auto& tr : rec.truths) {
    const double t = tr.utime * 1e-6;
    if (tr.utime <= last_cmd_utime) continue;
    for (int k = 0; k < tr.num_cables; ++k) min_t = std::min(min_t, tr.tension_n[static_cast<std::size_t>(k)]);
    if (t >= disable_s - 0.2 && t < disable_s) {
      max_speed_late = std::max(max_speed_late, std::hypot(tr.velocity_mps[0], tr.velocity_mps[1], tr.velocity_mps[2]));
    }
    if (t < disable_s) p_rest = Eigen::Vector3d(tr.position_m[0], tr.position_m[1], tr.position_m[2]);
  }
  const double rest_mm = (p_rest - p_last).norm() * 1e3;
  std::printf("%s cables: commands stopped at %.3f m/s; at rest %.2f mm from there (max speed over the last 0.2 s "
              "of the stop %.2f mm/s); min true tension after the last command %.2f N\n",
              model_name.c_str(), speed_last, rest_mm, max_speed_late * 1e3, min_t);
  EXPECT_LT(rest_mm, 6.0);
  EXPECT_LT(max_speed_late, 2e-3);
  EXPECT_GE(min_t, 10.0);
  // The CABLE_STATE stream says what happened: a latched stop, no brake lock.
  bool stopped = false;
  for (const auto& st : rec.states) {
    if (st.utime > last_cmd_utime + 30'000 && st.utime < static_cast<std::int64_t>(disable_s * 1e6)) {
      stopped = true;
      EXPECT_EQ(st.actuator_mode, cable_state_t::ACT_BRAKED) << st.utime;
      EXPECT_NE(st.fault[0] & cable_state_t::FAULT_WATCHDOG, 0);
      EXPECT_EQ(st.fault[0] & cable_state_t::FAULT_BRAKED, 0);
    }
  }
  EXPECT_TRUE(stopped);
  // The restart: HOLD resumed from rest without a jump, and holds.
  const cable_state_t& final_state = rec.states.back();
  EXPECT_EQ(final_state.actuator_mode, cable_state_t::ACT_HOLD) << sim.log();
  double max_move_mm = 0.0;
  for (const auto& tr : rec.truths) {
    if (tr.utime * 1e-6 < disable_s) continue;
    max_move_mm = std::max(max_move_mm, (Eigen::Vector3d(tr.position_m[0], tr.position_m[1], tr.position_m[2]) - p_rest).norm() * 1e3);
    for (int k = 0; k < tr.num_cables; ++k) EXPECT_GE(tr.tension_n[static_cast<std::size_t>(k)], 10.0) << tr.utime;
  }
  std::printf("%s cables: after DISABLED + HOLD the platform moved at most %.3f mm from its rest point\n",
              model_name.c_str(), max_move_mm);
  EXPECT_LT(max_move_mm, 1.0);
}

INSTANTIATE_TEST_SUITE_P(CableModels, SafeStopTest, ::testing::Values("ideal", "elastic"));

TEST_F(SimProcessTest, BadCommandsAndDisturbancesAreRejectedAndCounted) {
  const std::string url = testing::privateLcmUrl(kBadCommands);
  Recorder rec;
  auto node = listen(url, rec);
  ChildProcess sim({testing::binary("lcdr-sim"), "--mode", "lockstep", "--duration", "0.1", "--lcm-url", url,
                    "--lockstep-timeout-ms", "100"},
                   dir_.path() + "/sim.log");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  serveLockstep(*node, sim, rec, [&](lcmio::Node& n, const cable_state_t& s) {
    const std::int64_t step = s.utime / 1000;
    cable_cmd_t c = command(cable_cmd_t::MODE_HOLD, s.utime);
    if (step == 10) c.cable_tension_n[3] = nan;
    if (step == 20) {
      c.num_cables = 8;
      c.cable_tension_n.resize(8);
    }
    if (step == 30) c.winch_tension_n[1] = 1e7;
    if (step == 40) {
      sim_disturbance_t d{};
      d.force_n[0] = nan;
      n.publish(channels::SIM_DISTURBANCE, d);
    }
    n.publish(channels::CABLE_CMD, c);
  });
  int code = -1;
  ASSERT_TRUE(sim.wait(std::chrono::seconds(5), &code));
  EXPECT_EQ(code, 0) << sim.log();
  // It kept running through all of it (unanswered steps were repeated, hence distinct).
  std::vector<cable_state_t> distinct;
  for (const auto& s : rec.states) {
    if (distinct.empty() || s.utime != distinct.back().utime) distinct.push_back(s);
  }
  ASSERT_EQ(distinct.size(), 101u) << sim.log();
  const cable_state_t& last = distinct.back();
  EXPECT_EQ(last.rejected_cmds, 3);
  EXPECT_EQ(last.missed_deadlines, 3);   // a rejected command does not answer its step
  EXPECT_NE(distinct[11].fault[0] & cable_state_t::FAULT_COMMS, 0);   // reported at once
  EXPECT_EQ(last.fault[0] & cable_state_t::FAULT_COMMS, 0);              // and cleared by valid ones
  // The previous valid command stayed: the platform held.
  EXPECT_NEAR(rec.truths.back().position_m[2], -0.4, 1e-6);
  std::int64_t rejected_disturbances = -1;
  const heartbeat_t& hb = rec.beats.back();
  for (int i = 0; i < hb.num_counters; ++i) {
    if (hb.counter_names[i] == "rejected_disturbances") rejected_disturbances = hb.counter_values[i];
  }
  EXPECT_EQ(rejected_disturbances, 1);
  EXPECT_NE(hb.last_error.find("rejected"), std::string::npos) << hb.last_error;
}

TEST_F(SimProcessTest, DisturbanceMessageAppliesAForceForItsDuration) {
  const std::string url = testing::privateLcmUrl(kDisturbance);
  Recorder rec;
  auto node = listen(url, rec);
  ChildProcess sim({testing::binary("lcdr-sim"), "--mode", "lockstep", "--duration", "0.1", "--lcm-url", url,
                    "--lockstep-timeout-ms", "2000"},
                   dir_.path() + "/sim.log");
  serveLockstep(*node, sim, rec, [&](lcmio::Node& n, const cable_state_t& s) {
    if (s.utime == 0) {
      sim_disturbance_t d{};
      d.start_utime = 30'000;
      d.duration_s = 0.02;
      d.force_n[0] = 5.0;
      n.publish(channels::SIM_DISTURBANCE, d);
    }
    cable_cmd_t c = command(cable_cmd_t::MODE_HOLD, s.utime);
    n.publish(channels::CABLE_CMD, c);
  });
  ASSERT_EQ(rec.truths.size(), 101u) << sim.log();
  // SIM_TRUTH of step k reports the force applied during step k-1 -> k.
  for (std::size_t k = 1; k < rec.truths.size(); ++k) {
    const bool on = k - 1 >= 30 && k - 1 < 50;
    EXPECT_EQ(rec.truths[k].external_force_n[0], on ? 5.0 : 0.0) << "step " << k;
  }
  EXPECT_GT(rec.truths.back().position_m[0], 1e-5);   // pushed along +x
}

// sim.encoder_fault in the process, in both time modes: a 20 mm jump of winch 3's encoder over
// [0.05, 0.08) s of sim time is in CABLE_STATE at exactly those samples, flagged FAULT_ENCODER
// (a step no drum can make), on that winch only. The platform holds still (static tensions in
// lockstep; the start-up hold in real time, where nobody commands), so the readings of the
// other samples are those of the first.
class SimEncoderFaultTest : public SimProcessTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(SimEncoderFaultTest, AJumpIsInTheReadingsAtItsSamplesAndFlagged) {
  const bool lockstep = GetParam() == "lockstep";
  const std::string url = testing::privateLcmUrl(lockstep ? kEncoderFaultLockstep : kEncoderFaultRealtime);
  config::EncoderFault fault;
  fault.kind = config::EncoderFault::Kind::kJump;
  fault.winch = 2;
  fault.at_s = 0.05;
  fault.duration_s = 0.03;
  fault.offset_m = 0.02;
  const std::string config_path = dir_.path() + "/faulty.yaml";
  std::ofstream(config_path) << config::simConfigWithEncoderFault(testing::readFile(LCDR_DEFAULT_CONFIG), fault,
                                                                  LCDR_DEFAULT_CONFIG);
  Recorder rec;
  auto node = listen(url, rec);
  ChildProcess sim({testing::binary("lcdr-sim"), "--mode", GetParam(), "--duration", "0.12", "--lcm-url", url,
                    "--lockstep-timeout-ms", "2000", "--config", config_path},
                   dir_.path() + "/sim.log");
  if (lockstep) {
    serveLockstep(*node, sim, rec, [&](lcmio::Node& n, const cable_state_t& s) {
      cable_cmd_t c = command(cable_cmd_t::MODE_HOLD, s.utime);
      n.publish(channels::CABLE_CMD, c);
    });
  } else {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (sim.running() && std::chrono::steady_clock::now() < deadline) node->handle(20);
    while (node->handle(50) > 0) {
    }
  }
  ASSERT_FALSE(rec.states.empty()) << sim.log();
  ASSERT_EQ(rec.states.front().utime, 0) << "the first sample was not heard";
  const std::vector<double> at_rest = rec.states.front().length_m;
  int in_window = 0, outside = 0;
  for (const cable_state_t& s : rec.states) {
    const bool active = s.utime >= 50'000 && s.utime < 80'000;
    (active ? in_window : outside)++;
    for (std::size_t w = 0; w < 6; ++w) {
      const bool faulty = active && w == 2;
      EXPECT_EQ((s.fault[w] & cable_state_t::FAULT_ENCODER) != 0, faulty) << "utime " << s.utime << " winch " << w;
      EXPECT_NEAR(s.length_m[w], at_rest[w] + (faulty ? 0.02 : 0.0), 1e-4)   // the platform holds still
          << "utime " << s.utime << " winch " << w;
    }
  }
  // Datagrams may be lost in real time; most arrive.
  EXPECT_GE(in_window, lockstep ? 30 : 10) << sim.log();
  EXPECT_GE(outside, lockstep ? 91 : 30) << sim.log();
}

INSTANTIATE_TEST_SUITE_P(TimeModes, SimEncoderFaultTest, ::testing::Values("lockstep", "realtime"));

TEST(SimProcessArguments, BadArgumentsFailClearly) {
  TempDir dir;
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--start-pos", "1,2"}, "--start-pos"},
      {{"--start-pos", "0,0,nan"}, "--start-pos"},
      {{"--mode", "fast"}, "--mode"},
      {{"--config", "/nonexistent.yaml"}, "cannot open config file"},
      {{"--duration", "-1"}, "--duration"},
      {{"--config", dir.path() + "/bad_fault.yaml"}, "sim.encoder_fault.winch must be a winch of the robot, 1..6, got 9"},
  };
  {
    std::string text = testing::readFile(LCDR_DEFAULT_CONFIG);
    text.replace(text.find("\nsim:\n"), 6, "\nsim:\n  encoder_fault: {winch: 9, kind: stuck, at_s: 1, duration_s: 0}\n");
    std::ofstream(dir.path() + "/bad_fault.yaml") << text;
  }
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    std::vector<std::string> argv = {testing::binary("lcdr-sim")};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    ChildProcess p(argv, dir.path() + "/out" + std::to_string(i) + ".log");
    int code = 0;
    ASSERT_TRUE(p.wait(std::chrono::seconds(10), &code));
    EXPECT_NE(code, 0) << c.args[0];
    EXPECT_NE(p.log().find(c.message), std::string::npos) << p.log();
  }
}

}  // namespace
}  // namespace lcdr
