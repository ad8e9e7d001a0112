// The actuator layer's HEARTBEAT counters, written once for the simulator and the drive
// gateway: the same names and meanings whichever of the two is the actuator (lcdr-run and
// lcdr-report read latency_* and late_commands from either; docs/architecture.md, "Timing").
#pragma once

#include "lcdr/actuator/contract.h"
#include "lcdr/lcmio/node.h"

namespace lcdr::actuator {

/// Sets late_commands, out_of_order_cmds, refused_cmds, watchdog_holds and safe_stops from
/// `contract`, and latency_{p50,p99,max}_us, latency_samples and latency_window_{p50,p99,max}_us
/// (CABLE_STATE published -> its CABLE_CMD received, since the start and over the last
/// LatencyMeter::kWindow samples) from `latency`.
void reportCounters(const ActuatorContract& contract, const LatencyMeter& latency, lcmio::Counters& counters);

}  // namespace lcdr::actuator
