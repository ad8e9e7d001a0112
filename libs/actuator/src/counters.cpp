#include "lcdr/actuator/counters.h"

namespace lcdr::actuator {

void reportCounters(const ActuatorContract& contract, const LatencyMeter& latency, lcmio::Counters& counters) {
  lcmio::Counters& n = counters;
  n["late_commands"] = contract.lateCommands();
  n["out_of_order_cmds"] = contract.outOfOrder();
  n["refused_cmds"] = contract.refused();
  n["watchdog_holds"] = contract.watchdogHolds();
  n["safe_stops"] = contract.safeStops();
  const LatencyMeter::Figures all = latency.sinceStart(), win = latency.window();
  n["latency_p50_us"] = all.p50_us;
  n["latency_p99_us"] = all.p99_us;
  n["latency_max_us"] = all.max_us;
  n["latency_samples"] = all.count;
  n["latency_window_p50_us"] = win.p50_us;
  n["latency_window_p99_us"] = win.p99_us;
  n["latency_window_max_us"] = win.max_us;
}

}  // namespace lcdr::actuator
