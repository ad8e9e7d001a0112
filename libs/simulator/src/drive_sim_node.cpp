#include "lcdr/simulator/drive_sim_node.h"


#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"

namespace lcdr::simulator {

DriveFaultInjection parseDriveFault(const std::string& text, int num_winches) {
  DriveFaultInjection f;
  const auto bad = [&]() {
    return std::invalid_argument("--inject-drive-fault must be WINCH:T[:CODE] (WINCH 1.." + std::to_string(num_winches) +
                                 ", T sim seconds >= 0, CODE hex e.g. 0x2310), got '" + text + "'");
  };
  const auto c1 = text.find(':');
  if (c1 == std::string::npos) throw bad();
  const auto c2 = text.find(':', c1 + 1);
  char* end = nullptr;
  const std::string w = text.substr(0, c1);
  const long winch = std::strtol(w.c_str(), &end, 10);
  if (w.empty() || *end || winch < 1 || winch > num_winches) throw bad();
  const std::string t = text.substr(c1 + 1, c2 == std::string::npos ? std::string::npos : c2 - c1 - 1);
  const double at = std::strtod(t.c_str(), &end);
  if (t.empty() || *end || !(at >= 0.0) || at > 1e6) throw bad();
  if (c2 != std::string::npos) {
    const std::string c = text.substr(c2 + 1);
    const unsigned long code = std::strtoul(c.c_str(), &end, 16);
    if (c.empty() || *end || code == 0 || code > 0xFFFF) throw bad();
    f.error_code = static_cast<std::uint16_t>(code);
  }
  f.winch = static_cast<int>(winch - 1);
  f.at_s = at;
  return f;
}

namespace {
// PlatformSim steps one "control period"; stepping it per physics sub-step lets a torque change
// between two SYNCs take effect at its arrival time.
config::LcdrConfig fineStepConfig(const config::LcdrConfig& c) {
  config::LcdrConfig f = c;
  f.rates.control_rate_hz = c.rates.physics_rate_hz;
  return f;
}
}  // namespace

DriveSimulatorNode::DriveSimulatorNode(const config::LcdrConfig& config, const DriveSimOptions& options,
                                       lcmio::Node& node)
    : config_(config),
      options_(options),
      node_(node),
      sim_(fineStepConfig(config), options.sim.cable_model),
      scaling_(cia402::winchScalings(config)),
      disturbance_(options.sim.disturbance) {
  if (!config.drives.present) throw std::invalid_argument(config.source + ": --drives canopen needs a drives: section");
  if (options.sim.cable_model != config::CableModel::kElastic) {
    throw std::invalid_argument(
        "--drives canopen needs --cable-model elastic: a drive applies a drum torque, the ideal model has no drums");
  }
  const int n_w = sim_.model().numWinches();
  if (static_cast<int>(config.drives.node_ids.size()) != n_w) {
    throw std::invalid_argument("drives.node_ids must have one entry per winch");
  }
  canopen::parseBusSpec(options.bus);
  sim_.reset(options.sim.start_pos, options.sim.initial);
  sim_.setBraked(true);   // drives not enabled: holding brakes on
  command_ = sim_.command();
  command_.winch_speed_ff_mps.setZero();
  command_.winch_accel_ff_mps2.setZero();
  for (int w = 0; w < n_w; ++w) drives_.emplace_back(config.drives.node_ids[static_cast<std::size_t>(w)], scaling_[static_cast<std::size_t>(w)]);
  control_period_us_ = static_cast<std::int64_t>(std::llround(1e6 / config.rates.control_rate_hz));
  fine_steps_ = static_cast<int>(std::llround(config.rates.physics_rate_hz / config.rates.control_rate_hz));
  fine_us_ = control_period_us_ / fine_steps_;
  base_ = snapshot(0);
  stats_.control_period_s = control_period_us_ * 1e-6;
  lcmio::Counters& k = node_.counters();
  counters_ = {&k["steps"],       &k["syncs"],        &k["rx_frames"],           &k["tx_frames"],
               &k["connections"], &k["drive_faults"], &k["rejected_disturbances"]};
  node_.subscribe<sim_disturbance_t>(channels::SIM_DISTURBANCE, [this](const sim_disturbance_t& m) { onDisturbance(m); });
}

DriveSimulatorNode::~DriveSimulatorNode() = default;

void DriveSimulatorNode::onDisturbance(const sim_disturbance_t& msg) {
  const std::string why = SimulatorNode::validateDisturbance(msg);
  if (!why.empty()) {
    ++*counters_.rejected_disturbances;
    node_.setError(why);
    return;
  }
  if (msg.clear) {
    disturbance_.reset();
    return;
  }
  disturbance_ = disturbanceFrom(msg, step_utime_us_);
}

void DriveSimulatorNode::flush() {
  if (bus_) {
    for (const canopen::Frame& f : out_) {
      if (!bus_->write(f)) break;
      ++*counters_.tx_frames;
    }
  }
  out_.clear();
}

DriveSimulatorNode::Applied DriveSimulatorNode::snapshot(std::int64_t offset_us) const {
  Applied a;
  a.offset_us = offset_us;
  a.enabled = true;
  a.tension_n.setZero(static_cast<Eigen::Index>(drives_.size()));
  for (std::size_t w = 0; w < drives_.size(); ++w) {
    a.enabled = a.enabled && drives_[w].torqueEnabled();
    a.tension_n[static_cast<Eigen::Index>(w)] = cia402::drumTensionEquivalent(scaling_[w], drives_[w].motorTorqueNm());
  }
  return a;
}

void DriveSimulatorNode::apply(const Applied& a) {
  sim_.setBraked(!a.enabled);
  if (a.enabled) {
    command_.winch_tension_n = a.tension_n;
    sim_.setCommand(command_);
  }
}

void DriveSimulatorNode::rebase() {
  base_ = snapshot(0);
  apply(base_);
}

void DriveSimulatorNode::advance(int substeps) {
  while (substeps_done_ < substeps && substeps_done_ < fine_steps_) {
    applyDisturbance(disturbance_, sim_);
    sim_.step();
    ++substeps_done_;
  }
}

void DriveSimulatorNode::publishTruth() {
  fillTruth(sim_, step_utime_us_, truth_msg_);
  node_.publish(channels::SIM_TRUTH, truth_msg_);
}

void DriveSimulatorNode::onSync() {
  ++*counters_.syncs;
  bool any_operational = false;
  for (const EmulatedDrive& d : drives_) any_operational = any_operational || d.nmt() == canopen::NmtState::kOperational;
  if (!any_operational) return;   // SYNC before NMT start: not a control period of the drives
  if (!first_sync_) {
    // Finish the period since the last SYNC (most sub-steps ran already, in real time).
    advance(fine_steps_);
    substeps_done_ = 0;
    step_utime_us_ += control_period_us_;
    ++stats_.steps;
    *counters_.steps = stats_.steps;
  }
  first_sync_ = false;
  if (options_.fault && !fault_injected_ && sim_.time() >= options_.fault->at_s - 1e-9) {
    drives_[static_cast<std::size_t>(options_.fault->winch)].fault(options_.fault->error_code, out_);
    fault_injected_ = true;
    ++*counters_.drive_faults;
    std::fprintf(stderr, "lcdr-sim: injected fault 0x%04X in the drive of winch %d at sim t = %.3f s\n",
                 options_.fault->error_code, options_.fault->winch + 1, sim_.time());
  }
  const physics::SensorReading& r = sim_.sense();
  for (std::size_t w = 0; w < drives_.size(); ++w) {
    drives_[w].onSync(r.length_m[static_cast<Eigen::Index>(w)], r.speed_mps[static_cast<Eigen::Index>(w)], out_);
  }
  flush();
  publishTruth();
  rebase();
}

void DriveSimulatorNode::connectionLost() {
  // The master is gone: enabled drives lose their setpoint stream -> communication fault.
  for (EmulatedDrive& d : drives_) {
    if (d.state() == cia402::State::kOperationEnabled || d.state() == cia402::State::kQuickStopActive) {
      d.fault(0x8100, out_);
      ++*counters_.drive_faults;
    }
  }
  out_.clear();
  rebase();
  bus_.reset();
  std::fprintf(stderr, "lcdr-sim: the CANopen master disconnected; waiting for the next one\n");
}

SimStats DriveSimulatorNode::run() {
  const canopen::BusSpec spec = canopen::parseBusSpec(options_.bus);
  if (spec.kind == canopen::BusSpec::Kind::kUnix) listener_ = std::make_unique<canopen::UnixBusListener>(spec.target);
  const std::int64_t start_mono = lcmio::monotonicUtime();
  // The loop's parts (lcmio::NodeLoop) with the bus's descriptor watched beside LCM's: the
  // bus's frames are read before LCM's traffic of the same wake-up.
  lcmio::NodeLoop loop(node_, config_.rates.heartbeat_rate_hz);
  bool bus_closed = false;
  loop.watch([this] { return bus_ ? bus_->fd() : -1; }, [this, &bus_closed] { bus_closed = readBus(); });
  node_.setState(heartbeat_t::STATE_RUNNING);
  loop.start();
  publishTruth();
  const std::int64_t sync_timeout_us = static_cast<std::int64_t>(config_.drives.sync_timeout_ms * 1000.0);
  while (loop.running()) {
    if (options_.sim.duration_s > 0.0 && sim_.time() >= options_.sim.duration_s - 1e-9) break;
    if (!bus_) {
      if (listener_) {
        bus_ = listener_->accept(10000);
      } else {
        bus_ = canopen::Bus::open(options_.bus);
      }
      if (bus_) {
        ++*counters_.connections;
        for (EmulatedDrive& d : drives_) d.boot(out_);
        flush();
        last_sync_mono_ = lcmio::monotonicUtime();
      }
      loop.waitUntil(lcmio::monotonicUtime());
      loop.heartbeatIfDue();
      continue;
    }
    // Sleep until the next physics sub-step is due (the world runs in real time between
    // SYNCs: sub-step j of the period starts j * 1/physics_rate after the SYNC), at most 1 ms
    // (heartbeat producers, the SYNC watchdog).
    std::int64_t wait_us = 1000;
    if (!first_sync_ && substeps_done_ < fine_steps_) {
      const std::int64_t due = last_sync_mono_ + substeps_done_ * fine_us_;
      wait_us = std::clamp<std::int64_t>(due - lcmio::monotonicUtime(), 0, 1000);
    }
    bus_closed = false;
    loop.waitUntil(lcmio::monotonicUtime() + wait_us);
    if (bus_closed) {
      connectionLost();
      continue;
    }
    const std::int64_t now = lcmio::monotonicUtime();
    if (!first_sync_ && bus_) {
      // Sub-steps whose start time has come, with the torques in effect now.
      advance(static_cast<int>(std::min<std::int64_t>(fine_steps_ - 1, (now - last_sync_mono_) / fine_us_) + 1));
    }
    if (now - last_sync_mono_ > sync_timeout_us) {
      for (EmulatedDrive& d : drives_) {
        if (d.state() == cia402::State::kOperationEnabled) {
          d.fault(0x8100, out_);   // no SYNC: the setpoint stream stopped
          ++*counters_.drive_faults;
          rebase();
        }
      }
    }
    for (EmulatedDrive& d : drives_) d.heartbeatIfDue(now, out_);
    flush();
    if (bus_ && bus_->closed()) connectionLost();
    loop.heartbeatIfDue();
  }
  stats_.wall_s = (lcmio::monotonicUtime() - start_mono) * 1e-6;
  loop.finish();
  return stats_;
}

bool DriveSimulatorNode::readBus() {
  canopen::Frame f;
  canopen::Bus::ReadResult rr;
  while ((rr = bus_->read(f, 0)) == canopen::Bus::kFrame) {
    ++*counters_.rx_frames;
    if (canopen::isSync(f)) {
      last_sync_mono_ = lcmio::monotonicUtime();
      onSync();
    } else {
      for (EmulatedDrive& d : drives_) d.handleFrame(f, out_);
      flush();
      if (canopen::functionCode(f) == canopen::cob::kRpdo1) {
        // An event-driven RPDO may have changed a torque: it acts from the next sub-step.
        const Applied now_applied = snapshot(0);
        if (now_applied.enabled != base_.enabled || now_applied.tension_n != base_.tension_n) {
          base_ = now_applied;
          apply(base_);
        }
      }
    }
  }
  return rr == canopen::Bus::kClosed;
}

}  // namespace lcdr::simulator
