#include "lcdr/dds_bridge/bridge_node.h"

#include <algorithm>

namespace lcdr::dds_bridge {

void runBridge(const config::LcdrConfig& config, lcmio::Node& node, BridgeCore& core, BridgeEndpoint& endpoint) {
  std::int64_t& failed_auth = node.counters()["failed_authentications"];
  std::int64_t& deadline_misses = node.counters()["offered_deadline_misses"];
  node.publishHeartbeat(lcmio::wallUtime());
  // LCM wakes the loop on every message (several kHz in lockstep simulation); DDS commands,
  // timeouts and publications are looked at once per kPoll_us at most, and at least that
  // often, so a command is answered within about a millisecond on a quiet bus too.
  constexpr std::int64_t kPoll_us = 1000;
  std::int64_t last_poll = 0;
  while (!lcmio::stopRequested()) {
    const std::int64_t since = lcmio::monotonicUtime() - last_poll;
    node.handleFor(std::clamp<std::int64_t>(std::min(core.untilDue(), kPoll_us - since), 50, kPoll_us));
    const std::int64_t now = lcmio::monotonicUtime();
    if (now - last_poll < kPoll_us && core.untilDue() > 0) continue;
    last_poll = now;
    endpoint.takeCommands([&](const MissionCommand& c) { core.onMission(c); },
                          [&](const ModeCommand& c) { core.onMode(c); });
    core.tick();
    failed_auth = endpoint.failedAuthentications();
    deadline_misses = endpoint.offeredDeadlineMisses();
    node.heartbeatIfDue(lcmio::wallUtime(), config.rates.heartbeat_rate_hz);
  }
  node.setState(heartbeat_t::STATE_STOPPING);
  node.publishHeartbeat(lcmio::wallUtime());
}

}  // namespace lcdr::dds_bridge
