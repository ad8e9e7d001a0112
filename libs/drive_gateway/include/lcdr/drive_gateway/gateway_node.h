// lcdr-drive-gateway's loop: the LCM side of the drive gateway (the actuator-layer contract
// of docs/architecture.md: CABLE_CMD and CONTROL_MODE in, CABLE_STATE and HEARTBEAT out), around
// DriveGateway (the CANopen master).
//
// Timing: a SYNC cycle every 1 / rates.control_rate_hz in real time. CABLE_STATE of
// cycle k is published as soon as all TPDOs of SYNC k are in (utime = k * period); the newest
// valid CABLE_CMD goes into the RPDOs sent just before SYNC k+1 (synchronous RPDO: the drives
// apply it at that SYNC), and with event-driven RPDOs also at once when it arrives.
//
// Latency, on the gateway's monotonic clock (printed at exit and in HEARTBEAT): CABLE_STATE k
// published -> the first valid CABLE_CMD with sensor_utime k received, as the simulator
// measures it (actuator::LatencyMeter: counters latency_p50_us, latency_p99_us,
// latency_max_us since start, latency_window_*_us over the last 1000, late_commands), and
// CABLE_STATE published -> the RPDOs carrying that command written to the bus
// (latency_state_to_rpdo_us_p50/p99 over the last 5000 cycles). The cycle is paced by
// actuator::Pacer: an overrun skips to the present, never a burst of SYNCs.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/canopen/bus.h"
#include "lcdr/config/config.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/drive_gateway/drive_gateway.h"
#include "lcdr/lcmio/node.h"

namespace lcdr::drive_gateway {

struct GatewayOptions {
  std::string bus;               ///< socketcan:IF or unix:/PATH
  int connect_timeout_ms = 10000;
  double duration_s = 0.0;       ///< > 0: stop after this much cycle time
};

struct LatencyFigures {
  actuator::LatencyMeter::Figures state_to_cmd, state_to_cmd_window;
  double state_to_rpdo_p50_us = 0, state_to_rpdo_p99_us = 0;
  std::size_t samples = 0;
};

class GatewayNode {
 public:
  GatewayNode(const config::LcdrConfig& config, const GatewayOptions& options, lcmio::Node& node);
  /// Connects, starts the drives and runs until stopped. Throws std::runtime_error on a bus
  /// or start-up failure; returns normally on a stop request (or duration), after a quick stop
  /// of the drives if they were enabled.
  void run();
  LatencyFigures latency() const;
  const DriveGateway* gateway() const { return gateway_.get(); }

 private:
  void onCommand(const cable_cmd_t& cmd);
  void onControlMode(const control_mode_t& msg);
  void publishState();
  void recordRpdoLatency();
  void updateCounters();

  const config::LcdrConfig& config_;
  GatewayOptions options_;
  lcmio::Node& node_;
  std::unique_ptr<canopen::Bus> bus_;
  std::unique_ptr<DriveGateway> gateway_;
  cable_state_t state_{};
  std::int64_t published_utime_ = -1;
  std::deque<std::pair<std::int64_t, std::int64_t>> publish_times_;   // (utime, monotonic us)
  std::int64_t recorded_rpdo_utime_ = -1;
  actuator::LatencyMeter state_to_cmd_;
  std::vector<double> state_to_rpdo_us_;
  std::int64_t overruns_ = 0;
};

}  // namespace lcdr::drive_gateway
