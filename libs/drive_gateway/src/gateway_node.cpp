#include "lcdr/drive_gateway/gateway_node.h"


#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "lcdr/actuator/counters.h"
#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"

namespace lcdr::drive_gateway {
namespace {

constexpr std::size_t kLatencyWindow = 5000;

double percentileOfTail(const std::vector<double>& v, double p, std::size_t window) {
  if (v.empty()) return 0.0;
  const std::size_t n = std::min(window, v.size());
  std::vector<double> tail(v.end() - static_cast<std::ptrdiff_t>(n), v.end());
  const auto k = static_cast<std::size_t>(std::min<double>(n - 1, p / 100.0 * static_cast<double>(n - 1) + 0.5));
  std::nth_element(tail.begin(), tail.begin() + static_cast<std::ptrdiff_t>(k), tail.end());
  return tail[k];
}

}  // namespace

GatewayNode::GatewayNode(const config::LcdrConfig& config, const GatewayOptions& options, lcmio::Node& node)
    : config_(config), options_(options), node_(node) {
  canopen::parseBusSpec(options.bus);   // a bad --bus is a usage error before anything starts
  node_.subscribe<cable_cmd_t>(channels::CABLE_CMD, [this](const cable_cmd_t& m) { onCommand(m); });
  node_.subscribe<control_mode_t>(channels::CONTROL_MODE, [this](const control_mode_t& m) { onControlMode(m); });
  for (const char* c : {"cycles", "states_published", "incomplete_cycles", "accepted_cmds", "rejected_cmds",
                        "missed_deadlines", "quick_stops", "emcy", "overruns", "nonzero_torque_while_stopped",
                        "late_commands", "out_of_order_cmds", "refused_cmds", "watchdog_holds", "safe_stops",
                        "latency_p50_us", "latency_p99_us", "latency_max_us", "latency_samples", "latency_window_p50_us",
                        "latency_window_p99_us", "latency_window_max_us", "latency_state_to_rpdo_us_p50",
                        "latency_state_to_rpdo_us_p99"}) {
    node_.counters()[c];
  }
  state_to_rpdo_us_.reserve(1 << 20);
}

void GatewayNode::onCommand(const cable_cmd_t& cmd) {
  if (!gateway_) return;
  const std::int64_t now = lcmio::monotonicUtime();
  if (!gateway_->offerCommand(cmd, now)) {
    node_.setError(gateway_->lastError());
    return;
  }
  state_to_cmd_.answered(cmd.sensor_utime, now);
  if (gateway_->sendSetpointsNow()) recordRpdoLatency();
}

void GatewayNode::recordRpdoLatency() {
  const std::int64_t sent = gateway_->lastSentCommandSensorUtime();
  if (sent < 0 || sent == recorded_rpdo_utime_) return;
  for (auto it = publish_times_.rbegin(); it != publish_times_.rend(); ++it) {
    if (it->first == sent) {
      state_to_rpdo_us_.push_back(static_cast<double>(lcmio::monotonicUtime() - it->second));
      break;
    }
  }
  recorded_rpdo_utime_ = sent;
}

void GatewayNode::onControlMode(const control_mode_t& msg) {
  if (!gateway_) return;
  if (msg.mode == control_mode_t::MODE_DISABLED) gateway_->requestDisable(msg.reason);
}

void GatewayNode::publishState() {
  gateway_->fillState(state_);
  if (state_.utime == published_utime_) return;
  for (const DriveStatus& d : gateway_->drives()) {
    if (!d.ever_tpdo) return;   // nothing measured yet: no sample to publish
  }
  node_.publish(channels::CABLE_STATE, state_);
  published_utime_ = state_.utime;
  publish_times_.emplace_back(state_.utime, lcmio::monotonicUtime());
  state_to_cmd_.published(state_.utime, publish_times_.back().second);
  while (publish_times_.size() > 64) publish_times_.pop_front();
}

void GatewayNode::updateCounters() {
  const GatewayCounters& c = gateway_->counters();
  auto& n = node_.counters();
  n["cycles"] = c.cycles;
  n["incomplete_cycles"] = c.incomplete_cycles;
  n["accepted_cmds"] = c.accepted_cmds;
  n["rejected_cmds"] = c.rejected_cmds;
  n["missed_deadlines"] = c.missed_deadlines;
  n["quick_stops"] = c.quick_stops;
  n["emcy"] = c.emcy;
  n["overruns"] = overruns_;
  n["nonzero_torque_while_stopped"] = c.nonzero_torque_while_stopped;
  actuator::reportCounters(gateway_->contract(), state_to_cmd_, n);
  const LatencyFigures l = latency();
  n["latency_state_to_rpdo_us_p50"] = static_cast<std::int64_t>(l.state_to_rpdo_p50_us);
  n["latency_state_to_rpdo_us_p99"] = static_cast<std::int64_t>(l.state_to_rpdo_p99_us);
  if (gateway_->latch() != Latch::kNone || gateway_->holding() || gateway_->safeStop()) {
    node_.setState(heartbeat_t::STATE_DEGRADED);
    node_.setError(gateway_->lastError());
  } else {
    node_.setState(heartbeat_t::STATE_RUNNING);
  }
}

LatencyFigures GatewayNode::latency() const {
  LatencyFigures l;
  l.state_to_cmd = state_to_cmd_.sinceStart();
  l.state_to_cmd_window = state_to_cmd_.window();
  l.state_to_rpdo_p50_us = percentileOfTail(state_to_rpdo_us_, 50, kLatencyWindow);
  l.state_to_rpdo_p99_us = percentileOfTail(state_to_rpdo_us_, 99, kLatencyWindow);
  l.samples = state_to_rpdo_us_.size();
  return l;
}

void GatewayNode::run() {
  // The loop's parts (lcmio::NodeLoop), paced by the gateway's own cycle, with the bus's
  // descriptor watched beside LCM's (its frames read first).
  lcmio::NodeLoop loop(node_, config_.rates.heartbeat_rate_hz);
  node_.setState(heartbeat_t::STATE_STARTING);
  loop.start();
  bus_ = canopen::Bus::open(options_.bus, options_.connect_timeout_ms);
  gateway_ = std::make_unique<DriveGateway>(config_, *bus_);
  const auto log = [](const std::string& line) {
    std::fprintf(stderr, "lcdr-drive-gateway: %s\n", line.c_str());
    std::fflush(stderr);
  };
  log("connected to " + options_.bus);
  gateway_->startup(log);
  node_.setState(heartbeat_t::STATE_RUNNING);

  const std::int64_t period = gateway_->controlPeriodUs();
  actuator::Pacer pacer(period, lcmio::monotonicUtime() - period);   // the first cycle at once
  std::int64_t last_counters = 0;
  std::int64_t& published = node_.counters()["states_published"];
  loop.watch([this] { return bus_->fd(); },
             [this, &published] {
               canopen::Frame f;
               while (bus_->read(f, 0) == canopen::Bus::kFrame) {
                 if (gateway_->handleFrame(f, lcmio::monotonicUtime())) {
                   publishState();
                   ++published;
                 }
               }
             });
  while (loop.running()) {
    std::int64_t now = lcmio::monotonicUtime();
    if (now >= pacer.next()) {
      if (gateway_->cycleUtime() != published_utime_ && gateway_->counters().cycles > 0) {
        publishState();   // the cycle's TPDOs did not all come: publish what is known (COMMS bits)
        ++published;
      }
      gateway_->sendCycle(now);
      recordRpdoLatency();
      if (bus_->closed()) throw std::runtime_error(options_.bus + " closed (the drives are gone)");
      if (pacer.served(now)) ++overruns_;   // late: skipped to the present, never a burst
      if (now - last_counters > 100000) {
        updateCounters();
        last_counters = now;
      }
      loop.heartbeatIfDue();
      if (options_.duration_s > 0 && gateway_->cycleUtime() * 1e-6 >= options_.duration_s) break;
    }
    loop.waitUntil(pacer.next());
  }
  // Leaving: the drives must not keep a torque with nobody watching. Quick stop, a few cycles.
  gateway_->requestDisable("gateway stopping");
  for (int i = 0; i < 5 && !bus_->closed(); ++i) {
    gateway_->sendCycle(lcmio::monotonicUtime());
    canopen::Frame f;
    while (bus_->read(f, 1000) == canopen::Bus::kFrame) gateway_->handleFrame(f, lcmio::monotonicUtime());
  }
  updateCounters();
  loop.finish();
}

}  // namespace lcdr::drive_gateway
