// The viewer's HTTP + WebSocket server over real loopback sockets (port 0: a free one): files
// only from the page's directory (404 for anything else, no traversal), WebSocket only on /ws
// from its own origin, malformed frames, 50 clients at once, and a client that never reads
// (its frames are dropped, the others keep theirs).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "lcdr/testing/process.h"
#include "lcdr/viewer/server.h"
#include "ws_client.h"

namespace lcdr::viewer {
namespace {

namespace fs = std::filesystem;
using namespace test_client;

// Large enough that a client that never reads fills the loopback socket buffers within a second.
constexpr std::size_t kFrameBytes = 200000;

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root = fs::path(dir.path()) / "web";
    fs::create_directories(root / "three");
    std::ofstream(root / "index.html") << "<html>viewer</html>";
    std::ofstream(root / "three" / "three.module.js") << "export const x = 1;";
    std::ofstream(fs::path(dir.path()) / "secret.txt") << "secret";
    ServerOptions o;
    o.web_root = root.string();
    o.max_clients = 64;
    o.max_buffered_bytes = 64 * 1024;
    server = std::make_unique<Server>(io, o, counters, [this](Server::ClientId id, const std::string& text) {
      ++messages;
      server->send(id, "echo " + text);
    });
    port = server->port();
    // The frame timer: 20 Hz, a kFrameBytes frame to each client that can take one.
    tick = [this] {
      timer.expires_after(std::chrono::milliseconds(50));
      timer.async_wait([this](const std::error_code& ec) {
        if (ec || stopping) return;
        server->broadcast([](Server::ClientId, Cursor&) { return std::string(kFrameBytes, 'x'); });
        tick();
      });
    };
    tick();
    thread = std::thread([this] { io.run(); });
  }
  void TearDown() override {
    asio::post(io, [this] {
      stopping = true;
      timer.cancel();
      server->stop();
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    io.stop();
    thread.join();
    server.reset();
  }
  std::int64_t counter(const std::string& name) {
    std::int64_t v = 0;
    std::atomic<bool> done{false};
    asio::post(io, [&] {
      v = counters.value(name);
      done = true;
    });
    while (!done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return v;
  }

  testing::TempDir dir;
  fs::path root;
  asio::io_context io;
  asio::steady_timer timer{io};
  std::function<void()> tick;
  bool stopping = false;
  lcmio::Counters counters;
  std::unique_ptr<Server> server;
  std::atomic<int> messages{0};
  int port = 0;
  std::thread thread;
};

TEST_F(ServerTest, ServesOnlyThePagesFiles) {
  ASSERT_GT(port, 0);
  std::string r = get(port, "GET / HTTP/1.1");
  EXPECT_EQ(status(r), 200) << r.substr(0, 200);
  EXPECT_NE(r.find("<html>viewer</html>"), std::string::npos);
  EXPECT_NE(r.find("text/html"), std::string::npos);
  r = get(port, "GET /three/three.module.js?v=1 HTTP/1.1");
  EXPECT_EQ(status(r), 200);
  EXPECT_NE(r.find("text/javascript"), std::string::npos);
  for (const char* path : {"/nope", "/../secret.txt", "/three/../../secret.txt", "/%2e%2e/secret.txt", "//etc/passwd",
                           "/index.html/..", "/three"}) {
    r = get(port, std::string("GET ") + path + " HTTP/1.1");
    EXPECT_EQ(status(r), 404) << path << ": " << r.substr(0, 100);
    EXPECT_EQ(r.find("secret"), std::string::npos) << path;
  }
  EXPECT_EQ(status(get(port, "POST / HTTP/1.1", "Content-Length: 0\r\n")), 405);
  EXPECT_GE(counter("http_404"), 7);
  EXPECT_EQ(counter("http_405"), 1);
}

TEST_F(ServerTest, WebSocketOnlyOnWsAndFromItsOwnOrigin) {
  std::string r;
  int fd = wsOpen(port, "http://127.0.0.1:" + std::to_string(port), &r);
  ASSERT_GE(fd, 0) << r;
  EXPECT_EQ(wsRead(fd).size(), kFrameBytes);
  sendAll(fd, wsFrame(0x81, R"({"cmd":"ping"})"));
  std::string echo;
  for (int i = 0; i < 50 && echo.rfind("echo", 0) != 0; ++i) echo = wsRead(fd);
  EXPECT_EQ(echo, R"(echo {"cmd":"ping"})");
  ::close(fd);
  EXPECT_LT(wsOpen(port, "http://evil.example", &r), 0);
  EXPECT_EQ(status(r), 403);
  const int other = connectTo(port);
  sendAll(other, "GET /other HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                 "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
  EXPECT_EQ(status(readHttp(other)), 404);
  ::close(other);
}

TEST_F(ServerTest, MalformedFramesCloseThatClientOnly) {
  const std::vector<std::string> bad = {
      wsFrame(0x81, "unmasked", false),          // a client frame must be masked
      wsFrame(0xF1, "rsv bits"),                 // reserved bits without an extension
      wsFrame(0x83, "opcode 3"),                 // a reserved opcode
      wsFrame(0x82, "binary"),                   // binary: the viewer takes text only
      std::string("\x81\xff\x7f\xff\xff\xff\xff\xff\xff\xff\x01\x02\x03\x04", 14),   // a length of 2^63 - 1 bytes
      std::string("\x81\xfe\x10\x01\x01\x02\x03\x04", 8) + std::string(4097, 'a'),   // over 4096 bytes
      wsFrame(0x81, "\xff\xfe not utf-8"),
  };
  for (std::size_t k = 0; k < bad.size(); ++k) {
    const std::string& frame = bad[k];
    const int fd = wsOpen(port, "");
    ASSERT_GE(fd, 0);
    sendAll(fd, frame);
    // The server closes this connection (reads return close / EOF soon).
    bool closed = false;
    for (int i = 0; i < 200 && !closed; ++i) closed = wsRead(fd).empty();
    EXPECT_TRUE(closed) << "bad frame " << k;
    ::close(fd);
  }
  EXPECT_EQ(messages.load(), 0);
  EXPECT_GE(counter("ws_bad_frames"), 5);
  // Still serving.
  const int fd = wsOpen(port, "");
  ASSERT_GE(fd, 0);
  EXPECT_EQ(wsRead(fd).size(), kFrameBytes);
  ::close(fd);
  EXPECT_EQ(status(get(port, "GET / HTTP/1.1")), 200);
}

TEST_F(ServerTest, FiftyClientsAtOnceAndASlowOneOnlyLosesFrames) {
  std::vector<int> fds;
  for (int i = 0; i < 50; ++i) {
    const int fd = wsOpen(port, "");
    ASSERT_GE(fd, 0) << "client " << i;
    fds.push_back(fd);
  }
  for (int fd : fds) EXPECT_EQ(wsRead(fd).size(), kFrameBytes);
  EXPECT_EQ(counter("ws_clients"), 50);
  for (int fd : fds) ::close(fd);
  // A client that never reads: its socket buffers fill, then frames are dropped for it; a
  // reading client beside it gets frames all along.
  const int slow = wsOpen(port, "");
  const int fine = wsOpen(port, "");
  ASSERT_GE(slow, 0);
  ASSERT_GE(fine, 0);
  int got = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3)) got += wsRead(fine).size() == kFrameBytes ? 1 : 0;
  const std::int64_t dropped = counter("frames_dropped");
  std::printf("slow client: %lld frames dropped; the reading client got %d frames in 3 s\n",
              static_cast<long long>(dropped), got);
  EXPECT_GT(dropped, 0);
  EXPECT_GT(got, 10);
  ::close(slow);
  ::close(fine);
}

}  // namespace
}  // namespace lcdr::viewer
