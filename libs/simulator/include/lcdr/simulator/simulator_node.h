// The simulator process's logic (sim/main.cpp only parses arguments): the physics of
// libs/physics behind the actuator-layer contract of docs/architecture.md. It consumes
// CABLE_CMD and SIM_DISTURBANCE and publishes CABLE_STATE, SIM_TRUTH and HEARTBEAT.
//
// Every CABLE_CMD goes through the actuator contract (libs/actuator, the same one the drive
// gateway uses): validation, the command timing (the command answering sample k applies over
// step k+1 -> k+2, as a synchronous RPDO), watchdog, hold and the tension-controlled safe stop.
//
// Time (docs/architecture.md, "Time and determinism"):
//   realtime  paced to the wall clock (actuator::Pacer: an overrun skips to the present, the
//             missed periods are never replayed as a burst); the contract's clock is sim time.
//   lockstep  publish step k's CABLE_STATE, wait for the CABLE_CMD whose sensor_utime
//             is step k's utime (or sim.lockstep_timeout_ms: then a missed deadline is
//             counted), advance. An unanswered CABLE_STATE is repeated every 50 ms meanwhile
//             (a chain that is still starting up, or a lost datagram, does not cost a
//             deadline). The same inputs and seed give bit-identical SIM_TRUTH.
//   Both: step k -> k+1 applies the command latched at boundary k (the answer to sample
//   k-1), so lockstep and realtime have the same constant one-period delay as the drives.
// Sim time starts at 0: step k has utime k * 1e6 / rates.control_rate_hz.
// A faulty encoder (sim.encoder_fault) is in the physics' readings (physics/platform_sim.h),
// so it shows in CABLE_STATE at the same steps in both modes; a jump the simulated drive can
// see sets FAULT_ENCODER on that winch (a stuck encoder does not: no drive can tell it).
//
// Latency, measured here on the monotonic clock: CABLE_STATE k published -> the first valid
// CABLE_CMD with sensor_utime k received. HEARTBEAT counters latency_p50_us, latency_p99_us,
// latency_max_us (since start), latency_window_{p50,p99,max}_us (the last 1000 pairs) and
// late_commands (valid commands that came after their step), updated every 100 steps.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "lcdr/actuator/contract.h"
#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/config/config.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/physics/platform_sim.h"
#include "lcdr/sim_disturbance_t.hpp"
#include "lcdr/sim_truth_t.hpp"

namespace lcdr::simulator {

enum class TimeMode { kRealtime, kLockstep };

/// An external wrench scheduled in sim time.
struct Disturbance {
  double start_s = 0.0;
  double duration_s = 0.0;   ///< <= 0: until cleared
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_nm = Eigen::Vector3d::Zero();
};

/// The disturbance a validated SIM_DISTURBANCE (not `clear`) schedules, received at sim time
/// `now_utime`: a start already past means now.
Disturbance disturbanceFrom(const sim_disturbance_t& msg, std::int64_t now_utime);

/// Sets `sim`'s external wrench to `d`'s at the sim's current time (zero outside its window
/// or without one). Both simulator front ends (CABLE_CMD and emulated drives) call it every
/// physics sub-step.
void applyDisturbance(const std::optional<Disturbance>& d, physics::PlatformSim& sim);

/// Fills SIM_TRUTH (all but seq) from the simulator's truth at sim time `utime`. `msg` is
/// reused: its tension array keeps its capacity, so the 1 kHz loop allocates nothing.
void fillTruth(const physics::PlatformSim& sim, std::int64_t utime, sim_truth_t& msg);

struct SimOptions {
  TimeMode mode = TimeMode::kRealtime;
  config::CableModel cable_model = config::CableModel::kIdeal;
  double duration_s = 0.0;   ///< <= 0: run until stopped
  Eigen::Vector3d start_pos = Eigen::Vector3d(0.0, 0.0, -0.4);
  physics::InitialTensions initial = physics::InitialTensions::kStatic;
  double lockstep_timeout_ms = 1000.0;
  std::optional<Disturbance> disturbance;   ///< scheduled from the command line
};

/// Counters of a run, for tests and the summary line.
struct SimStats {
  std::int64_t steps = 0;
  std::int64_t missed_deadlines = 0;
  std::int64_t overruns = 0;   ///< realtime: ticks served over half a period late (skipped, not replayed)
  double wall_s = 0.0;
  double control_period_s = 1e-3;
  double realtimeFactor() const;
};

class SimulatorNode {
 public:
  /// Throws std::invalid_argument for an unusable start (e.g. no static tensions).
  SimulatorNode(const config::LcdrConfig& config, const SimOptions& options, lcmio::Node& node);

