// lcdr-viewer's HTTP + WebSocket server (websocketpp on standalone asio), single-threaded: it
// runs on the caller's asio::io_context, with the LCM file descriptor and the frame timer on the
// same context, so the scene needs no locks.
//
// HTTP: GET / HEAD of exactly the files found under web_root at start-up (read into memory
// then; "/" is index.html). Any other path is 404, any other method 405: a request never
// reaches the file system, so there is no path to traverse.
// WebSocket: only on /ws, only from a page of this server (an Origin header, which browsers
// always send, must be http://<the Host header>), at most max_clients at once (503 beyond).
// Incoming frames: text only, at most max_frame_bytes (websocketpp closes the connection with
// 1009 beyond); each is handed to the message handler, which validates it.
// Outgoing: broadcast() asks each client for a frame only when its connection has less than
// max_buffered_bytes not yet written; a slow client so skips frames (the newest state wins at
// its next frame) and never grows a queue.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include <asio.hpp>

#include "lcdr/lcmio/node.h"
#include "lcdr/viewer/scene.h"

namespace lcdr::viewer {

struct ServerOptions {
  std::string bind_address = "127.0.0.1";
  int port = 0;                       ///< 0 = any free port (see Server::port())
  std::string web_root;               ///< directory with index.html
  std::size_t max_clients = 64;
  std::size_t max_frame_bytes = 4096;
  std::size_t max_buffered_bytes = 256 * 1024;
};

/// Reads every regular file under `root` (recursively) into memory, keyed by its URL path
/// ("/index.html", "/three/three.module.js", ...). Throws std::runtime_error if root has no
/// index.html.
std::map<std::string, std::string> loadWebRoot(const std::string& root);

/// The Content-Type for a file name (by extension; application/octet-stream if unknown).
std::string contentType(const std::string& path);

/// The normalised request path of an HTTP resource ("/a/b?x" -> "/a/b", "/" -> "/index.html"),
/// or "" if it is not an absolute path of printable characters up to 512 long.
std::string requestPath(const std::string& resource);

/// Whether a WebSocket handshake's Origin may connect: empty (a non-browser client), or
/// "http://" + host exactly.
bool originAllowed(const std::string& origin, const std::string& host);

class Server {
 public:
  using ClientId = std::uint64_t;
  /// A text frame from a client (already size- and opcode-checked).
  using MessageHandler = std::function<void(ClientId, const std::string&)>;
  /// Called for each client that can take a frame now; returns the frame ("" = nothing to send).
  using FrameMaker = std::function<std::string(ClientId, Cursor&)>;

  /// Binds and listens (throws std::runtime_error naming the address and port on failure).
  /// Counters (in `counters`, reported in HEARTBEAT): ws_clients, ws_connections, ws_rejected,
  /// ws_rx_frames, ws_bad_frames, frames_sent, frames_dropped, http_200, http_404, http_405.
  Server(asio::io_context& io, ServerOptions options, lcmio::Counters& counters, MessageHandler on_message);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;
  std::size_t clients() const;
  void broadcast(const FrameMaker& make);
  void send(ClientId client, const std::string& text);
  /// Counts a client frame the handler found invalid (ws_bad_frames).
  void countBadFrame();
  /// Stops listening and closes every connection.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lcdr::viewer
