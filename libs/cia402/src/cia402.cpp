#include "lcdr/cia402/cia402.h"

namespace lcdr::cia402 {

const char* toString(State s) {
  switch (s) {
    case State::kNotReadyToSwitchOn: return "not ready to switch on";
    case State::kSwitchOnDisabled: return "switch on disabled";
    case State::kReadyToSwitchOn: return "ready to switch on";
    case State::kSwitchedOn: return "switched on";
    case State::kOperationEnabled: return "operation enabled";
    case State::kQuickStopActive: return "quick stop active";
    case State::kFaultReactionActive: return "fault reaction active";
    case State::kFault: return "fault";
  }
  return "unknown";
}

bool decodeStatusword(std::uint16_t s, State& state) {
  const std::uint16_t m4f = s & 0x4F, m6f = s & 0x6F;
  if (m4f == 0x00) state = State::kNotReadyToSwitchOn;
  else if (m4f == 0x40) state = State::kSwitchOnDisabled;
  else if (m6f == 0x21) state = State::kReadyToSwitchOn;
  else if (m6f == 0x23) state = State::kSwitchedOn;
  else if (m6f == 0x27) state = State::kOperationEnabled;
  else if (m6f == 0x07) state = State::kQuickStopActive;
  else if (m4f == 0x0F) state = State::kFaultReactionActive;
  else if (m4f == 0x08) state = State::kFault;
  else return false;
  return true;
}

std::uint16_t statusBits(State s) {
  switch (s) {
    case State::kNotReadyToSwitchOn: return 0x00;
    case State::kSwitchOnDisabled: return 0x40;
    case State::kReadyToSwitchOn: return 0x21;
    case State::kSwitchedOn: return 0x23;
    case State::kOperationEnabled: return 0x27;
    case State::kQuickStopActive: return 0x07;
    case State::kFaultReactionActive: return 0x0F;
    case State::kFault: return 0x08;
  }
  return 0x00;
}

void DriveStateMachine::initialise() {
  if (state_ == State::kNotReadyToSwitchOn) state_ = State::kSwitchOnDisabled;   // transition 1
}

std::uint16_t DriveStateMachine::statusword() const {
  std::uint16_t s = statusBits(state_) | sw::kBitRemote;
  switch (state_) {
    case State::kReadyToSwitchOn: case State::kSwitchedOn: case State::kOperationEnabled:
    case State::kQuickStopActive: case State::kFaultReactionActive:
      s |= sw::kBitVoltageEnabled;
      break;
    default:
      break;
  }
  if (target_reached_) s |= sw::kBitTargetReached;
  if (internal_limit_) s |= sw::kBitInternalLimit;
  return s;
}

int DriveStateMachine::applyControlword(std::uint16_t c) {
  const bool reset_edge = (c & cw::kBitFaultReset) && !(last_cw_ & cw::kBitFaultReset);
  last_cw_ = c;
  const bool disable_voltage = (c & 0x02) == 0;
  const bool quick_stop = !disable_voltage && (c & 0x04) == 0;
  const bool shutdown = (c & 0x07) == 0x06;
  const bool switch_on = (c & 0x0F) == 0x07;   // also "disable operation"
  const bool enable_op = (c & 0x0F) == 0x0F;
  switch (state_) {
    case State::kNotReadyToSwitchOn:
    case State::kFaultReactionActive:
      return 0;
    case State::kSwitchOnDisabled:
      if (shutdown) { state_ = State::kReadyToSwitchOn; return 2; }
      return 0;
    case State::kReadyToSwitchOn:
      if (disable_voltage || quick_stop) { state_ = State::kSwitchOnDisabled; return 7; }
      if (switch_on) { state_ = State::kSwitchedOn; return 3; }
      if (enable_op) { state_ = State::kOperationEnabled; return 4; }   // 3 then 4 in one go
      return 0;
    case State::kSwitchedOn:
      if (disable_voltage || quick_stop) { state_ = State::kSwitchOnDisabled; return 10; }
      if (shutdown) { state_ = State::kReadyToSwitchOn; return 6; }
      if (enable_op) { state_ = State::kOperationEnabled; return 4; }
      return 0;
    case State::kOperationEnabled:
      if (disable_voltage) { state_ = State::kSwitchOnDisabled; return 9; }
      if (quick_stop) { state_ = State::kQuickStopActive; return 11; }
      if (shutdown) { state_ = State::kReadyToSwitchOn; return 8; }
      if (switch_on) { state_ = State::kSwitchedOn; return 5; }
      return 0;
    case State::kQuickStopActive:
      if (disable_voltage) { state_ = State::kSwitchOnDisabled; return 12; }
      if (enable_op) { state_ = State::kOperationEnabled; return 16; }
      return 0;
    case State::kFault:
      if (reset_edge && !cause_present_) {
        state_ = State::kSwitchOnDisabled;
        error_code_ = 0;
        return 15;
      }
      return 0;
  }
  return 0;
}

void DriveStateMachine::raiseFault(std::uint16_t error_code, bool cause_persists) {
  cause_present_ = cause_persists;
  error_code_ = error_code;
  if (state_ == State::kFault || state_ == State::kFaultReactionActive) return;
  state_ = State::kFaultReactionActive;   // transition 13
}

int DriveStateMachine::complete() {
  if (state_ == State::kFaultReactionActive) {
    state_ = State::kFault;   // transition 14: the reaction (torque off, brake on) is done
    return 14;
  }
  return 0;
}

std::uint16_t DriveMaster::next(State current, Target target, bool fault_reset_allowed) {
  std::uint16_t c = cw::kDisableVoltage;
  switch (current) {
    case State::kFault:
      // Never towards enabled from a fault; a reset only when the gateway's owner asked for
      // the disabled state (acknowledged the stop). Alternating 0x00 / 0x80 makes the edge.
      if (target == Target::kDisabled && fault_reset_allowed && !(last_cw_ & cw::kBitFaultReset)) c = cw::kFaultReset;
      break;
    case State::kFaultReactionActive:
    case State::kNotReadyToSwitchOn:
      break;
    case State::kSwitchOnDisabled:
      if (target == Target::kEnabled) c = cw::kShutdown;
      else if (target == Target::kQuickStop) c = cw::kQuickStop;
      break;
    case State::kReadyToSwitchOn:
      if (target == Target::kEnabled) c = cw::kSwitchOn;
      else if (target == Target::kQuickStop) c = cw::kQuickStop;
      break;
    case State::kSwitchedOn:
      if (target == Target::kEnabled) c = cw::kEnableOperation;
      else if (target == Target::kQuickStop) c = cw::kQuickStop;
      break;
    case State::kOperationEnabled:
      if (target == Target::kEnabled) c = cw::kEnableOperation;
      else if (target == Target::kQuickStop) c = cw::kQuickStop;
      break;
    case State::kQuickStopActive:
      // Stays in quick stop while asked; leaves only through switch on disabled (the full
      // enable sequence again), never straight back to operation enabled (transition 16).
      if (target == Target::kQuickStop) c = cw::kQuickStop;
      break;
  }
  last_cw_ = c;
  return c;
}

}  // namespace lcdr::cia402
