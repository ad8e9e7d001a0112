// Internal: the manifest's `realtime:` map (YAML) -> RealtimeRequest, for the manifest parser.
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

#include "lcdr/launch/realtime.h"

namespace lcdr::launch {

/// Parses `node` (the value of `key`, e.g. "processes[2] (controller).realtime") of the
/// manifest `source`. Throws ManifestError "<source>:<line>: <key>.<sub-key> ...".
RealtimeRequest parseRealtimeNode(const YAML::Node& node, const std::string& key, const std::string& source);

}  // namespace lcdr::launch
