#include "lcdr/dds_bridge/bridge_node.h"

#include <algorithm>

namespace lcdr::dds_bridge {

void runBridge(const config::LcdrConfig& config, lcmio::Node& node, BridgeCore& core, BridgeEndpoint& endpoint) {
  std::int64_t& failed_auth = node.counters()["failed_authentications"];
  node.publishHeartbeat(lcmio::wallUtime());
  while (!lcmio::stopRequested()) {
    // At most 2 ms asleep, so that commands are answered within a few ms even on a quiet bus.
    node.handleFor(std::clamp<std::int64_t>(core.untilDue(), 100, 2000));
    endpoint.takeCommands([&](const MissionCommand& c) { core.onMission(c); },
                          [&](const ModeCommand& c) { core.onMode(c); });
    core.tick();
    failed_auth = endpoint.failedAuthentications();
    node.heartbeatIfDue(lcmio::wallUtime(), config.rates.heartbeat_rate_hz);
  }
  node.setState(heartbeat_t::STATE_STOPPING);
  node.publishHeartbeat(lcmio::wallUtime());
}

}  // namespace lcdr::dds_bridge
