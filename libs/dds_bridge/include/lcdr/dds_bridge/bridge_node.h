// The event loop of lcdr-dds-bridge: LCM in (BridgeCore's subscriptions), DDS commands in
// (BridgeEndpoint), decimated samples out, HEARTBEAT at rates.heartbeat_rate_hz, until SIGINT /
// SIGTERM (lcmio::installStopSignals).
#pragma once

#include "lcdr/config/config.h"
#include "lcdr/dds_bridge/bridge_core.h"
#include "lcdr/dds_bridge/dds_endpoint.h"
#include "lcdr/lcmio/node.h"

namespace lcdr::dds_bridge {

/// lcmio::NodeLoop::spin until a stop is requested; a STOPPING heartbeat at the end.
void runBridge(const config::LcdrConfig& config, lcmio::Node& node, BridgeCore& core, BridgeEndpoint& endpoint);

}  // namespace lcdr::dds_bridge
