// lcdr-drive-gateway: the CANopen master of the six CiA 402 winch drives behind the
// actuator-layer contract (CABLE_CMD, CONTROL_MODE in; CABLE_STATE, HEARTBEAT out).
// The logic is in libs/drive_gateway (LCM side), libs/canopen and libs/cia402.
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include "lcdr/canopen/bus.h"
#include "lcdr/cli/args.h"
#include "lcdr/cli/service.h"
#include "lcdr/drive_gateway/gateway_node.h"
#include "lcdr/lcmio/node.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-drive-gateway: CANopen CiA 402 drive gateway (CABLE_CMD in, CABLE_STATE out)",
               "lcdr-drive-gateway"};
  cli::ServiceArgs args{LCDR_DEFAULT_CONFIG, "", "drive_gateway"};
  cli::addServiceOptions(app, args);
  drive_gateway::GatewayOptions options;
  double duration_s = 0.0;
  app.add_option("--bus", options.bus, "socketcan:IFNAME (e.g. socketcan:can0) or unix:/PATH (test bus)")->required();
  app.add_option("--connect-timeout-ms", options.connect_timeout_ms, "unix bus: keep trying to connect this long")
      ->capture_default_str()
      ->check(CLI::Range(0, 600000));
  app.add_option("--duration", duration_s, "stop after this much cycle time [s], 0 = until stopped")->capture_default_str();
  if (const auto code = cli::parse(app, argc, argv, args)) return *code;
  const auto config = cli::loadConfigOrReport("lcdr-drive-gateway", args.config_path);
  if (!config) return cli::kExitUsage;
  try {
    options.duration_s = cli::requireFinite(duration_s, "--duration", 0.0);
    canopen::parseBusSpec(options.bus);
    if (!config->drives.present) {
      std::cerr << "lcdr-drive-gateway: " << config->source << " has no drives: section\n";
      return cli::kExitUsage;
    }
  } catch (const std::exception& e) {
    std::cerr << "lcdr-drive-gateway: " << e.what() << "\n";
    return cli::kExitUsage;
  }
  try {
    lcmio::installStopSignals();
    lcmio::Node node(args.name, lcmio::lcmUrl(args.lcm_url));
    drive_gateway::GatewayNode gateway(*config, options, node);
    std::fprintf(stderr, "lcdr-drive-gateway: bus %s, LCM %s\n", options.bus.c_str(), node.url().c_str());
    // The figures are printed however the run ends (a bus that closes at shutdown included).
    std::string failure;
    try {
      gateway.run();
    } catch (const std::exception& e) {
      failure = e.what();
      if (gateway.gateway() == nullptr) {   // never connected: no figures
        std::cerr << "lcdr-drive-gateway: " << failure << "\n";
        return cli::kExitRuntime;
      }
    }
    const drive_gateway::LatencyFigures l = gateway.latency();
    const auto& c = gateway.gateway()->counters();
    const auto& a = gateway.gateway()->contract();
    std::fprintf(stderr,
                 "lcdr-drive-gateway: %lld cycles, %lld incomplete, %lld commands accepted, %lld rejected, "
                 "%lld missed deadlines, %lld quick stops, %lld EMCY; latency over the last %zu cycles: "
                 "CABLE_STATE->CABLE_CMD p50 %lld us p99 %lld us, CABLE_STATE->RPDO p50 %.0f us p99 %.0f us\n",
                 static_cast<long long>(c.cycles), static_cast<long long>(c.incomplete_cycles),
                 static_cast<long long>(c.accepted_cmds), static_cast<long long>(c.rejected_cmds),
                 static_cast<long long>(c.missed_deadlines), static_cast<long long>(c.quick_stops),
                 static_cast<long long>(c.emcy), std::min<std::size_t>(l.samples, 5000),
                 static_cast<long long>(l.state_to_cmd_window.p50_us), static_cast<long long>(l.state_to_cmd_window.p99_us),
                 l.state_to_rpdo_p50_us, l.state_to_rpdo_p99_us);
    std::fprintf(stderr,
                 "lcdr-drive-gateway: actuator: %lld late commands, %lld out of order, %lld refused, %lld watchdog "
                 "holds, %lld safe stops; CABLE_STATE->CABLE_CMD since start (%lld pairs): latency_p50_us %lld "
                 "latency_p99_us %lld latency_max_us %lld\n",
                 static_cast<long long>(a.lateCommands()), static_cast<long long>(a.outOfOrder()),
                 static_cast<long long>(a.refused()), static_cast<long long>(a.watchdogHolds()),
                 static_cast<long long>(a.safeStops()), static_cast<long long>(l.state_to_cmd.count),
                 static_cast<long long>(l.state_to_cmd.p50_us), static_cast<long long>(l.state_to_cmd.p99_us),
                 static_cast<long long>(l.state_to_cmd.max_us));
    if (!failure.empty()) {
      std::cerr << "lcdr-drive-gateway: " << failure << "\n";
      return cli::kExitRuntime;
    }
  } catch (const std::exception& e) {
    std::cerr << "lcdr-drive-gateway: " << e.what() << "\n";
    return cli::kExitRuntime;
  }
  return 0;
}
