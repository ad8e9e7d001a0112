#include "lcdr/drive_gateway/drive_gateway.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "lcdr/canopen/sdo.h"
#include "lcdr/lcmio/node.h"

namespace lcdr::drive_gateway {
namespace {

using canopen::Frame;

std::string hex(std::uint32_t v, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%0*X", digits, v);
  return buf;
}

std::int8_t driveStateCode(const DriveStatus& d) {
  if (!d.state_valid) return cable_state_t::DRIVE_NONE;
  switch (d.state) {
    case cia402::State::kNotReadyToSwitchOn: return cable_state_t::DRIVE_NOT_READY_TO_SWITCH_ON;
    case cia402::State::kSwitchOnDisabled: return cable_state_t::DRIVE_SWITCH_ON_DISABLED;
    case cia402::State::kReadyToSwitchOn: return cable_state_t::DRIVE_READY_TO_SWITCH_ON;
    case cia402::State::kSwitchedOn: return cable_state_t::DRIVE_SWITCHED_ON;
    case cia402::State::kOperationEnabled: return cable_state_t::DRIVE_OPERATION_ENABLED;
    case cia402::State::kQuickStopActive: return cable_state_t::DRIVE_QUICK_STOP_ACTIVE;
    case cia402::State::kFaultReactionActive: return cable_state_t::DRIVE_FAULT_REACTION_ACTIVE;
    case cia402::State::kFault: return cable_state_t::DRIVE_FAULT;
  }
  return cable_state_t::DRIVE_NONE;
}

bool driveFaulted(const DriveStatus& d) {
  return (d.state_valid && (d.state == cia402::State::kFault || d.state == cia402::State::kFaultReactionActive)) ||
         d.emcy_code != 0;
}

}  // namespace

const char* toString(Latch l) {
  switch (l) {
    case Latch::kNone: return "none";
    case Latch::kDriveFault: return "drive fault";
    case Latch::kHeartbeat: return "heartbeat lost";
    case Latch::kTpdoLost: return "TPDO lost";
    case Latch::kBusClosed: return "bus closed";
  }
  return "unknown";
}

const std::vector<canopen::MappedObject>& rpdo1Mapping() {
  static const std::vector<canopen::MappedObject> m = {{0x6040, 0, 16}, {0x6071, 0, 16}};
  return m;
}
const std::vector<canopen::MappedObject>& tpdo1Mapping() {
  static const std::vector<canopen::MappedObject> m = {{0x6041, 0, 16}, {0x6064, 0, 32}, {0x6077, 0, 16}};
  return m;
}
const std::vector<canopen::MappedObject>& tpdo2Mapping() {
  static const std::vector<canopen::MappedObject> m = {{0x606C, 0, 32}};
  return m;
}

int torqueLimitPermille(const config::LcdrConfig& config, int winch) {
  int cables = 0;
  for (const auto& c : config.robot.cables) cables += c.winch == winch ? 1 : 0;
  const auto& wc = config.robot.winches[static_cast<std::size_t>(winch)];
  const double motor_nm = cables * config.limits.t_max_n * wc.drum_radius_m / config.drives.gear_ratio;
  const double pm = std::ceil(motor_nm / config.drives.rated_torque_nm * 1000.0);
  return static_cast<int>(std::min(pm, 32767.0));
}

DriveGateway::DriveGateway(const config::LcdrConfig& config, canopen::Bus& bus)
    : config_(config),
      model_(config.robot),
      bus_(bus),
      scaling_(cia402::winchScalings(config)),
      contract_(config, model_) {
  if (!config.drives.present) {
    throw std::invalid_argument(config.source + ": the drive gateway needs a drives: section");
  }
  const int n_w = model_.numWinches();
  if (static_cast<int>(config.drives.node_ids.size()) != n_w) {
    throw std::invalid_argument("drives.node_ids has " + std::to_string(config.drives.node_ids.size()) +
                                " entries, the robot has " + std::to_string(n_w) + " winches");
  }
  for (int w = 0; w < n_w; ++w) {
    DriveStatus d;
    d.node = config.drives.node_ids[static_cast<std::size_t>(w)];
    drives_.push_back(d);
    torque_limit_.push_back(torqueLimitPermille(config, w));
  }
  period_us_ = static_cast<std::int64_t>(std::llround(1e6 / config.rates.control_rate_hz));
  measured_length_m_.setZero(n_w);
  measured_speed_mps_.setZero(n_w);
}

int DriveGateway::driveIndex(int node) const {
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    if (drives_[i].node == node) return static_cast<int>(i);
  }
  return -1;
}