  /// Runs until the duration is reached or a stop is requested. Returns the stats.
  SimStats run();

  // Lockstep one step at a time, for an in-process composition that delivers the messages
  // itself (no waiting, no wall clock); run() is these plus the waiting and the pacing:
  //   start();  loop { deliver step k's CABLE_STATE, handle the chain, let the CABLE_CMD
  //   reach this node's bus and handle it;  advance(); }  until finished().
  /// The CABLE_CMD answering the latest published step has been handled.
  bool commandArrived() const { return have_fresh_command_; }
  /// stepOnce() and a HEARTBEAT when due. Without an answer to the latest step a missed
  /// deadline is counted and the contract decides what applies (what run() does on
  /// sim.lockstep_timeout_ms).
  void advance();
  /// The configured duration has been simulated.
  bool finished() const;

  const physics::PlatformSim& physics() const { return sim_; }
  const actuator::ActuatorContract& contract() const { return contract_; }
  const actuator::LatencyMeter& latency() const { return latency_; }
  /// What the contract did with the last CABLE_CMD received.
  actuator::ActuatorContract::Decision lastDecision() const { return last_decision_; }
  const SimStats& stats() const { return stats_; }

  /// One step without waiting (what run() does after each wait): the physics over the
  /// current step with the command latched at its start, the boundary (latch), then the
  /// new sample published. For in-process tests of the contract's decisions.
  void stepOnce();
  /// Publishes the first sample (run() does it; with stepOnce() call it once first).
  void start();

  /// Validates a SIM_DISTURBANCE; empty string if usable.
  static std::string validateDisturbance(const sim_disturbance_t& msg);

 private:
  void onCommand(const cable_cmd_t& cmd);
  void onDisturbance(const sim_disturbance_t& msg);
  void applyInputs();
  void publishStep();
  void updateCounters();
  std::int64_t utime() const;

  config::LcdrConfig config_;
  SimOptions options_;
  lcmio::Node& node_;
  physics::PlatformSim sim_;
  actuator::ActuatorContract contract_;
  actuator::LatencyMeter latency_;
  actuator::ActuatorContract::Decision last_decision_ = actuator::ActuatorContract::Decision::kAccepted;
  physics::ActuatorCommand startup_command_;
  physics::ActuatorCommand command_;   // scratch, reused
  std::optional<Disturbance> disturbance_;
  std::int64_t step_utime_us_ = 0;     // utime of the last published step
  std::int64_t control_period_us_ = 0;
  bool have_fresh_command_ = false;    // lockstep: CABLE_CMD for the current step arrived
  SimStats stats_;
  std::int64_t& rejected_disturbances_;
  std::int64_t& republished_;
  // Set every step: looked up once (Counters keeps their addresses).
  std::int64_t& steps_counter_;
  std::int64_t& missed_counter_;
  std::int64_t& overruns_counter_;
  std::int64_t& watchdog_trips_counter_;
  Eigen::VectorXd sensed_length_m_, sensed_speed_mps_;   // the last sample, for the safe stop
  cable_state_t last_state_{};   // the step's CABLE_STATE (also what is repeated)
  sim_truth_t truth_msg_{};
};

}  // namespace lcdr::simulator
