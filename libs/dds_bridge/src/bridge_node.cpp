#include "lcdr/dds_bridge/bridge_node.h"

#include <algorithm>

namespace lcdr::dds_bridge {

void runBridge(const config::LcdrConfig& config, lcmio::Node& node, BridgeCore& core, BridgeEndpoint& endpoint) {
  std::int64_t& failed_auth = node.counters()["failed_authentications"];
  std::int64_t& deadline_misses = node.counters()["offered_deadline_misses"];
  // LCM wakes the loop on every message (several kHz in lockstep simulation); DDS commands,
  // timeouts and publications are looked at once per kPoll_us at most, and at least that
  // often, so a command is answered within about a millisecond on a quiet bus too.
  constexpr std::int64_t kPoll_us = 1000;
  std::int64_t last_poll = 0;
  const auto next_wake = [&](std::int64_t now) {
    return now + std::clamp<std::int64_t>(std::min(core.untilDue(), kPoll_us - (now - last_poll)), 50, kPoll_us);
  };
  lcmio::NodeLoop loop(node, config.rates.heartbeat_rate_hz, kPoll_us);
  loop.spin([&](std::int64_t now) {
    if (now - last_poll < kPoll_us && core.untilDue() > 0) return next_wake(now);
    last_poll = now;
    endpoint.takeCommands([&](const MissionCommand& c) { core.onMission(c); },
                          [&](const ModeCommand& c) { core.onMode(c); });
    core.tick();
    failed_auth = endpoint.failedAuthentications();
    deadline_misses = endpoint.offeredDeadlineMisses();
    return next_wake(lcmio::monotonicUtime());
  });
}

}  // namespace lcdr::dds_bridge
