// The drive gateway's CANopen side (no LCM here): the CANopen master of the six CiA 402
// drives of the LCDR winches.
//
// Start-up (startup()): NMT reset communication to all nodes, wait for every drive's boot-up
// (or heartbeat), then per drive by expedited SDO: modes of operation 0x6060 = 10 (cyclic
// synchronous torque) checked back on 0x6061, rated torque 0x6076 checked against the config,
// torque limit 0x6072, heartbeat producer time 0x1017, and the PDOs (CiA 301 §7.4.8: disable
// the PDO with bit 31 of its COB-ID, clear the count, write the entries, write the count,
// transmission type, enable):
//   RPDO1 0x200+n: controlword 0x6040 (16 bits), target torque 0x6071 (16);
//                  transmission type drives.rpdo_transmission_type (1 synchronous, 255 event-driven)
//   TPDO1 0x180+n: statusword 0x6041 (16), position actual 0x6064 (32), torque actual 0x6077 (16)
//   TPDO2 0x280+n: velocity actual 0x606C (32)
// The four TPDO objects are 12 bytes and a classic CAN frame carries 8, so "one TPDO per
// drive" of the issue is two here. Then NMT start (operational).
//
//   TPDO1, TPDO2:  transmission type 1 (synchronous, every SYNC)
// Cycle k (sendCycle(), at the control rate in real time): safety checks, one RPDO per drive
// (controlword from the CiA 402 master, target torque from the newest valid CABLE_CMD), then
// SYNC. The drives sample and answer their TPDOs on that SYNC. A synchronous RPDO is actuated
// at the next SYNC (CiA 301), so the torque answering sample k acts from SYNC k+1: one period
// more delay than the simulator's lockstep. With event-driven RPDOs (type 255) the gateway also
// sends the RPDOs as soon as a valid CABLE_CMD arrives (sendSetpointsNow()) and the drive
// actuates them on reception: the delay is the chain's latency (~0.3-0.5 ms here) but jitters
// (deploy/README.md, "Timing"; the default is 1). When all TPDOs of cycle k are in (handleFrame() returns
// true), state() holds the cycle's sample with utime = k * control period: the gateway's
// sensor clock counts SYNC periods from the first SYNC (so an emulated drive's sim time and the
// gateway's CABLE_STATE utime are the same numbers). CABLE_STATE.tension_n is the motor-current
// estimate of libs/cia402/scaling.h (torque actual, speed, and the acceleration from consecutive
// velocity samples).
//
// Safety, independent of the controller:
//   - every CABLE_CMD goes through the actuator contract (lcdr::actuator::ActuatorContract,
//     the same one the simulator uses): validation, command timing (the newest valid command
//     at sendCycle() k+1 is the one answering sample k, actuated from SYNC k+1), watchdog
//     (actuator.watchdog_ms: the last safe torques held, FAULT_WATCHDOG), and after
//     actuator.hold_grace_ms more the tension-controlled safe stop: the drives stay enabled
//     with the contract's stop tensions from the measured lengths and speeds (no quick stop:
//     locked drums would let the cables ring down to slack). Rejected commands are counted and
//     never reach a drive; the torque sent is finite and clipped to the drive's 0x6072 limit;
//   - a drive in fault (statusword or EMCY), a heartbeat missing for
//     drives.heartbeat_timeout_ms, or TPDOs missing for drives.tpdo_timeout_cycles SYNCs:
//     all drives quick stop (a drive that cannot hold torque cannot take part in a stop);
//   - a quick stop is latched: only a DISABLED command (CABLE_CMD or CONTROL_MODE) clears it;
//     DISABLED also sends a fault reset to faulted drives; a drive still in fault is never
//     enabled (HOLD/TRACK with a faulted drive latches the quick stop again).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lcdr/actuator/contract.h"
#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/canopen/bus.h"
#include "lcdr/canopen/frame.h"
#include "lcdr/cia402/cia402.h"
#include "lcdr/cia402/scaling.h"
#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"

namespace lcdr::drive_gateway {

/// Why the drives are quick-stopped.
enum class Latch { kNone, kDriveFault, kHeartbeat, kTpdoLost, kBusClosed };
const char* toString(Latch l);

/// The PDO mappings the gateway writes (and the emulated drives default to).
const std::vector<canopen::MappedObject>& rpdo1Mapping();
const std::vector<canopen::MappedObject>& tpdo1Mapping();
const std::vector<canopen::MappedObject>& tpdo2Mapping();

/// 0x6072 torque limit [per mille] of winch w: n_k t_max r / G, as a motor torque.
int torqueLimitPermille(const config::LcdrConfig& config, int winch);

struct DriveStatus {
  int node = 0;
  canopen::NmtState nmt = canopen::NmtState::kBootUp;
  bool booted = false;
  std::int64_t last_heartbeat_us = 0;
  std::uint16_t statusword = 0;
  cia402::State state = cia402::State::kNotReadyToSwitchOn;
  bool state_valid = false;
  std::int32_t position_counts = 0;
  std::int32_t velocity_counts_s = 0;
  bool have_velocity = false;
  double accel_mps2 = 0.0;                     // from consecutive velocity samples
  std::int16_t torque_permille = 0;
  bool got_tpdo1 = false, got_tpdo2 = false;   // this cycle
  bool ever_tpdo = false;
  int missed_cycles = 0;
  std::uint16_t emcy_code = 0;                 // last EMCY error code (0 = reset / none)
  std::int64_t emcy_count = 0;
  cia402::DriveMaster master;
  std::uint16_t controlword = 0;               // sent in the last RPDO
  std::int16_t target_permille = 0;            // sent in the last RPDO
  double setpoint_tension_n = 0.0;             // its tension setpoint (0: no torque sent)
  double period_setpoint_tension_n = 0.0;      // in force up to this cycle's SYNC: CABLE_STATE.setpoint_tension_n
};

struct GatewayCounters {
  std::int64_t cycles = 0, states_published = 0, incomplete_cycles = 0;
  std::int64_t accepted_cmds = 0, rejected_cmds = 0, missed_deadlines = 0;
  std::int64_t emcy = 0, quick_stops = 0, unknown_frames = 0, sdo_transfers = 0;
  std::int64_t nonzero_torque_while_stopped = 0;   // must stay 0: asserted by the tests
};

class DriveGateway {
 public:
  /// Throws std::invalid_argument if the config has no drives section or sizes differ.
  DriveGateway(const config::LcdrConfig& config, canopen::Bus& bus);