void DriveGateway::startup(const std::function<void(const std::string&)>& log) {
  // NMT reset communication: every drive answers with its boot-up message (CiA 301 §7.2.8.3.2.1).
  if (!bus_.write(canopen::nmtFrame(canopen::NmtCommand::kResetCommunication, 0))) {
    throw std::runtime_error("cannot write to " + bus_.name());
  }
  const std::int64_t give_up = lcmio::monotonicUtime() + static_cast<std::int64_t>(config_.drives.boot_timeout_ms * 1e3);
  for (;;) {
    bool all = true;
    for (const DriveStatus& d : drives_) all = all && d.booted;
    if (all) break;
    const std::int64_t left = give_up - lcmio::monotonicUtime();
    if (left <= 0 || lcmio::stopRequested()) {
      std::string missing;
      for (const DriveStatus& d : drives_) {
        if (!d.booted) missing += (missing.empty() ? "" : ", ") + std::to_string(d.node);
      }
      throw std::runtime_error("no boot-up or heartbeat from drive node(s) " + missing + " on " + bus_.name() +
                               " within drives.boot_timeout_ms = " + std::to_string(config_.drives.boot_timeout_ms));
    }
    Frame f;
    const canopen::Bus::ReadResult r = bus_.read(f, left);
    if (r == canopen::Bus::kClosed) throw std::runtime_error(bus_.name() + " closed during boot-up");
    if (r == canopen::Bus::kFrame) handleFrame(f, lcmio::monotonicUtime());
  }
  log("all " + std::to_string(drives_.size()) + " drives booted; configuring by SDO");
  for (std::size_t w = 0; w < drives_.size(); ++w) configureDrive(drives_[w], static_cast<int>(w), log);
  bus_.write(canopen::nmtFrame(canopen::NmtCommand::kStart, 0));
  const std::int64_t now = lcmio::monotonicUtime();
  for (DriveStatus& d : drives_) {
    d.last_heartbeat_us = now;   // the heartbeat consumer starts now
    d.nmt = canopen::NmtState::kOperational;   // NMT start is unconfirmed: the next heartbeat says otherwise
  }
  log("NMT start sent: drives operational, SYNC at " + std::to_string(1e6 / static_cast<double>(period_us_)) + " Hz");
}

