// lcdr-viewer: the live 3D view of the LCDR in a browser, for a running deployment or a recorded
// log. tools/viewer/main.cpp only calls run().
//
//   lcdr-viewer [--config FILE] [--lcm-url URL] [--name NAME] [--port N] [--bind ADDRESS]
//               [--rate-hz HZ] [--log FILE [--speed S] [--paused]] [--enable-control]
//               [--web-root DIR] [--max-clients N]
//
// It subscribes to SIM_TRUTH, POSE_ESTIMATE, TRAJECTORY, CONTROLLER_STATUS, CABLE_STATE,
// CABLE_CMD and HEARTBEAT (live), or reads them from FILE (--log: play, pause, speed and a scrub
// bar on the same page; no LCM traffic then, its HEARTBEAT goes to memq://), keeps the scene
// (lcdr/viewer/scene.h), and serves the page and the scene over WebSocket at --rate-hz (30..60)
// on http://ADDRESS:PORT/ (lcdr/viewer/server.h). ADDRESS is 127.0.0.1 unless --bind names
// another one.
//
// The page is read-only. With --enable-control (live only) it offers HOLD and STOP: a HOLD is a
// CONTROL_MODE (MODE_HOLD), a STOP a MISSION_REQUEST of kind STOP, each checked first by the DDS
// bridge's command checks (dds_bridge::validateMode / validateMission) and its rate limit
// (dds.max_commands_per_s, dds.command_burst), the one door for commands from outside the chain.
//
// Messages from the page (JSON text frames, at most 4096 bytes), anything else is answered
// {"type":"error","reason":...} and counted (ws_bad_frames):
//   {"cmd":"hold"} {"cmd":"stop"}                      control (answered {"type":"ack",...})
//   {"cmd":"play"} {"cmd":"pause"}                     log playback
//   {"cmd":"speed","value":S}   0.05 <= S <= 64        log playback
//   {"cmd":"seek","t_s":T}      0 <= T <= duration     log playback (seconds from the log's start)
//   {"cmd":"ping"}                                     answered {"type":"pong"}
//
// Exit codes: 0 stopped by SIGINT/SIGTERM, 1 run-time failure (cannot listen, log unreadable),
// 2 bad arguments or config.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "lcdr/config/config.h"
#include "lcdr/dds_bridge/logic.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/viewer/scene.h"

namespace lcdr::viewer {

inline constexpr int kDefaultPort = 8076;
inline constexpr double kDefaultRate_hz = 50.0;

struct Options {
  std::string config_path;
  std::string lcm_url;
  std::string name = "viewer";
  int port = kDefaultPort;
  std::string bind_address = "127.0.0.1";
  double rate_hz = kDefaultRate_hz;
  std::string log_path;
  double speed = 1.0;
  bool paused = false;
  bool enable_control = false;
  std::string web_root;
  int max_clients = 64;
};

/// Parses args (args[0] = the program). Returns true to go on; otherwise *exit_code is 0 (help
/// printed on `out`) or 2 (the error on `err`, naming the option and the value).
bool parseCommandLine(const std::vector<std::string>& args, Options& options, int* exit_code, std::ostream& out,
                      std::ostream& err);

/// A message from the page, parsed and checked.
struct ClientMessage {
  enum class Kind { kHold, kStop, kPlay, kPause, kSpeed, kSeek, kPing };
  Kind kind = Kind::kPing;
  double value = 0.0;   ///< speed, or seek time [s]
};

/// Parses one text frame from the page. Returns "" and fills `out`, or the reason it is refused
/// (not JSON, not an object, unknown or missing cmd, unknown keys, a value missing, not a finite
/// number or out of range). Seek times are checked against the log by the player.
std::string parseClientMessage(const std::string& text, ClientMessage& out);

/// Decodes raw LCM messages by channel into the scene (decode errors and rejected messages
/// counted per channel in the node's counters, the last one as the node's error).
class Feed {
 public:
  Feed(SceneState& scene, lcmio::Node& node);
  /// The channels the viewer reads.
  static const std::vector<std::string>& channels();
  void dispatch(const std::string& channel, const void* data, int size, std::int64_t rx_us);

 private:
  struct ChannelCounters {
    std::int64_t* rx = nullptr;
    std::int64_t* rejected = nullptr;
  };

  SceneState& scene_;
  lcmio::Node& node_;
  std::int64_t& decode_errors_;
  std::int64_t& rejected_;
  /// Looked up once, not per message (thousands of messages a second in a lockstep run).
  std::map<std::string, ChannelCounters, std::less<>> counters_;
};

/// Plays an LCM log into a Feed on the log's own clock (its event time stamps).
class LogPlayer {
 public:
  /// Opens and scans the log (first and last time stamp). Throws std::runtime_error if it cannot
  /// be read or holds no event.
  explicit LogPlayer(std::string path);
  double duration_s() const { return static_cast<double>(end_utime_ - start_utime_) * 1e-6; }
  double position_s() const { return static_cast<double>(position_utime_ - start_utime_) * 1e-6; }
  std::int64_t positionUtime() const { return position_utime_; }
  std::int64_t events() const { return events_; }
  bool playing() const { return playing_; }
  double speed() const { return speed_; }
  void play();
  void pause() { playing_ = false; }
  void setSpeed(double speed) { speed_ = speed; }
  /// Advances by wall_dt_us * speed while playing, feeding every event up to there; pauses at
  /// the end.
  void advance(std::int64_t wall_dt_us, Feed& feed);
  /// Jumps to t_s from the start: backwards resets the scene and feeds from the start again.
  /// Returns "" or why t_s is refused (outside 0..duration).
  std::string seek(double t_s, SceneState& scene, Feed& feed);

 private:
  void open();
  void feedUntil(std::int64_t utime, Feed& feed);

  std::string path_;
  std::unique_ptr<lcm::LogFile> log_;
  std::int64_t start_utime_ = 0, end_utime_ = 0, position_utime_ = 0, events_ = 0;
  bool playing_ = true;
  double speed_ = 1.0;
  bool pending_ = false;
  std::int64_t pending_utime_ = 0;
  std::string pending_channel_;
  std::vector<std::uint8_t> pending_data_;
};

/// HOLD and STOP from the page, through the DDS bridge's command checks and rate limit.
class Commands {
 public:
  Commands(const config::LcdrConfig& config, lcmio::Node& node, bool enabled);
  /// Returns the ack as JSON text {"type":"ack","cmd":...,"request_id":N,"result":"FORWARDED"|"REJECTED","reason":...}.
  std::string hold();
  std::string stop();
  bool enabled() const { return enabled_; }

 private:
  std::string ack(const char* cmd, std::int64_t id, const std::string& reason);
  std::int64_t nextRequestId();

  const config::LcdrConfig& config_;
  lcmio::Node& node_;
  bool enabled_;
  dds_bridge::TokenBucket bucket_;
  std::int64_t last_id_ = 0;
  std::int64_t& forwarded_;
  std::int64_t& rejected_;
};

/// The whole process; returns the exit code.
int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace lcdr::viewer
