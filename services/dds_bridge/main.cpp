// lcdr-dds-bridge: the one door between the LCDR's LCM bus and external supervisors over DDS
// (Fast DDS). State out (lcdr/state, lcdr/health, ROS 2 rt/lcdr/position), commands in
// (lcdr/mission, lcdr/mode) checked and forwarded as MISSION_REQUEST / CONTROL_MODE, every
// command answered on lcdr/ack. The logic is in libs/dds_bridge; README.md, "DDS bridge".
#include <exception>
#include <iostream>

#include "lcdr/cli/service.h"
#include "lcdr/dds_bridge/bridge_core.h"
#include "lcdr/dds_bridge/bridge_node.h"
#include "lcdr/dds_bridge/dds_endpoint.h"
#include "lcdr/lcmio/node.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-dds-bridge: LCM <-> DDS bridge for external supervisors of the LCDR", "lcdr-dds-bridge"};
  cli::ServiceArgs args{LCDR_DEFAULT_CONFIG, "", "dds-bridge"};
  cli::addServiceOptions(app, args);
  int domain = -1;
  app.add_option("--domain", domain, "DDS domain id 0..232 (default: dds.domain_id of the config)")
      ->check(CLI::Range(0, 232));
  std::string interfaces, peers;
  app.add_option("--interfaces", interfaces,
                 "IPv4 addresses to bind DDS to, comma-separated (default: dds.interfaces), e.g. 127.0.0.1,192.168.10.2");
  app.add_option("--peers", peers, "IPv4 discovery peers, comma-separated (default: dds.initial_peers)");
  if (const auto code = cli::parse(app, argc, argv, args)) return *code;
  const auto config = cli::loadConfigOrReport("lcdr-dds-bridge", args.config_path);
  if (!config) return cli::kExitUsage;
  try {
    lcmio::installStopSignals();
    lcmio::Node node(args.name, lcmio::lcmUrl(args.lcm_url));
    dds_bridge::ParticipantOptions options = dds_bridge::participantOptions(config->dds, "lcdr-dds-bridge", domain);
    try {
      dds_bridge::overrideTransport(options, interfaces, peers);
    } catch (const std::invalid_argument& e) {
      std::cerr << "lcdr-dds-bridge: " << e.what() << "\n";
      return cli::kExitUsage;
    }
    dds_bridge::BridgeEndpoint endpoint(options, config->dds.deadline_ms);
    dds_bridge::BridgeCore core(*config, node, endpoint);
    std::cerr << "lcdr-dds-bridge: LCM " << node.url() << ", DDS domain " << options.domain_id << " on "
              << dds_bridge::joinAddresses(options.interfaces) << ", peers "
              << dds_bridge::joinAddresses(options.initial_peers) << (options.shared_memory ? " + shared memory" : "")
              << (options.security.enabled() ? ", DDS-Security on" : ", DDS-Security off") << "\n";
    dds_bridge::runBridge(*config, node, core, endpoint);
  } catch (const std::exception& e) {
    std::cerr << "lcdr-dds-bridge: " << e.what() << "\n";
    return cli::kExitRuntime;
  }
  return 0;
}