void DriveGateway::configureDrive(DriveStatus& d, int winch, const std::function<void(const std::string&)>& log) {
  canopen::SdoClient sdo(bus_, static_cast<int>(config_.drives.sdo_timeout_ms),
                         [this](const Frame& f) { handleFrame(f, lcmio::monotonicUtime()); });
  const int n = d.node;
  const auto dl = [&](std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size) {
    sdo.download(n, index, sub, value, size);
    ++counters_.sdo_transfers;
  };
  const auto mapPdo = [&](std::uint16_t comm, std::uint16_t map, std::uint32_t cob,
                          const std::vector<canopen::MappedObject>& objects, std::uint32_t type) {
    dl(comm, 1, 0x80000000u | cob, 4);   // PDO invalid while its mapping changes
    dl(map, 0, 0, 1);
    for (std::size_t i = 0; i < objects.size(); ++i) {
      dl(map, static_cast<std::uint8_t>(i + 1), canopen::mappingEntry(objects[i]), 4);
    }
    dl(map, 0, static_cast<std::uint32_t>(objects.size()), 1);
    dl(comm, 2, type, 1);                // transmission type: 1 synchronous (every SYNC), 255 event-driven
    dl(comm, 1, cob, 4);                 // valid
  };
  const std::uint32_t device_type = sdo.upload(n, 0x1000, 0);
  if ((device_type & 0xFFFF) != 402) {
    throw std::runtime_error("drive node " + std::to_string(n) + ": device type 0x1000 = " + hex(device_type, 8) +
                             " is not a CiA 402 drive");
  }
  dl(0x6060, 0, static_cast<std::uint8_t>(cia402::kModeCyclicSyncTorque), 1);
  const std::uint32_t rated_mnm = sdo.upload(n, 0x6076, 0);
  const long expect_mnm = std::lround(config_.drives.rated_torque_nm * 1000.0);
  if (static_cast<long>(rated_mnm) != expect_mnm) {
    throw std::runtime_error("drive node " + std::to_string(n) + ": rated torque 0x6076 = " + std::to_string(rated_mnm) +
                             " mN m, but drives.rated_torque_nm = " + std::to_string(config_.drives.rated_torque_nm));
  }
  dl(0x6072, 0, static_cast<std::uint32_t>(torque_limit_[static_cast<std::size_t>(winch)]), 2);
  dl(0x1017, 0, static_cast<std::uint32_t>(config_.drives.heartbeat_producer_ms), 2);
  mapPdo(0x1400, 0x1600, canopen::cob::kRpdo1 + static_cast<std::uint32_t>(n), rpdo1Mapping(),
         static_cast<std::uint32_t>(config_.drives.rpdo_transmission_type));
  mapPdo(0x1800, 0x1A00, canopen::cob::kTpdo1 + static_cast<std::uint32_t>(n), tpdo1Mapping(), 1);
  mapPdo(0x1801, 0x1A01, canopen::cob::kTpdo2 + static_cast<std::uint32_t>(n), tpdo2Mapping(), 1);
  const auto mode = static_cast<std::int8_t>(sdo.upload(n, 0x6061, 0) & 0xFF);
  if (mode != cia402::kModeCyclicSyncTorque) {
    throw std::runtime_error("drive node " + std::to_string(n) + ": modes of operation display 0x6061 = " +
                             std::to_string(mode) + " after writing 10 (cyclic synchronous torque) to 0x6060");
  }
  log("drive node " + std::to_string(n) + " (winch " + std::to_string(winch + 1) +
      "): mode 10, torque limit " + std::to_string(torque_limit_[static_cast<std::size_t>(winch)]) +
      " per mille, heartbeat " + std::to_string(static_cast<int>(config_.drives.heartbeat_producer_ms)) + " ms, PDOs mapped");
}

bool DriveGateway::offerCommand(const cable_cmd_t& cmd, std::int64_t now_us) {
  last_decision_ = contract_.offer(cmd, now_us);
  if (last_decision_ == actuator::ActuatorContract::Decision::kRejected) {
    ++counters_.rejected_cmds;
    last_error_ = contract_.lastRejection();
    return false;
  }
  ++counters_.accepted_cmds;
  if (cmd.mode == cable_cmd_t::MODE_DISABLED) latch_ = Latch::kNone;   // DISABLED acknowledges a quick stop
  return true;
}

void DriveGateway::requestDisable(const std::string& reason) {
  contract_.operatorDisable();
  latch_ = Latch::kNone;
  last_error_ = "disabled: " + reason;
}

void DriveGateway::latchStop(Latch why, const std::string& reason) {
  if (latch_ != Latch::kNone) return;
  latch_ = why;
  latch_reason_ = reason;
  last_error_ = "quick stop of all drives: " + reason;
  ++counters_.quick_stops;
}