  /// Boot, SDO configuration, NMT start. `log` receives progress lines. Throws
  /// std::runtime_error (canopen::SdoError for SDO failures) naming the drive and object.
  void startup(const std::function<void(const std::string&)>& log);

  /// Offers a received CABLE_CMD at time now_us (the clock of sendCycle); false if rejected
  /// (see lastError()); lastDecision() says what the contract did with it.
  bool offerCommand(const cable_cmd_t& cmd, std::int64_t now_us);
  actuator::ActuatorContract::Decision lastDecision() const { return last_decision_; }
  const actuator::ActuatorContract& contract() const { return contract_; }
  /// An operator's DISABLED (CONTROL_MODE): drives disabled, quick-stop latch cleared.
  void requestDisable(const std::string& reason);

  /// One cycle at time now_us: checks, RPDOs, SYNC. Returns the cycle's utime.
  std::int64_t sendCycle(std::int64_t now_us);
  /// With event-driven RPDOs (drives.rpdo_transmission_type 255): sends the RPDOs with the
  /// newest setpoint now (call after a command was accepted); false if nothing was sent.
  bool sendSetpointsNow();
  /// Handles one received frame; true when it completed the current cycle's TPDOs.
  bool handleFrame(const canopen::Frame& f, std::int64_t now_us);
  /// True once the current cycle's TPDOs of every drive are in.
  bool cycleComplete() const;

  /// The current cycle's sample as CABLE_STATE (utime = cycle utime).
  void fillState(cable_state_t& state) const;

  Latch latch() const { return latch_; }
  const std::string& latchReason() const { return latch_reason_; }
  const std::string& lastError() const { return last_error_; }
  const std::vector<DriveStatus>& drives() const { return drives_; }
  const GatewayCounters& counters() const { return counters_; }
  std::int64_t cycleUtime() const { return cycle_utime_; }
  std::int64_t controlPeriodUs() const { return period_us_; }
  /// sensor_utime of the command whose torques the last sendCycle() put on the bus (-1: none).
  std::int64_t lastSentCommandSensorUtime() const { return sent_cmd_sensor_utime_; }
  bool holding() const { return contract_.state() == actuator::ActuatorContract::State::kHolding; }
  bool safeStop() const { return contract_.stopping(); }
  std::int8_t commandedMode() const { return contract_.applied().mode; }

 private:
  void sendRpdos(bool step_state_machine);
  void configureDrive(DriveStatus& d, int winch, const std::function<void(const std::string&)>& log);
  void latchStop(Latch why, const std::string& reason);
  void checkSafety(std::int64_t now_us);
  void onTpdo1(DriveStatus& d, const canopen::Frame& f);
  void onTpdo2(DriveStatus& d, const canopen::Frame& f);
  int driveIndex(int node) const;

  const config::LcdrConfig& config_;
  model::RobotModel model_;
  canopen::Bus& bus_;
  std::vector<cia402::WinchScaling> scaling_;
  std::vector<int> torque_limit_;
  std::vector<DriveStatus> drives_;
  std::int64_t period_us_ = 1000;
  std::int64_t cycle_index_ = -1, cycle_utime_ = 0;
  std::int64_t cycle_start_mono_ = 0;   // not used for logic; the caller's clock is now_us

  // Command path: the actuator contract.
  bool torqueControl() const { return contract_.following() || contract_.braking(); }
  actuator::ActuatorContract contract_;
  actuator::ActuatorContract::Decision last_decision_ = actuator::ActuatorContract::Decision::kAccepted;
  const actuator::Setpoint* sending_ = nullptr;   // what the RPDOs of this cycle carry
  Eigen::VectorXd measured_length_m_, measured_speed_mps_;
  std::int64_t sent_cmd_sensor_utime_ = -1;

  Latch latch_ = Latch::kNone;
  std::string latch_reason_, last_error_;
  GatewayCounters counters_;
  std::vector<std::uint32_t> scratch_;
};

}  // namespace lcdr::drive_gateway
