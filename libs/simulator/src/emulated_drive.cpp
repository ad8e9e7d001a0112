#include "lcdr/simulator/emulated_drive.h"

#include <algorithm>
#include <cmath>

namespace lcdr::simulator {
namespace {
using canopen::Access;
using canopen::Frame;
namespace sdo = canopen::sdo;

constexpr std::uint32_t kDeviceTypeServo = 0x00020192;   // CiA 402, servo drive
constexpr std::uint32_t kCobInvalid = 0x80000000u;

bool isMapIndex(std::uint16_t i) { return i == 0x1600 || i == 0x1A00 || i == 0x1A01; }
bool isCommIndex(std::uint16_t i) { return i == 0x1400 || i == 0x1800 || i == 0x1801; }
std::uint16_t commOf(std::uint16_t map) { return map == 0x1600 ? 0x1400 : map == 0x1A00 ? 0x1800 : 0x1801; }
}  // namespace

EmulatedDrive::EmulatedDrive(int node, const cia402::WinchScaling& scaling)
    : node_(node), scaling_(scaling), sdo_(node, od_) {
  od_.add(0x1000, 0, 4, kDeviceTypeServo, Access::kReadOnly);
  od_.add(0x1001, 0, 1, 0, Access::kReadOnly);
  od_.add(0x1017, 0, 2, 0, Access::kReadWrite);
  for (std::uint16_t comm : {0x1400, 0x1800, 0x1801}) {
    od_.add(comm, 0, 1, 2, Access::kReadOnly);
    od_.add(comm, 1, 4, 0, Access::kReadWrite);
    od_.add(comm, 2, 1, 1, Access::kReadWrite);
  }
  for (std::uint16_t map : {0x1600, 0x1A00, 0x1A01}) {
    od_.add(map, 0, 1, 0, Access::kReadWrite);
    for (std::uint8_t s = 1; s <= 4; ++s) od_.add(map, s, 4, 0, Access::kReadWrite);
  }
  od_.add(0x603F, 0, 2, 0, Access::kReadOnly);
  od_.add(0x6040, 0, 2, 0, Access::kReadWrite, true);
  od_.add(0x6041, 0, 2, 0, Access::kReadOnly, true);
  od_.add(0x6060, 0, 1, 0, Access::kReadWrite);
  od_.add(0x6061, 0, 1, 0, Access::kReadOnly);
  od_.add(0x6064, 0, 4, 0, Access::kReadOnly, true);
  od_.add(0x606C, 0, 4, 0, Access::kReadOnly, true);
  od_.add(0x6071, 0, 2, 0, Access::kReadWrite, true);
  od_.add(0x6072, 0, 2, 1000, Access::kReadWrite);
  od_.add(0x6076, 0, 4, static_cast<std::uint32_t>(std::lround(scaling.rated_torque_nm * 1000.0)), Access::kReadOnly);
  od_.add(0x6077, 0, 2, 0, Access::kReadOnly, true);
  od_.setWriteHook([this](std::uint16_t i, std::uint8_t s, std::uint32_t v) { return onWrite(i, s, v); });
  resetCommunication();
}

void EmulatedDrive::resetCommunication() {
  // Communication defaults (see the header): RPDO1 cw + target torque, TPDO1 sw + position +
  // torque, TPDO2 velocity, all valid and synchronous.
  const auto set = [&](std::uint16_t map, std::uint16_t comm, std::uint32_t cob, std::vector<std::uint32_t> entries) {
    od_.set(map, 0, static_cast<std::uint32_t>(entries.size()));
    for (std::size_t k = 0; k < 4; ++k) od_.set(map, static_cast<std::uint8_t>(k + 1), k < entries.size() ? entries[k] : 0);
    od_.set(comm, 1, cob + static_cast<std::uint32_t>(node_));
    od_.set(comm, 2, 1);
  };
  set(0x1600, 0x1400, canopen::cob::kRpdo1, {0x60400010, 0x60710010});
  set(0x1A00, 0x1800, canopen::cob::kTpdo1, {0x60410010, 0x60640020, 0x60770010});
  set(0x1A01, 0x1801, canopen::cob::kTpdo2, {0x606C0020});
}

std::uint32_t EmulatedDrive::onWrite(std::uint16_t index, std::uint8_t sub, std::uint32_t value) {
  if (index == 0x6060) {
    if (static_cast<std::int8_t>(value & 0xFF) != cia402::kModeCyclicSyncTorque) return sdo::kAbortValueRange;
    od_.set(0x6061, 0, value);   // the mode is taken at once
    return 0;
  }
  if (index == 0x6072 && value > 32767) return sdo::kAbortValueRange;
  if (index == 0x6040) {   // controlword by SDO acts at once
    sm_.applyControlword(static_cast<std::uint16_t>(value));
    return 0;
  }
  if (isMapIndex(index)) {
    // CiA 301: a mapping may change only while its PDO is invalid and its count is 0.
    if (!(od_.get(commOf(index), 1) & kCobInvalid)) return sdo::kAbortDeviceState;
    if (sub == 0) {
      if (value > 4) return sdo::kAbortValueRange;
      std::vector<canopen::MappedObject> m;
      for (std::uint8_t s = 1; s <= value; ++s) m.push_back(canopen::mappedObject(od_.get(index, s)));
      if (canopen::pdoLength(m) < 0) return sdo::kAbortPdoLength;
      return 0;
    }
    if (od_.get(index, 0) != 0) return sdo::kAbortDeviceState;
    const canopen::MappedObject m = canopen::mappedObject(value);
    const canopen::OdEntry* e = od_.find(m.index, m.sub);
    if (!e || !e->mappable || e->size * 8 != m.bits) return sdo::kAbortCannotMap;
    const bool rx = index == 0x1600;
    if (rx && e->access == Access::kReadOnly) return sdo::kAbortCannotMap;
    return 0;
  }
  if (isCommIndex(index) && sub == 2 && value == 0) return sdo::kAbortValueRange;   // acyclic: not supported
  if (isCommIndex(index) && sub == 1 && (value & 0x7FF) == 0) return sdo::kAbortValueRange;
  return 0;
}

void EmulatedDrive::boot(std::vector<Frame>& out) {
  sm_.initialise();
  nmt_ = canopen::NmtState::kPreOperational;
  out.push_back(canopen::heartbeatFrame(node_, canopen::NmtState::kBootUp));
}

std::vector<canopen::MappedObject> EmulatedDrive::mapping(std::uint16_t map_index) const {
  std::vector<canopen::MappedObject> m;
  const std::uint32_t n = od_.get(map_index, 0);
  for (std::uint8_t s = 1; s <= n && s <= 4; ++s) m.push_back(canopen::mappedObject(od_.get(map_index, s)));
  return m;
}

bool EmulatedDrive::pdoValid(std::uint16_t comm_index) const { return !(od_.get(comm_index, 1) & kCobInvalid); }

void EmulatedDrive::handleFrame(const Frame& f, std::vector<Frame>& out) {
  canopen::NmtCommand cmd;
  int target = 0;
  if (canopen::decodeNmt(f, cmd, target)) {
    if (target != 0 && target != node_) return;
    switch (cmd) {
      case canopen::NmtCommand::kStart: nmt_ = canopen::NmtState::kOperational; break;
      case canopen::NmtCommand::kStop: nmt_ = canopen::NmtState::kStopped; break;
      case canopen::NmtCommand::kEnterPreOperational: nmt_ = canopen::NmtState::kPreOperational; break;
      case canopen::NmtCommand::kResetNode:
        sm_ = cia402::DriveStateMachine();
        od_.set(0x6060, 0, 0);
        od_.set(0x6061, 0, 0);
        od_.set(0x1017, 0, 0);
        resetCommunication();
        boot(out);
        break;
      case canopen::NmtCommand::kResetCommunication:
        resetCommunication();
        nmt_ = canopen::NmtState::kPreOperational;
        out.push_back(canopen::heartbeatFrame(node_, canopen::NmtState::kBootUp));
        break;
    }
    return;
  }
  if (nmt_ == canopen::NmtState::kStopped) return;   // only NMT in stopped
  if (auto answer = sdo_.handle(f)) {
    out.push_back(*answer);
    return;
  }
  if (nmt_ == canopen::NmtState::kOperational && pdoValid(0x1400) &&
      canopen::cobId(f) == (od_.get(0x1400, 1) & 0x7FF)) {
    const auto m = mapping(0x1600);
    if (!canopen::unpackPdo(f, m, scratch_)) return;   // wrong length: ignored (a real drive would EMCY 0x8210)
    for (std::size_t i = 0; i < m.size(); ++i) {
      if (m[i].index == 0x6040) pending_cw_ = static_cast<std::uint16_t>(scratch_[i]);
      if (m[i].index == 0x6071) pending_torque_ = static_cast<std::int16_t>(static_cast<std::uint16_t>(scratch_[i]));
    }
    ++rpdos_;
    if (od_.get(0x1400, 2) >= 254) {
      actuate(out);   // event-driven RPDO: actuated on reception (CiA 301 transmission type 254/255)
    } else {
      rpdo_pending_ = true;   // synchronous: actuated at the next SYNC
    }
  }
}

void EmulatedDrive::actuate(std::vector<Frame>& out) {
  od_.set(0x6040, 0, pending_cw_);
  od_.set(0x6071, 0, static_cast<std::uint16_t>(pending_torque_));
  if (sm_.applyControlword(pending_cw_) == 15) {
    // Fault reset: the error is gone; EMCY error code 0x0000 tells the master (CiA 301).
    od_.set(0x1001, 0, 0);
    canopen::Emcy e;
    e.node = node_;
    out.push_back(canopen::emcyFrame(e));
  }
  updateTorque();
}

void EmulatedDrive::updateTorque() {
  sm_.complete();
  if (sm_.torqueEnabled()) {
    const int limit = static_cast<int>(od_.get(0x6072, 0));
    const int target = static_cast<std::int16_t>(static_cast<std::uint16_t>(od_.get(0x6071, 0)));
    const int applied = std::clamp(target, -limit, limit);
    sm_.setInternalLimit(applied != target);
    torque_actual_ = static_cast<std::int16_t>(applied);
  } else {
    sm_.setInternalLimit(false);
    torque_actual_ = 0;   // no torque outside operation enabled; the brake holds
  }
}

void EmulatedDrive::onSync(double length_m, double speed_mps, std::vector<Frame>& out) {
  if (nmt_ != canopen::NmtState::kOperational) return;
  // 1. Sample and transmit (synchronous TPDOs, transmission type 1).
  od_.set(0x6041, 0, sm_.statusword());
  od_.set(0x6064, 0, static_cast<std::uint32_t>(cia402::lengthToCounts(scaling_, length_m)));
  od_.set(0x606C, 0, static_cast<std::uint32_t>(cia402::speedToCountsPerSecond(scaling_, speed_mps)));
  od_.set(0x6077, 0, static_cast<std::uint16_t>(torque_actual_));
  od_.set(0x603F, 0, sm_.errorCode());
  for (const auto& [comm, map] : {std::pair<std::uint16_t, std::uint16_t>{0x1800, 0x1A00}, {0x1801, 0x1A01}}) {
    if (!pdoValid(comm)) continue;
    const auto m = mapping(map);
    scratch_.resize(m.size());
    for (std::size_t i = 0; i < m.size(); ++i) scratch_[i] = od_.get(m[i].index, m[i].sub);
    out.push_back(canopen::packPdo(od_.get(comm, 1) & 0x7FF, m, scratch_));
  }
  // 2. Actuate what a synchronous RPDO brought since the last SYNC.
  if (rpdo_pending_) {
    rpdo_pending_ = false;
    actuate(out);
  } else {
    updateTorque();
  }
}

void EmulatedDrive::heartbeatIfDue(std::int64_t now_us, std::vector<Frame>& out) {
  const std::uint32_t period_ms = od_.get(0x1017, 0);
  if (period_ms == 0 || nmt_ == canopen::NmtState::kBootUp) return;
  if (now_us - last_heartbeat_us_ < static_cast<std::int64_t>(period_ms) * 1000) return;
  last_heartbeat_us_ = now_us;
  out.push_back(canopen::heartbeatFrame(node_, nmt_));
}

void EmulatedDrive::fault(std::uint16_t error_code, std::vector<Frame>& out) {
  if (sm_.state() == cia402::State::kFault || sm_.state() == cia402::State::kFaultReactionActive) return;
  sm_.raiseFault(error_code);
  torque_actual_ = 0;
  rpdo_pending_ = false;
  od_.set(0x1001, 0, 0x01);   // generic error
  od_.set(0x603F, 0, error_code);
  if (nmt_ == canopen::NmtState::kOperational || nmt_ == canopen::NmtState::kPreOperational) {
    canopen::Emcy e;
    e.node = node_;
    e.error_code = error_code;
    e.error_register = 0x01;
    out.push_back(canopen::emcyFrame(e));
  }
}

double EmulatedDrive::motorTorqueNm() const { return cia402::permilleToTorqueNm(scaling_, torque_actual_); }

}  // namespace lcdr::simulator