void DriveGateway::checkSafety(std::int64_t now_us) {
  const bool active = torqueControl();
  if (bus_.closed()) latchStop(Latch::kBusClosed, bus_.name() + " closed");
  if (contract_.stopping() && last_error_.rfind("actuator safe stop", 0) != 0) {
    last_error_ = "actuator safe stop: no valid CABLE_CMD (latched: a HOLD for the current sample resumes)";
  }
  for (DriveStatus& d : drives_) {
    const bool hb_lost = (now_us - d.last_heartbeat_us) * 1e-3 > config_.drives.heartbeat_timeout_ms;
    const bool tpdo_lost = d.missed_cycles >= config_.drives.tpdo_timeout_cycles;
    if (!active) continue;
    if (driveFaulted(d)) {
      latchStop(Latch::kDriveFault, "drive node " + std::to_string(d.node) + " reports a fault (state " +
                                        cia402::toString(d.state) + ", EMCY " + hex(d.emcy_code, 4) + ")");
    } else if (hb_lost) {
      latchStop(Latch::kHeartbeat, "no heartbeat from drive node " + std::to_string(d.node) + " for " +
                                       std::to_string(config_.drives.heartbeat_timeout_ms) + " ms");
    } else if (tpdo_lost) {
      latchStop(Latch::kTpdoLost, "no TPDO from drive node " + std::to_string(d.node) + " for " +
                                      std::to_string(d.missed_cycles) + " SYNC cycles");
    } else if (d.nmt != canopen::NmtState::kOperational) {
      latchStop(Latch::kTpdoLost, "drive node " + std::to_string(d.node) + " left NMT operational (" +
                                      canopen::toString(d.nmt) + ")");
    }
  }
}

std::int64_t DriveGateway::sendCycle(std::int64_t now_us) {
  if (cycle_index_ >= 0) {
    if (!cycleComplete()) ++counters_.incomplete_cycles;
    for (DriveStatus& d : drives_) {
      if (d.got_tpdo1 && d.got_tpdo2) d.missed_cycles = 0;
      else ++d.missed_cycles;
    }
  }
  // Boundary k+1: the newest valid command (the answer to sample k) for the next period.
  if (cycle_index_ >= 0) contract_.latch(now_us);
  counters_.missed_deadlines = contract_.missedSteps();
  checkSafety(now_us);
  ++cycle_index_;
  cycle_utime_ = cycle_index_ * period_us_;
  contract_.sampleTaken(cycle_utime_);   // the drives sample at this cycle's SYNC
  for (DriveStatus& d : drives_) {
    d.got_tpdo1 = d.got_tpdo2 = false;
    // This cycle's sample ends the period the last RPDO governed (the last one sent in it,
    // when event-driven RPDOs changed it mid-period).
    d.period_setpoint_tension_n = d.setpoint_tension_n;
  }

  sending_ = nullptr;
  if (contract_.following()) sending_ = &contract_.applied();
  if (contract_.braking()) {
    for (std::size_t w = 0; w < drives_.size(); ++w) {
      measured_length_m_[static_cast<Eigen::Index>(w)] = cia402::countsToLengthM(scaling_[w], drives_[w].position_counts);
      measured_speed_mps_[static_cast<Eigen::Index>(w)] =
          cia402::countsPerSecondToSpeedMps(scaling_[w], drives_[w].velocity_counts_s);
    }
    sending_ = &contract_.stopSetpoint(measured_length_m_, measured_speed_mps_);
  }
  sendRpdos(true);
  bus_.write(canopen::syncFrame());
  ++counters_.cycles;
  return cycle_utime_;
}

bool DriveGateway::sendSetpointsNow() {
  if (config_.drives.rpdo_transmission_type != 255 || cycle_index_ < 0) return false;
  // Event-driven RPDOs act on reception: the accepted command goes out at once (the one
  // documented exception to the contract's step timing, deploy/README.md "Timing").
  if (latch_ != Latch::kNone || !contract_.following() || !contract_.newest()) return false;
  sending_ = contract_.newest();
  sendRpdos(false);
  return true;
}

