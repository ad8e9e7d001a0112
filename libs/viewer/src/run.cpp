// lcdr-viewer's process: one thread, one asio::io_context for the LCM socket, the web server
// and the timers, so the scene needs no locks and the LCM receive never waits for a browser.
#include <unistd.h>

#include <chrono>
#include <iostream>
#include <memory>

#include <asio.hpp>
#include <nlohmann/json.hpp>

#include "lcdr/viewer/server.h"
#include "lcdr/viewer/viewer_app.h"

namespace lcdr::viewer {

namespace {

using nlohmann::json;

struct RawSub {
  Feed* feed;
  void handle(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    feed->dispatch(channel, rbuf->data, static_cast<int>(rbuf->data_size), lcmio::monotonicUtime());
  }
};

}  // namespace

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  Options o;
  int code = 0;
  if (!parseCommandLine(args, o, &code, out, err)) return code;
  config::LcdrConfig config;
  try {
    config = config::loadConfig(o.config_path);
  } catch (const config::ConfigError& e) {
    err << "lcdr-viewer: " << e.what() << "\n";
    return 2;
  }
  const bool live = o.log_path.empty();
  lcmio::installStopSignals();
  try {
    // A log plays without touching any bus: its HEARTBEAT goes to memq://.
    lcmio::Node node(o.name, live ? lcmio::lcmUrl(o.lcm_url) : "memq://");
    SceneState scene(config);
    Feed feed(scene, node);
    Commands commands(config, node, o.enable_control && live);
    std::unique_ptr<LogPlayer> player;
    if (!live) {
      player = std::make_unique<LogPlayer>(o.log_path);
      player->setSpeed(o.speed);
      if (o.paused) player->pause();
    }

    asio::io_context io;
    ServerOptions so;
    so.bind_address = o.bind_address;
    so.port = o.port;
    so.web_root = o.web_root;
    so.max_clients = static_cast<std::size_t>(o.max_clients);
    Server* server_ptr = nullptr;
    Server server(io, so, node.counters(), [&](Server::ClientId client, const std::string& text) {
      ClientMessage m;
      std::string error = parseClientMessage(text, m);
      std::string reply;
      using K = ClientMessage::Kind;
      if (error.empty()) {
        switch (m.kind) {
          case K::kHold: reply = commands.hold(); break;
          case K::kStop: reply = commands.stop(); break;
          case K::kPing: reply = R"({"type":"pong"})"; break;
          case K::kPlay:
          case K::kPause:
          case K::kSpeed:
          case K::kSeek:
            if (!player) {
              error = "playback commands need --log";
            } else if (m.kind == K::kPlay) {
              player->play();
            } else if (m.kind == K::kPause) {
              player->pause();
            } else if (m.kind == K::kSpeed) {
              player->setSpeed(m.value);
            } else {
              error = player->seek(m.value, scene, feed);
            }
            break;
        }
      }
      if (!error.empty()) {
        server_ptr->countBadFrame();
        reply = json{{"type", "error"}, {"reason", error}}.dump();
      }
      if (!reply.empty()) server_ptr->send(client, reply);
    });
    server_ptr = &server;

    std::vector<std::unique_ptr<RawSub>> subs;
    std::unique_ptr<asio::posix::stream_descriptor> lcm_fd;
    std::function<void()> arm_lcm;
    if (live) {
      for (const std::string& c : Feed::channels()) {
        subs.push_back(std::make_unique<RawSub>(RawSub{&feed}));
        node.lcm().subscribe(c, &RawSub::handle, subs.back().get());
      }
      lcm_fd = std::make_unique<asio::posix::stream_descriptor>(io, ::dup(node.lcm().getFileno()));
      arm_lcm = [&] {
        lcm_fd->async_wait(asio::posix::stream_descriptor::wait_read, [&](const std::error_code& ec) {
          if (ec) return;
          // Everything that is there now, but never more than a bounded burst before the web
          // side gets its turn.
          for (int i = 0; i < 2000 && node.lcm().handleTimeout(0) > 0; ++i) {
          }
          arm_lcm();
        });
      };
      arm_lcm();
    }

    const auto period = std::chrono::microseconds(static_cast<std::int64_t>(1e6 / o.rate_hz));
    asio::steady_timer frame_timer(io);
    auto next_frame = std::chrono::steady_clock::now();
    std::int64_t last_frame_mono = lcmio::monotonicUtime();
    const std::string mode = live ? "live" : "log";
    std::function<void()> arm_frame = [&] {
      next_frame += period;
      const auto now = std::chrono::steady_clock::now();
      if (next_frame < now) next_frame = now;   // after a stall: no burst of frames
      frame_timer.expires_at(next_frame);
      frame_timer.async_wait([&](const std::error_code& ec) {
        if (ec) return;
        const std::int64_t mono = lcmio::monotonicUtime();
        if (player) player->advance(mono - last_frame_mono, feed);
        last_frame_mono = mono;
        json app{{"mode", mode},
                 {"control_enabled", commands.enabled()},
                 {"rate_hz", o.rate_hz},
                 {"clients", server.clients()},
                 {"rejected_msgs", node.counters().value("rejected_msgs")}};
        if (player) {
          app["log"] = {{"path", o.log_path},
                        {"duration_s", player->duration_s()},
                        {"position_s", player->position_s()},
                        {"playing", player->playing()},
                        {"speed", player->speed()}};
        }
        const std::string extra = app.dump();
        const std::int64_t now_us = player ? player->positionUtime() : mono;
        server.broadcast([&](Server::ClientId, Cursor& cursor) { return scene.frameJson(cursor, now_us, extra); });
        arm_frame();
      });
    };
    arm_frame();

    asio::steady_timer heartbeat_timer(io);
    std::function<void()> arm_heartbeat = [&] {
      // The rate every NodeLoop keeps; the viewer's loop is asio's (the web server shares it).
      heartbeat_timer.expires_after(std::chrono::microseconds(static_cast<std::int64_t>(1e6 / config.rates.heartbeat_rate_hz)));
      heartbeat_timer.async_wait([&](const std::error_code& ec) {
        if (ec) return;
        if (lcmio::stopRequested()) {
          node.setState(heartbeat_t::STATE_STOPPING);
          node.publishHeartbeat();
          server.stop();
          io.stop();
          return;
        }
        node.publishHeartbeat();
        arm_heartbeat();
      });
    };
    node.setState(heartbeat_t::STATE_RUNNING);
    node.publishHeartbeat();
    arm_heartbeat();

    out << "lcdr-viewer: serving http://" << o.bind_address << ":" << server.port() << "/ ("
        << (live ? "live on " + node.url() : "log " + o.log_path) << (commands.enabled() ? ", control: HOLD and STOP" : ", read-only")
        << ")" << std::endl;
    io.run();
    const lcmio::Counters& c = node.counters();
    out << "lcdr-viewer: stopped: frames sent " << c.value("frames_sent") << ", dropped " << c.value("frames_dropped")
        << ", connections " << c.value("ws_connections") << ", bad client frames " << c.value("ws_bad_frames")
        << ", rejected messages " << c.value("rejected_msgs") << std::endl;
    return 0;
  } catch (const std::exception& e) {
    err << "lcdr-viewer: " << e.what() << std::endl;
    return 1;
  }
}

}  // namespace lcdr::viewer
