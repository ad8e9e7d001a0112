#include "lcdr/viewer/server.h"

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace lcdr::viewer {

namespace fs = std::filesystem;

namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;

}  // namespace

std::map<std::string, std::string> loadWebRoot(const std::string& root) {
  std::map<std::string, std::string> files;
  std::error_code ec;
  const fs::path base = fs::weakly_canonical(root, ec);
  if (ec || !fs::is_directory(base)) throw std::runtime_error("web root " + root + " is not a directory");
  for (auto it = fs::recursive_directory_iterator(base, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    std::ifstream in(it->path(), std::ios::binary);
    std::ostringstream body;
    body << in.rdbuf();
    files["/" + fs::relative(it->path(), base).generic_string()] = body.str();
  }
  if (files.count("/index.html") == 0) throw std::runtime_error("web root " + root + " has no index.html");
  return files;
}

std::string contentType(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  return "application/octet-stream";
}

std::string requestPath(const std::string& resource) {
  if (resource.empty() || resource.size() > 512 || resource[0] != '/') return {};
  for (char c : resource) {
    if (static_cast<unsigned char>(c) < 0x21 || static_cast<unsigned char>(c) > 0x7e) return {};
  }
  std::string path = resource.substr(0, resource.find_first_of("?#"));
  if (path == "/") path = "/index.html";
  return path;
}

bool originAllowed(const std::string& origin, const std::string& host) {
  return origin.empty() || (!host.empty() && origin == "http://" + host);
}

struct Server::Impl {
  Impl(asio::io_context& io, ServerOptions o, lcmio::Counters& c, MessageHandler handler)
      : options(std::move(o)),
        files(loadWebRoot(options.web_root)),
        on_message(std::move(handler)),
        clients_counter(c["ws_clients"]),
        connections(c["ws_connections"]),
        rejected(c["ws_rejected"]),
        rx_frames(c["ws_rx_frames"]),
        bad_frames(c["ws_bad_frames"]),
        frames_sent(c["frames_sent"]),
        frames_dropped(c["frames_dropped"]),
        http_200(c["http_200"]),
        http_404(c["http_404"]),
        http_405(c["http_405"]) {
    ws.clear_access_channels(websocketpp::log::alevel::all);
    ws.clear_error_channels(websocketpp::log::elevel::all);
    ws.init_asio(&io);
    ws.set_reuse_addr(true);
    ws.set_max_message_size(options.max_frame_bytes);
    ws.set_max_http_body_size(options.max_frame_bytes);
    ws.set_http_handler([this](Hdl h) { onHttp(h); });
    ws.set_validate_handler([this](Hdl h) { return onValidate(h); });
    ws.set_open_handler([this](Hdl h) {
      const ClientId id = next_id++;
      clients[h] = Client{id, Cursor{}};
      ids[id] = h;
      ++connections;
      clients_counter = static_cast<std::int64_t>(clients.size());
    });
    const auto closed = [this](Hdl h) {
      auto it = clients.find(h);
      if (it != clients.end()) {
        ids.erase(it->second.id);
        clients.erase(it);
      }
      clients_counter = static_cast<std::int64_t>(clients.size());
    };
    ws.set_close_handler([this, closed](Hdl h) {
      // Closed by us for what the client sent: a protocol error (unmasked, reserved bits or
      // opcode), invalid UTF-8, a frame too big, or binary data.
      std::error_code ec;
      WsServer::connection_ptr con = ws.get_con_from_hdl(h, ec);
      if (!ec) {
        const auto code = con->get_local_close_code();
        namespace cs = websocketpp::close::status;
        if (code == cs::protocol_error || code == cs::unsupported_data || code == cs::invalid_payload ||
            code == cs::policy_violation || code == cs::message_too_big) {
          ++bad_frames;
        }
      }
      closed(h);
    });
    ws.set_fail_handler([this, closed](Hdl h) {
      ++bad_frames;   // a failed handshake or a protocol error (malformed frame)
      closed(h);
    });
    ws.set_message_handler([this](Hdl h, WsServer::message_ptr msg) {
      auto it = clients.find(h);
      if (it == clients.end()) return;
      ++rx_frames;
      if (msg->get_opcode() != websocketpp::frame::opcode::text) {
        std::error_code ec;   // counted by the close handler
        ws.close(h, websocketpp::close::status::unsupported_data, "text frames only", ec);
        return;
      }
      on_message(it->second.id, msg->get_payload());
    });
    std::error_code ec;
    const asio::ip::address address = asio::ip::make_address(options.bind_address, ec);
    if (ec) throw std::runtime_error("--bind " + options.bind_address + " is not an IP address: " + ec.message());
    ws.listen(asio::ip::tcp::endpoint(address, static_cast<unsigned short>(options.port)), ec);
    if (ec) {
      throw std::runtime_error("cannot listen on " + options.bind_address + ":" + std::to_string(options.port) + ": " +
                               ec.message());
    }
    ws.start_accept(ec);
    if (ec) throw std::runtime_error("cannot accept on " + options.bind_address + ": " + ec.message());
  }

  void onHttp(Hdl h) {
    WsServer::connection_ptr con = ws.get_con_from_hdl(h);
    if (con->get_request().get_method() != "GET") {
      ++http_405;
      con->set_status(websocketpp::http::status_code::method_not_allowed);
      con->append_header("Allow", "GET");
      con->set_body("method not allowed\n");
      return;
    }
    const std::string path = requestPath(con->get_resource());
    auto it = files.find(path);
    if (it == files.end()) {
      ++http_404;
      con->set_status(websocketpp::http::status_code::not_found);
      con->append_header("Content-Type", "text/plain; charset=utf-8");
      con->set_body("not found\n");
      return;
    }
    ++http_200;
    con->set_status(websocketpp::http::status_code::ok);
    con->append_header("Content-Type", contentType(path));
    con->append_header("Cache-Control", "no-cache");
    con->set_body(it->second);
  }

  bool onValidate(Hdl h) {
    WsServer::connection_ptr con = ws.get_con_from_hdl(h);
    if (requestPath(con->get_resource()) != "/ws") {
      ++rejected;
      con->set_status(websocketpp::http::status_code::not_found);
      return false;
    }
    if (!originAllowed(con->get_request_header("Origin"), con->get_request_header("Host"))) {
      ++rejected;
      con->set_status(websocketpp::http::status_code::forbidden);
      return false;
    }
    if (clients.size() >= options.max_clients) {
      ++rejected;
      con->set_status(websocketpp::http::status_code::service_unavailable);
      return false;
    }
    return true;
  }

  struct Client {
    ClientId id;
    Cursor cursor;
  };

  ServerOptions options;
  std::map<std::string, std::string> files;
  MessageHandler on_message;
  WsServer ws;
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;
  std::map<ClientId, Hdl> ids;
  ClientId next_id = 1;
  std::int64_t& clients_counter;
  std::int64_t& connections;
  std::int64_t& rejected;
  std::int64_t& rx_frames;
  std::int64_t& bad_frames;
  std::int64_t& frames_sent;
  std::int64_t& frames_dropped;
  std::int64_t& http_200;
  std::int64_t& http_404;
  std::int64_t& http_405;
};

Server::Server(asio::io_context& io, ServerOptions options, lcmio::Counters& counters, MessageHandler on_message)
    : impl_(std::make_unique<Impl>(io, std::move(options), counters, std::move(on_message))) {}

Server::~Server() { stop(); }

int Server::port() const {
  std::error_code ec;
  const auto ep = impl_->ws.get_local_endpoint(ec);
  return ec ? -1 : ep.port();
}

std::size_t Server::clients() const { return impl_->clients.size(); }

void Server::broadcast(const FrameMaker& make) {
  for (auto& [hdl, client] : impl_->clients) {
    std::error_code ec;
    WsServer::connection_ptr con = impl_->ws.get_con_from_hdl(hdl, ec);
    if (ec || con->get_state() != websocketpp::session::state::open) continue;
    if (con->get_buffered_amount() > impl_->options.max_buffered_bytes) {
      ++impl_->frames_dropped;
      continue;
    }
    const std::string frame = make(client.id, client.cursor);
    if (frame.empty()) continue;
    impl_->ws.send(hdl, frame, websocketpp::frame::opcode::text, ec);
    if (!ec) ++impl_->frames_sent;
  }
}

void Server::send(ClientId client, const std::string& text) {
  auto it = impl_->ids.find(client);
  if (it == impl_->ids.end()) return;
  std::error_code ec;
  impl_->ws.send(it->second, text, websocketpp::frame::opcode::text, ec);
}

void Server::countBadFrame() { ++impl_->bad_frames; }

void Server::stop() {
  if (!impl_) return;
  std::error_code ec;
  if (impl_->ws.is_listening()) impl_->ws.stop_listening(ec);
  for (auto& [hdl, client] : impl_->clients) {
    impl_->ws.close(hdl, websocketpp::close::status::going_away, "viewer stopping", ec);
  }
}

}  // namespace lcdr::viewer
