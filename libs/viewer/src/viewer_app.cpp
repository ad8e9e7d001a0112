#include "lcdr/viewer/viewer_app.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
#include <set>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "lcdr/channels.h"
#include "lcdr/cli/service.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/planning/messages.h"
#include "lcdr/viewer/server.h"

#ifndef LCDR_VIEWER_WEB_DIR
#define LCDR_VIEWER_WEB_DIR ""
#endif

namespace lcdr::viewer {

using nlohmann::json;

namespace {

constexpr double kMinSpeed = 0.05, kMaxSpeed = 64.0;

template <class Msg>
int decodeInto(Msg& msg, const void* data, int size) {
  try {
    return msg.decode(data, 0, size);
  } catch (const std::exception&) {
    return -1;
  }
}

}  // namespace

// ---- Command line ---------------------------------------------------------------------------

bool parseCommandLine(const std::vector<std::string>& args, Options& o, int* exit_code, std::ostream& out,
                      std::ostream& err) {
  CLI::App app{"lcdr-viewer: the live 3D view of the LCDR in a browser (a running deployment, or a log with --log)",
               "lcdr-viewer"};
  o.config_path = LCDR_DEFAULT_CONFIG;
  o.web_root = LCDR_VIEWER_WEB_DIR;
  app.add_option("--config", o.config_path, "robot configuration (YAML): the geometry shown")->capture_default_str();
  app.add_option("--lcm-url", o.lcm_url, "LCM URL (default: $LCM_DEFAULT_URL, else loopback ttl=0)");
  app.add_option("--name", o.name, "process name in HEARTBEAT")->capture_default_str();
  app.add_option("--port", o.port, "TCP port of the page (0 = any free port, printed)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  app.add_option("--bind", o.bind_address, "address to listen on (another than loopback only when named here)")
      ->capture_default_str();
  app.add_option("--rate-hz", o.rate_hz, "scene frames per second to each page")
      ->check(CLI::Range(30.0, 60.0))
      ->capture_default_str();
  app.add_option("--log", o.log_path, "play this LCM log instead of listening to the bus")->check(CLI::ExistingFile);
  app.add_option("--speed", o.speed, "playback speed of --log")->check(CLI::Range(kMinSpeed, kMaxSpeed))->capture_default_str();
  app.add_flag("--paused", o.paused, "start --log paused");
  app.add_flag("--enable-control", o.enable_control, "offer HOLD and STOP on the page (live only)");
  app.add_option("--web-root", o.web_root, "directory of the page")->check(CLI::ExistingDirectory)->capture_default_str();
  app.add_option("--max-clients", o.max_clients, "pages connected at once")->check(CLI::Range(1, 1000))->capture_default_str();
  if (!cli::parseArgs(app, args, "lcdr-viewer", exit_code, out, err)) return false;
  const auto usage = [&](const std::string& what) {
    err << "lcdr-viewer: " << what << "\n";
    *exit_code = 2;
    return false;
  };
  if (o.name.empty()) return usage("--name must not be empty");
  if (!o.log_path.empty() && o.enable_control) return usage("--enable-control is for a live bus, not with --log");
  if (o.log_path.empty() && (app.count("--speed") > 0 || o.paused)) return usage("--speed and --paused need --log");
  if (o.web_root.empty()) return usage("--web-root is required (no page was built into this binary)");
  return true;
}

std::string parseClientMessage(const std::string& text, ClientMessage& out) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return "not JSON";
  if (!j.is_object()) return "not a JSON object";
  static const std::set<std::string> kKeys = {"cmd", "value", "t_s"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (kKeys.count(it.key()) == 0) return "unknown key '" + it.key().substr(0, 32) + "'";
  }
  if (!j.contains("cmd") || !j["cmd"].is_string()) return "cmd missing or not a string";
  const std::string cmd = j["cmd"].get<std::string>();
  const auto number = [&](const char* key, double lo, double hi, double* v) -> std::string {
    if (!j.contains(key) || !j[key].is_number()) return std::string(key) + " missing or not a number";
    *v = j[key].get<double>();
    if (!std::isfinite(*v) || *v < lo || *v > hi) {
      return std::string(key) + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + j[key].dump();
    }
    return {};
  };
  const auto only = [&](std::size_t keys) -> std::string {
    return j.size() == keys ? std::string() : "cmd '" + cmd + "' takes " + std::to_string(keys - 1) + " argument(s)";
  };
  using K = ClientMessage::Kind;
  if (cmd == "hold") { out.kind = K::kHold; return only(1); }
  if (cmd == "stop") { out.kind = K::kStop; return only(1); }
  if (cmd == "play") { out.kind = K::kPlay; return only(1); }
  if (cmd == "pause") { out.kind = K::kPause; return only(1); }
  if (cmd == "ping") { out.kind = K::kPing; return only(1); }
  if (cmd == "speed") {
    out.kind = K::kSpeed;
    if (std::string e = only(2); !e.empty()) return e;
    return number("value", kMinSpeed, kMaxSpeed, &out.value);
  }
  if (cmd == "seek") {
    out.kind = K::kSeek;
    if (std::string e = only(2); !e.empty()) return e;
    return number("t_s", 0.0, 1e9, &out.value);
  }
  return "unknown cmd '" + cmd.substr(0, 32) + "' (known: hold, stop, play, pause, speed, seek, ping)";
}

// ---- Feed -----------------------------------------------------------------------------------

Feed::Feed(SceneState& scene, lcmio::Node& node)
    : scene_(scene), node_(node), decode_errors_(node.counters()["decode_errors"]), rejected_(node.counters()["rejected_msgs"]) {
  for (const std::string& c : channels()) {
    counters_[c] = ChannelCounters{&node_.counters()["rx_" + c], &node_.counters()["rejected_" + c]};
  }
}

const std::vector<std::string>& Feed::channels() {
  static const std::vector<std::string> kChannels = {channels::SIM_TRUTH, channels::POSE_ESTIMATE,
                                                     channels::TRAJECTORY, channels::CONTROLLER_STATUS,
                                                     channels::CABLE_STATE, channels::CABLE_CMD,
                                                     channels::HEARTBEAT};
  return kChannels;
}

void Feed::dispatch(const std::string& channel, const void* data, int size, std::int64_t rx_us) {
  // One decode buffer per type, reused (the arrays keep their capacity).
  static thread_local sim_truth_t truth;
  static thread_local pose_estimate_t pose;
  static thread_local trajectory_t trajectory;
  static thread_local controller_status_t status;
  static thread_local cable_state_t state;
  static thread_local cable_cmd_t cmd;
  static thread_local heartbeat_t heartbeat;
  std::string error;
  int ok = -1;
  if (channel == channels::SIM_TRUTH) {
    if ((ok = decodeInto(truth, data, size)) >= 0) error = scene_.onSimTruth(truth, rx_us);
  } else if (channel == channels::POSE_ESTIMATE) {
    if ((ok = decodeInto(pose, data, size)) >= 0) error = scene_.onPoseEstimate(pose, rx_us);
  } else if (channel == channels::TRAJECTORY) {
    if ((ok = decodeInto(trajectory, data, size)) >= 0) error = scene_.onTrajectory(trajectory, rx_us);
  } else if (channel == channels::CONTROLLER_STATUS) {
    if ((ok = decodeInto(status, data, size)) >= 0) error = scene_.onControllerStatus(status, rx_us);
  } else if (channel == channels::CABLE_STATE) {
    if ((ok = decodeInto(state, data, size)) >= 0) error = scene_.onCableState(state, rx_us);
  } else if (channel == channels::CABLE_CMD) {
    if ((ok = decodeInto(cmd, data, size)) >= 0) error = scene_.onCableCmd(cmd, rx_us);
  } else if (channel == channels::HEARTBEAT) {
    if ((ok = decodeInto(heartbeat, data, size)) >= 0) error = scene_.onHeartbeat(heartbeat, rx_us);
  } else {
    return;   // a channel the viewer does not show
  }
  if (ok < 0) {
    ++decode_errors_;
    node_.setError("could not decode a message on " + channel);
    return;
  }
  const ChannelCounters& c = counters_.find(channel)->second;   // every channel dispatched has its entry
  ++*c.rx;
  if (!error.empty()) {
    ++rejected_;
    ++*c.rejected;
    node_.setError(channel + " rejected: " + error);
  }
}

// ---- LogPlayer ------------------------------------------------------------------------------

LogPlayer::LogPlayer(std::string path) : path_(std::move(path)) {
  open();
  bool first = true;
  while (const lcm::LogEvent* e = log_->readNextEvent()) {
    if (first) start_utime_ = e->timestamp;
    first = false;
    end_utime_ = std::max(end_utime_, e->timestamp);
    ++events_;
  }
  if (events_ == 0) throw std::runtime_error("log " + path_ + " holds no event");
  open();
  position_utime_ = start_utime_;
}

void LogPlayer::open() {
  log_ = std::make_unique<lcm::LogFile>(path_, "r");
  if (!log_->good()) throw std::runtime_error("cannot read the log " + path_);
  pending_ = false;
}

void LogPlayer::play() {
  if (position_utime_ >= end_utime_) return;   // at the end: seek first
  playing_ = true;
}

void LogPlayer::feedUntil(std::int64_t utime, Feed& feed) {
  for (;;) {
    if (!pending_) {
      const lcm::LogEvent* e = log_->readNextEvent();
      if (e == nullptr) break;
      pending_ = true;
      pending_utime_ = e->timestamp;
      pending_channel_ = e->channel;
      const auto* bytes = static_cast<const std::uint8_t*>(e->data);
      pending_data_.assign(bytes, bytes + e->datalen);
    }
    if (pending_utime_ > utime) break;
    feed.dispatch(pending_channel_, pending_data_.data(), static_cast<int>(pending_data_.size()), pending_utime_);
    pending_ = false;
  }
  position_utime_ = std::min(utime, end_utime_);
}

void LogPlayer::advance(std::int64_t wall_dt_us, Feed& feed) {
  if (!playing_) return;
  const auto step = static_cast<std::int64_t>(static_cast<double>(wall_dt_us) * speed_);
  feedUntil(position_utime_ + std::max<std::int64_t>(step, 0), feed);
  if (position_utime_ >= end_utime_) playing_ = false;
}

std::string LogPlayer::seek(double t_s, SceneState& scene, Feed& feed) {
  if (!std::isfinite(t_s) || t_s < 0.0 || t_s > duration_s()) {
    return "seek time must be in [0, " + std::to_string(duration_s()) + "] s, got " + std::to_string(t_s);
  }
  const std::int64_t target = start_utime_ + static_cast<std::int64_t>(std::llround(t_s * 1e6));
  if (target < position_utime_) {
    scene.reset();
    open();
    position_utime_ = start_utime_;
  }
  feedUntil(target, feed);
  return {};
}

// ---- Commands -------------------------------------------------------------------------------

Commands::Commands(const config::LcdrConfig& config, lcmio::Node& node, bool enabled)
    : config_(config),
      node_(node),
      enabled_(enabled),
      bucket_(config.dds.max_commands_per_s, config.dds.command_burst),
      forwarded_(node.counters()["commands_forwarded"]),
      rejected_(node.counters()["commands_rejected"]) {}

std::int64_t Commands::nextRequestId() {
  // Like lcdr-mission's: unique across processes by the pid, across calls by the clock.
  const std::int64_t id = (lcmio::wallUtime() / 1000) * 100000 + static_cast<std::int64_t>(::getpid()) % 100000;
  last_id_ = std::max(id, last_id_ + 1);
  return last_id_;
}

std::string Commands::ack(const char* cmd, std::int64_t id, const std::string& reason) {
  if (reason.empty()) {
    ++forwarded_;
  } else {
    ++rejected_;
    node_.setError(std::string("page command ") + cmd + " rejected: " + reason);
  }
  return json{{"type", "ack"}, {"cmd", cmd}, {"request_id", id}, {"result", reason.empty() ? "FORWARDED" : "REJECTED"},
              {"reason", reason}}
      .dump();
}

std::string Commands::hold() {
  if (!enabled_) return ack("hold", 0, "operator control is off (start lcdr-viewer with --enable-control)");
  if (!bucket_.take(lcmio::monotonicUtime())) return ack("hold", 0, "rate limit (dds.max_commands_per_s)");
  dds_bridge::ModeCommand command;
  command.request_id = nextRequestId();
  command.mode = control_mode_t::MODE_HOLD;
  command.requester = node_.name();
  if (std::string e = dds_bridge::validateMode(command); !e.empty()) return ack("hold", command.request_id, e);
  control_mode_t msg{};
  msg.utime = lcmio::wallUtime();
  msg.mode = control_mode_t::MODE_HOLD;
  msg.reason = node_.name() + ": operator HOLD from the page (request " + std::to_string(command.request_id) + ")";
  node_.publish(channels::CONTROL_MODE, msg);
  return ack("hold", command.request_id, "");
}

std::string Commands::stop() {
  if (!enabled_) return ack("stop", 0, "operator control is off (start lcdr-viewer with --enable-control)");
  if (!bucket_.take(lcmio::monotonicUtime())) return ack("stop", 0, "rate limit (dds.max_commands_per_s)");
  dds_bridge::MissionCommand command;
  command.kind = static_cast<int>(planning::MissionKind::kStop);
  command.request.kind = planning::MissionKind::kStop;
  command.request.request_id = nextRequestId();
  command.requester = node_.name();
  if (std::string e = dds_bridge::validateMission(command, config_); !e.empty()) {
    return ack("stop", command.request.request_id, e);
  }
  mission_request_t msg = planning::toMessage(command.request);
  msg.utime = lcmio::wallUtime();
  node_.publish(channels::MISSION_REQUEST, msg);
  return ack("stop", command.request.request_id, "");
}

}  // namespace lcdr::viewer
