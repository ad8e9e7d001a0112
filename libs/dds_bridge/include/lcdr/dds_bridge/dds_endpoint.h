// The DDS side of the bridge and of a supervisor, in one translation unit (src/dds_endpoint.cpp)
// so that Fast DDS and the fastddsgen-generated types are compiled there only. The rest of the
// stack sees plain C++ (logic.h).
//
// Transport (both ends): Fast DDS builtin transports off; UDPv4 restricted to a list of
// interfaces (interfaceWhiteList, default 127.0.0.1; loopback plus a LAN address to reach other
// hosts and this host's supervisors alike), a metatraffic unicast locator on each, initial peers
// (default 127.0.0.1, well-known ports), no multicast; plus shared memory if enabled. With
// DdsSecurityConfig filled in, the DDS-Security builtin plugins: PKI-DH authentication,
// Access-Permissions access control, AES-GCM-GMAC crypto (Fast DDS 2.9 property names).
//
// QoS (lcdr_dds.idl lists the topics):
//   lcdr/state, lcdr/health   best effort, keep last 1, volatile, deadline (writer offers
//                             dds.deadline_ms; a reader requesting a longer period matches)
//   lcdr/mission, lcdr/mode   reliable, keep last 100, volatile
//   lcdr/ack                  reliable, keep last 100, transient local (a supervisor whose reader
//                             matched just after the answer still gets it)
//   rt/lcdr/position          reliable, keep last 1, volatile (matches ROS 2's default reader QoS
//                             and best-effort readers alike)
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lcdr/config/config.h"
#include "lcdr/dds_bridge/bridge_core.h"
#include "lcdr/dds_bridge/logic.h"

namespace lcdr::dds_bridge {

/// Topic names.
inline constexpr const char* kTopicState = "lcdr/state";
inline constexpr const char* kTopicHealth = "lcdr/health";
inline constexpr const char* kTopicMission = "lcdr/mission";
inline constexpr const char* kTopicMode = "lcdr/mode";
inline constexpr const char* kTopicAck = "lcdr/ack";
/// ROS 2 topic /lcdr/position ("rt/" is the ROS 2 prefix of topics on DDS).
inline constexpr const char* kTopicPosition = "rt/lcdr/position";
/// The ROS 2 frame id of positions on rt/lcdr/position: frame {O}.
inline constexpr const char* kPositionFrameId = "lcdr_O";

struct ParticipantOptions {
  std::string name = "lcdr-dds";
  int domain_id = 0;
  std::vector<std::string> interfaces{"127.0.0.1"};
  std::vector<std::string> initial_peers{"127.0.0.1"};
  bool shared_memory = true;
  config::DdsSecurityConfig security;   ///< empty: no DDS-Security
};

/// The options of config.dds, with `domain_id` if >= 0 (the --domain override).
ParticipantOptions participantOptions(const config::DdsConfig& dds, const std::string& name, int domain_id = -1);

/// Command-line overrides of the transport (--interfaces, --peers of lcdr-dds-bridge and
/// lcdr-dds-supervisor): comma-separated IPv4 lists, "" = keep the config's. Throws
/// std::invalid_argument naming the option and the bad address.
void overrideTransport(ParticipantOptions& options, const std::string& interfaces, const std::string& peers);

/// "127.0.0.1,10.77.0.2" (for messages).
std::string joinAddresses(const std::vector<std::string>& addresses);

/// The bridge's participant: writers of state, health, ack, position; readers of mission, mode.
/// Throws std::runtime_error if the participant or an entity cannot be created (e.g. a security
/// file that Fast DDS refuses).
class BridgeEndpoint : public OutputSink {
 public:
  BridgeEndpoint(const ParticipantOptions& options, double deadline_ms);
  ~BridgeEndpoint() override;
  BridgeEndpoint(const BridgeEndpoint&) = delete;
  BridgeEndpoint& operator=(const BridgeEndpoint&) = delete;

  void publishState(const StateSample& state) override;
  void publishPosition(const Eigen::Vector3d& position_O, std::int64_t utime) override;
  void publishHealth(const HealthSample& health) override;
  void publishAck(const AckSample& ack) override;

  /// Takes every command received since the last call (non-blocking), in arrival order per topic.
  void takeCommands(const std::function<void(const MissionCommand&)>& on_mission,
                    const std::function<void(const ModeCommand&)>& on_mode);

  /// Remote participants whose authentication failed (security on), since start.
  int failedAuthentications() const;
  /// Offered deadline misses of the state and health writers (the bridge published late).
  int offeredDeadlineMisses() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A supervisor's participant (lcdr-dds-supervisor, tests): readers of state, health, ack and
/// position; writers of mission and mode.
class SupervisorEndpoint {
 public:
  /// `deadline_ms` is the requested deadline of the state and health readers.
  SupervisorEndpoint(const ParticipantOptions& options, double deadline_ms);
  ~SupervisorEndpoint();
  SupervisorEndpoint(const SupervisorEndpoint&) = delete;
  SupervisorEndpoint& operator=(const SupervisorEndpoint&) = delete;

  bool takeState(StateSample& out);
  bool takeHealth(HealthSample& out);
  bool takeAck(AckSample& out);
  /// rt/lcdr/position; `utime` from the header stamp.
  bool takePosition(Eigen::Vector3d& position_O, std::int64_t& utime);

  /// Writes a command (reliable). Call after commandsMatched() for it to reach the bridge.
  void sendMission(const MissionCommand& command);
  void sendMode(const ModeCommand& command);

  /// True when the mission and mode writers and the ack reader are matched with a bridge.
  bool commandsMatched();
  /// True when the state reader is matched with a writer.
  bool stateMatched();
  /// Deadline misses of the state reader since start (a silent bridge).
  int stateDeadlineMisses();
  /// Type names of the remote writers discovered, by topic (e.g. "rt/lcdr/position" ->
  /// "geometry_msgs::msg::dds_::PointStamped_"): what is on the wire.
  std::map<std::string, std::string> discoveredWriterTypes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lcdr::dds_bridge