void DriveGateway::sendRpdos(bool step_state_machine) {
  cia402::Target target = cia402::Target::kDisabled;
  if (latch_ != Latch::kNone) target = cia402::Target::kQuickStop;
  else if (torqueControl() && sending_) target = cia402::Target::kEnabled;
  const bool reset_allowed = target == cia402::Target::kDisabled;

  for (std::size_t w = 0; w < drives_.size(); ++w) {
    DriveStatus& d = drives_[w];
    // Between SYNCs (event-driven RPDO) the controlword of the cycle is repeated: the state
    // machine moves once per cycle, when the new statusword is known.
    const std::uint16_t controlword = step_state_machine ? d.master.next(d.state, target, reset_allowed) : d.controlword;
    std::int16_t torque = 0;
    double setpoint_n = 0.0;
    if (target == cia402::Target::kEnabled && !driveFaulted(d)) {
      const auto i = static_cast<Eigen::Index>(w);
      const double tau = cia402::motorTorqueNm(scaling_[w], sending_->winch_tension_n[i], sending_->winch_speed_ff_mps[i],
                                               sending_->winch_accel_ff_mps2[i]);
      if (!cia402::torqueToPermille(scaling_[w], tau, torque_limit_[w], torque)) torque = 0;
      // The tension the drive is asked for, as its torque quantum leaves it.
      if (torque != 0) {
        const double tau_sent = cia402::permilleToTorqueNm(scaling_[w], torque);
        setpoint_n = std::max(0.0, cia402::tensionFromMotorTorque(scaling_[w], tau_sent, sending_->winch_speed_ff_mps[i],
                                                                  sending_->winch_accel_ff_mps2[i]));
      }
    }
    d.setpoint_tension_n = setpoint_n;
    if (latch_ != Latch::kNone && torque != 0) ++counters_.nonzero_torque_while_stopped;
    d.controlword = controlword;
    d.target_permille = torque;
    bus_.write(canopen::packPdo(canopen::cob::kRpdo1 + static_cast<std::uint32_t>(d.node), rpdo1Mapping(),
                                {controlword, static_cast<std::uint16_t>(torque)}));
  }
  sent_cmd_sensor_utime_ =
      target == cia402::Target::kEnabled && !contract_.stopping() && sending_ ? sending_->sensor_utime : -1;
}

void DriveGateway::onTpdo1(DriveStatus& d, const Frame& f) {
  if (!canopen::unpackPdo(f, tpdo1Mapping(), scratch_)) {
    ++counters_.unknown_frames;
    return;
  }
  d.statusword = static_cast<std::uint16_t>(scratch_[0]);
  d.state_valid = cia402::decodeStatusword(d.statusword, d.state);
  d.position_counts = static_cast<std::int32_t>(scratch_[1]);
  d.torque_permille = static_cast<std::int16_t>(static_cast<std::uint16_t>(scratch_[2]));
  d.got_tpdo1 = true;
  d.ever_tpdo = true;
}

void DriveGateway::onTpdo2(DriveStatus& d, const Frame& f) {
  if (!canopen::unpackPdo(f, tpdo2Mapping(), scratch_)) {
    ++counters_.unknown_frames;
    return;
  }
  const std::int32_t v = static_cast<std::int32_t>(scratch_[0]);
  // Mean cable acceleration over the last period, from consecutive velocity samples.
  d.accel_mps2 = d.have_velocity && d.missed_cycles == 0
                     ? cia402::countsPerSecondToSpeedMps(scaling_[static_cast<std::size_t>(&d - drives_.data())],
                                                         v - d.velocity_counts_s) / (period_us_ * 1e-6)
                     : 0.0;
  d.velocity_counts_s = v;
  d.have_velocity = true;
  d.got_tpdo2 = true;
}

bool DriveGateway::cycleComplete() const {
  for (const DriveStatus& d : drives_) {
    if (!d.got_tpdo1 || !d.got_tpdo2) return false;
  }
  return cycle_index_ >= 0;
}

