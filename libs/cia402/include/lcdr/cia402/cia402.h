// CiA 402 (IEC 61800-7-201) power drive state machine: the statusword/controlword encoding,
// the drive side (what an emulated drive does with a controlword) and the master side (which
// controlword moves a drive towards the state the gateway wants).
//
// States and statusword patterns (CiA 402 §6.2, Table 30; x = don't care):
//   Not ready to switch on   sw & 0x4F == 0x00      Switch on disabled    sw & 0x4F == 0x40
//   Ready to switch on       sw & 0x6F == 0x21      Switched on           sw & 0x6F == 0x23
//   Operation enabled        sw & 0x6F == 0x27      Quick stop active     sw & 0x6F == 0x07
//   Fault reaction active    sw & 0x4F == 0x0F      Fault                 sw & 0x4F == 0x08
// Statusword bits: 0 ready to switch on, 1 switched on, 2 operation enabled, 3 fault,
// 4 voltage enabled, 5 quick stop (active low), 6 switch on disabled, 7 warning, 9 remote,
// 10 target reached, 11 internal limit active.
//
// Controlword commands (bits 7 fault reset, 3 enable operation, 2 quick stop (active low),
// 1 enable voltage, 0 switch on; CiA 402 Table 28):
//   Shutdown 0x06 (0xxx x110)        transitions 2, 6, 8
//   Switch on 0x07 (0xxx 0111)       transition 3 (and 5 = disable operation from OE)
//   Enable operation 0x0F (0xxx 1111) transitions 4, 16 (and 3+4 from ready to switch on)
//   Disable voltage 0x00 (0xxx xx0x) transitions 7, 9, 10, 12
//   Quick stop 0x02 (0xxx x01x)      transitions 7, 10, 11
//   Fault reset 0x80 (rising edge of bit 7) transition 15
// Transitions (numbers of CiA 402 Figure 25): 0 start -> not ready; 1 not ready -> switch on
// disabled (initialisation done); 13 any -> fault reaction active (fault); 14 fault reaction
// active -> fault (reaction done).
#pragma once

#include <cstdint>

namespace lcdr::cia402 {

enum class State : std::int8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
};

const char* toString(State s);

namespace cw {
inline constexpr std::uint16_t kShutdown = 0x0006;
inline constexpr std::uint16_t kSwitchOn = 0x0007;
inline constexpr std::uint16_t kDisableOperation = 0x0007;
inline constexpr std::uint16_t kEnableOperation = 0x000F;
inline constexpr std::uint16_t kDisableVoltage = 0x0000;
inline constexpr std::uint16_t kQuickStop = 0x0002;
inline constexpr std::uint16_t kFaultReset = 0x0080;
inline constexpr std::uint16_t kBitFaultReset = 0x0080;
}  // namespace cw

namespace sw {
inline constexpr std::uint16_t kBitFault = 0x0008;
inline constexpr std::uint16_t kBitVoltageEnabled = 0x0010;
inline constexpr std::uint16_t kBitWarning = 0x0080;
inline constexpr std::uint16_t kBitRemote = 0x0200;
inline constexpr std::uint16_t kBitTargetReached = 0x0400;
inline constexpr std::uint16_t kBitInternalLimit = 0x0800;
}  // namespace sw

/// Decodes the state from a statusword with the masks above; false for a pattern that is no
/// state (e.g. 0x0001: ready to switch on without switch-on-disabled and quick-stop bits).
bool decodeStatusword(std::uint16_t statusword, State& state);

/// The state bits of the statusword (the 0x4F/0x6F part) for a state; add the others.
std::uint16_t statusBits(State s);

/// Modes of operation 0x6060 / display 0x6061 (the one the gateway uses).
inline constexpr std::int8_t kModeCyclicSyncTorque = 10;

/// The drive side: CiA 402 Figure 25 for one drive.
class DriveStateMachine {
 public:
  /// Transition 0 happened (power on): not ready to switch on; initialise() does 1.
  void initialise();
  /// Applies a controlword (received in an RPDO or by SDO). Returns the CiA 402 transition
  /// number taken, 0 if none. Fault reset needs a 0 -> 1 edge of bit 7 and leaves Fault only
  /// if no fault cause is present.
  int applyControlword(std::uint16_t controlword);
  /// A fault (transition 13) with CiA 402 error code (0x603F), e.g. 0x2310 over-current.
  /// The fault reaction completes on the next complete() (transition 14).
  void raiseFault(std::uint16_t error_code, bool cause_persists = false);
  /// The cause of the fault went away (a later fault reset can succeed).
  void clearFaultCause() { cause_present_ = false; }
  /// Completes automatic transitions (14: fault reaction done). Returns the transition or 0.
  int complete();

  State state() const { return state_; }
  std::uint16_t statusword() const;
  std::uint16_t errorCode() const { return error_code_; }
  /// Torque is applied only in operation enabled; quick stop active ramps to zero torque and
  /// holds with the brake (quick stop option code 6: stay in quick stop active).
  bool torqueEnabled() const { return state_ == State::kOperationEnabled; }
  void setTargetReached(bool v) { target_reached_ = v; }
  void setInternalLimit(bool v) { internal_limit_ = v; }

 private:
  State state_ = State::kNotReadyToSwitchOn;
  std::uint16_t last_cw_ = 0;
  std::uint16_t error_code_ = 0;
  bool cause_present_ = false;
  bool target_reached_ = false, internal_limit_ = false;
};

/// What the gateway wants from a drive.
enum class Target : std::int8_t {
  kDisabled,    ///< switch on disabled (voltage off, brake on)
  kEnabled,     ///< operation enabled (torque control)
  kQuickStop,   ///< quick stop active, or switch on disabled where quick stop does not apply
};

/// The master side: one controlword per cycle that moves the drive one transition towards the
/// target. A drive in Fault (or fault reaction active) is never enabled: with kEnabled or
/// kQuickStop it gets disable voltage; only kDisabled with fault_reset_allowed sends a fault
/// reset (0x80 after a 0x00, a rising edge of bit 7, transition 15).
class DriveMaster {
 public:
  std::uint16_t next(State current, Target target, bool fault_reset_allowed);
  std::uint16_t lastControlword() const { return last_cw_; }

 private:
  std::uint16_t last_cw_ = cw::kDisableVoltage;
};

}  // namespace lcdr::cia402
