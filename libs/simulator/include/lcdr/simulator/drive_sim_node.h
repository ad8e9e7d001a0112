// `lcdr-sim --drives canopen --bus unix:/PATH`: the simulator's six winches as six emulated
// CiA 402 drives on a CANopen bus (EmulatedDrive), with the elastic cable model of
// libs/physics behind them, instead of the CABLE_CMD front-end of SimulatorNode.
//
// The bus is the clock (HIL timing): each SYNC from the master is one control period.
// On SYNC k the world is advanced from (k-1)T to kT with the torques the drives applied since
// SYNC k-1 (nothing is stepped on the first SYNC: k = 0 samples the start), every drive
// transmits its TPDOs with the encoder reading at kT, then actuates the RPDO it received
// before this SYNC for the next period; SIM_TRUTH carries utime kT, the same number as the
// gateway's CABLE_STATE of cycle k. Without SYNC the world stands still (the drives are then
// braked anyway: they are not in operation enabled before the master starts them, and an
// enabled drive that misses SYNC for drives.sync_timeout_ms faults with EMCY 0x8100).
//
// Between SYNCs the world runs in real time in physics sub-steps (rates.physics_rate_hz): sub-step
// j of period k is computed once j / physics_rate has passed since SYNC k arrived, with the
// torques in effect then, so a torque from an event-driven RPDO (0x1400:02 = 255) received
// t us after SYNC k acts from the first sub-step starting after t, as on a real drive that
// actuates on reception; at SYNC k+1 the remaining sub-steps are finished, so the sample goes
// out at once and sim time stays locked to the SYNC count.
//
// Drive -> physics: the motor torques of the six drives become drum torques G tau (libs/physics
// drum model with no feedforward: the gateway already compensated inertia and damping); the
// drums are braked unless all six drives are in operation enabled (PlatformSim brakes all
// drums together). Only the elastic cable model has drums: --drives canopen refuses ideal.
//
// A faulty encoder (sim.encoder_fault) is in the readings the drives transmit (position actual
// value), as on the CABLE_CMD front end; it is never flagged here: a CiA 402 drive reports an
// encoder error only as a fault of the drive (EMCY, torque off: --inject-drive-fault), and a
// faulty but plausible position is left to the estimator's residual test.
//
// Bus side of the unix test bus: binds PATH and accepts one master at a time (see
// libs/canopen/bus.h); when the master disconnects, enabled drives fault (communication) and
// the simulator waits for the next master, every drive sending its boot-up again.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "lcdr/canopen/bus.h"
#include "lcdr/config/config.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/physics/platform_sim.h"
#include "lcdr/sim_disturbance_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/simulator/emulated_drive.h"
#include "lcdr/simulator/simulator_node.h"

namespace lcdr::simulator {

/// A drive fault injected at a sim time (tests: "drive fault mid-run").
struct DriveFaultInjection {
  int winch = 0;                    ///< 0-based
  double at_s = 0.0;                ///< sim time
  std::uint16_t error_code = 0x2310;   ///< CiA 402: continuous over-current
};

/// Parses "WINCH:T[:CODE]" (WINCH 1-based, T sim seconds, CODE hex like 0x2310).
/// Throws std::invalid_argument naming the value.
DriveFaultInjection parseDriveFault(const std::string& text, int num_winches);

struct DriveSimOptions {
  std::string bus;   ///< unix:/PATH (listen) or socketcan:IF
  SimOptions sim;    ///< start pose, duration, disturbance (mode is not used: SYNC paces)
  std::optional<DriveFaultInjection> fault;
};

class DriveSimulatorNode {
 public:
  /// Throws std::invalid_argument for an unusable set-up (no drives section, ideal cables).
  DriveSimulatorNode(const config::LcdrConfig& config, const DriveSimOptions& options, lcmio::Node& node);
  ~DriveSimulatorNode();
  SimStats run();
  const physics::PlatformSim& physics() const { return sim_; }
  const std::deque<EmulatedDrive>& drives() const { return drives_; }

 private:
  // What the drives apply: brakes off only if all six are enabled; drum tensions G tau / r.
  struct Applied {
    std::int64_t offset_us = 0;   // since the last SYNC's reception
    bool enabled = false;
    Eigen::VectorXd tension_n;
  };
  Applied snapshot(std::int64_t offset_us) const;
  void apply(const Applied& a);
  void rebase();
  void advance(int substeps);   // runs sub-steps of the current period up to `substeps`
  void onSync();
  void onDisturbance(const sim_disturbance_t& msg);
  void publishTruth();
  void flush();
  void connectionLost();
  bool readBus();   // the frames waiting on the bus handled; true if the bus closed

  config::LcdrConfig config_;
  DriveSimOptions options_;
  lcmio::Node& node_;
  physics::PlatformSim sim_;
  std::deque<EmulatedDrive> drives_;
  std::vector<cia402::WinchScaling> scaling_;
  std::unique_ptr<canopen::UnixBusListener> listener_;
  std::unique_ptr<canopen::Bus> bus_;
  std::vector<canopen::Frame> out_;
  physics::ActuatorCommand command_;
  int fine_steps_ = 1;             // physics sub-steps per SYNC, stepped one by one
  std::int64_t fine_us_ = 1000;
  Applied base_;                   // in effect now
  int substeps_done_ = 0;          // of the current period
  std::optional<Disturbance> disturbance_;
  bool first_sync_ = true;
  bool fault_injected_ = false;
  std::int64_t step_utime_us_ = 0, control_period_us_ = 1000;
  std::int64_t last_sync_mono_ = 0;
  SimStats stats_;
  sim_truth_t truth_msg_{};
  // HEARTBEAT counters, looked up once (Counters keeps their addresses): the 1 kHz loop
  // and the per-frame paths only increment.
  struct CounterRefs {
    std::int64_t* steps;
    std::int64_t* syncs;
    std::int64_t* rx_frames;
    std::int64_t* tx_frames;
    std::int64_t* connections;
    std::int64_t* drive_faults;
    std::int64_t* rejected_disturbances;
  } counters_{};
};

}  // namespace lcdr::simulator
