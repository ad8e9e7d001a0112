// One emulated CiA 402 servo drive on CANopen, as the simulator presents each winch in
// `lcdr-sim --drives canopen`: NMT slave, SDO server on its object dictionary, PDOs
// on SYNC with the mapping the master wrote (CiA 301 §7.4.8), heartbeat producer (0x1017),
// EMCY on faults, and the CiA 402 state machine of libs/cia402 with a real drive's behaviour:
// torque only in operation enabled (no skipping the state sequence), the torque limit 0x6072,
// quick stop (torque to zero, brake on, option code 6: stay in quick stop active), only mode
// 10 (cyclic synchronous torque) in 0x6060.
//
// Object dictionary (sizes in bytes): 0x1000 device type (4, ro, 0x00020192 = CiA 402 servo),
// 0x1001 error register (1, ro), 0x1017 heartbeat producer time (2, rw, ms),
// 0x1400/0x1600 RPDO1, 0x1800/0x1A00 TPDO1, 0x1801/0x1A01 TPDO2 (COB-ID u32, transmission
// type u8, up to 4 mapping entries u32), 0x603F error code (2, ro), 0x6040 controlword (2, rw,
// mappable), 0x6041 statusword (2, ro, mappable), 0x6060 modes of operation (1, rw),
// 0x6061 modes of operation display (1, ro), 0x6064 position actual (4, ro, mappable),
// 0x606C velocity actual (4, ro, mappable), 0x6071 target torque (2, rw, mappable),
// 0x6072 max torque (2, rw, per mille), 0x6076 rated torque (4, ro, mN m),
// 0x6077 torque actual (2, ro, mappable).
// Defaults after reset: the same PDO mapping the gateway writes (the CiA 402 predefined
// torque-mode mapping is drive specific anyway), PDOs valid, transmission type 1.
#pragma once

#include <cstdint>
#include <vector>

#include "lcdr/canopen/frame.h"
#include "lcdr/canopen/sdo.h"
#include "lcdr/cia402/cia402.h"
#include "lcdr/cia402/scaling.h"

namespace lcdr::simulator {

class EmulatedDrive {
 public:
  EmulatedDrive(int node, const cia402::WinchScaling& scaling);
  // Its SDO server and write hook refer to its own dictionary: not copyable or movable
  // (keep drives in a std::deque).
  EmulatedDrive(const EmulatedDrive&) = delete;
  EmulatedDrive& operator=(const EmulatedDrive&) = delete;

  /// Power on: boot-up message, pre-operational, state machine initialised.
  void boot(std::vector<canopen::Frame>& out);
  /// Any frame from the bus except SYNC (NMT, SDO, RPDO); answers go to `out`.
  void handleFrame(const canopen::Frame& f, std::vector<canopen::Frame>& out);
  /// SYNC: transmit the TPDOs with the sample (length [m], speed [m/s] of the winch), then
  /// actuate the RPDO received since the last SYNC (controlword, target torque) if RPDO1 is
  /// synchronous (0x1400:02 = 1..240); an event-driven RPDO1 (254, 255) is actuated on
  /// reception, in handleFrame().
  void onSync(double length_m, double speed_mps, std::vector<canopen::Frame>& out);
  /// Heartbeat producer: a heartbeat if 0x1017 ms passed since the last one.
  void heartbeatIfDue(std::int64_t now_us, std::vector<canopen::Frame>& out);
  /// A drive fault (e.g. 0x2310 over-current, 0x8100 communication): fault reaction, EMCY.
  void fault(std::uint16_t error_code, std::vector<canopen::Frame>& out);

  int node() const { return node_; }
  canopen::NmtState nmt() const { return nmt_; }
  cia402::State state() const { return sm_.state(); }
  bool torqueEnabled() const { return sm_.torqueEnabled(); }
  /// The motor torque applied now [N m] (0 unless operation enabled).
  double motorTorqueNm() const;
  std::int16_t torqueActualPermille() const { return torque_actual_; }
  const canopen::ObjectDictionary& od() const { return od_; }
  std::int64_t rpdosReceived() const { return rpdos_; }

 private:
  void actuate(std::vector<canopen::Frame>& out);
  void updateTorque();
  std::uint32_t onWrite(std::uint16_t index, std::uint8_t sub, std::uint32_t value);
  void resetCommunication();
  std::vector<canopen::MappedObject> mapping(std::uint16_t map_index) const;
  bool pdoValid(std::uint16_t comm_index) const;

  int node_;
  cia402::WinchScaling scaling_;
  canopen::ObjectDictionary od_;
  canopen::SdoServer sdo_;
  cia402::DriveStateMachine sm_;
  canopen::NmtState nmt_ = canopen::NmtState::kBootUp;
  bool rpdo_pending_ = false;
  std::uint16_t pending_cw_ = 0;
  std::int16_t pending_torque_ = 0;
  std::int16_t torque_actual_ = 0;
  std::int64_t last_heartbeat_us_ = 0;
  std::int64_t rpdos_ = 0;
  std::vector<std::uint32_t> scratch_;
};

}  // namespace lcdr::simulator