bool DriveGateway::handleFrame(const Frame& f, std::int64_t now_us) {
  const int idx = driveIndex(canopen::nodeOf(f));
  int node = 0;
  canopen::NmtState nmt;
  if (canopen::decodeHeartbeat(f, node, nmt)) {
    if (idx >= 0) {
      DriveStatus& d = drives_[static_cast<std::size_t>(idx)];
      d.last_heartbeat_us = now_us;
      d.nmt = nmt;
      d.booted = true;
    }
    return false;
  }
  canopen::Emcy e;
  if (canopen::decodeEmcy(f, e)) {
    if (idx >= 0) {
      DriveStatus& d = drives_[static_cast<std::size_t>(idx)];
      d.emcy_code = e.error_code;
      ++d.emcy_count;
      ++counters_.emcy;
      last_error_ = "EMCY from drive node " + std::to_string(d.node) + ": error code " + hex(e.error_code, 4) +
                    ", register " + hex(e.error_register, 2);
    }
    return false;
  }
  const std::uint32_t fc = canopen::functionCode(f);
  if (idx >= 0 && (fc == canopen::cob::kTpdo1 || fc == canopen::cob::kTpdo2)) {
    const bool before = cycleComplete();
    DriveStatus& d = drives_[static_cast<std::size_t>(idx)];
    if (fc == canopen::cob::kTpdo1) onTpdo1(d, f);
    else onTpdo2(d, f);
    return !before && cycleComplete();
  }
  if (fc == canopen::cob::kSdoTx) return false;   // a late SDO answer
  ++counters_.unknown_frames;
  return false;
}

void DriveGateway::fillState(cable_state_t& s) const {
  const int n_w = static_cast<int>(drives_.size());
  s.utime = cycle_utime_;
  s.source = cable_state_t::SOURCE_GATEWAY;
  bool all_enabled = true;
  for (const DriveStatus& d : drives_) all_enabled = all_enabled && d.state_valid && d.state == cia402::State::kOperationEnabled;
  if (latch_ != Latch::kNone || contract_.stopping()) s.actuator_mode = cable_state_t::ACT_BRAKED;
  else if (!(contract_.following() || contract_.braking()) || !all_enabled) s.actuator_mode = cable_state_t::ACT_DISABLED;
  else s.actuator_mode = contract_.actuatorMode();
  s.num_winches = static_cast<std::int16_t>(n_w);
  s.length_m.resize(static_cast<std::size_t>(n_w));
  s.speed_mps.resize(static_cast<std::size_t>(n_w));
  s.tension_n.resize(static_cast<std::size_t>(n_w));
  s.setpoint_tension_n.resize(static_cast<std::size_t>(n_w));
  s.fault.resize(static_cast<std::size_t>(n_w));
  s.drive_state.resize(static_cast<std::size_t>(n_w));
  for (int w = 0; w < n_w; ++w) {
    const auto i = static_cast<std::size_t>(w);
    const DriveStatus& d = drives_[i];
    const cia402::WinchScaling& sc = scaling_[i];
    s.length_m[i] = cia402::countsToLengthM(sc, d.position_counts);
    s.speed_mps[i] = cia402::countsPerSecondToSpeedMps(sc, d.velocity_counts_s);
    s.tension_n[i] = cia402::tensionFromMotorTorque(sc, cia402::permilleToTorqueNm(sc, d.torque_permille),
                                                    s.speed_mps[i], d.accel_mps2);
    s.setpoint_tension_n[i] = d.period_setpoint_tension_n;
    std::int32_t bits = 0;
    if (driveFaulted(d)) bits |= cable_state_t::FAULT_DRIVE;
    if (d.missed_cycles > 0 || !d.ever_tpdo || latch_ == Latch::kHeartbeat || latch_ == Latch::kBusClosed) {
      bits |= cable_state_t::FAULT_COMMS;
    }
    bits |= contract_.faultBits() & (cable_state_t::FAULT_WATCHDOG | cable_state_t::FAULT_COMMS);
    if (!(d.state_valid && d.state == cia402::State::kOperationEnabled)) bits |= cable_state_t::FAULT_BRAKED;
    const double cap = config_.limits.t_max_n * static_cast<double>(model_.winchCables()[i].size());
    if (s.tension_n[i] > cap) bits |= cable_state_t::FAULT_OVERLOAD;
    s.fault[i] = bits;
    s.drive_state[i] = driveStateCode(d);
  }
  s.rejected_cmds = static_cast<std::int32_t>(counters_.rejected_cmds);
  s.missed_deadlines = static_cast<std::int32_t>(counters_.missed_deadlines);
}

}  // namespace lcdr::drive_gateway
