// A minimal HTTP and WebSocket client over blocking loopback sockets for the viewer's tests:
// it can send what a browser never would (unmasked or oversized frames, reserved opcodes).
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <string>

namespace lcdr::viewer::test_client {

inline int connectTo(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval tv{2, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

inline void sendAll(int fd, const std::string& s) {
  std::size_t off = 0;
  while (off < s.size()) {
    const ssize_t n = ::send(fd, s.data() + off, s.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return;
    off += static_cast<std::size_t>(n);
  }
}

// Reads until the peer closes, the headers end (and the body of Content-Length is in), or 2 s.
inline std::string readHttp(int fd) {
  std::string r;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    r.append(buf, static_cast<std::size_t>(n));
    const std::size_t end = r.find("\r\n\r\n");
    if (end == std::string::npos) continue;
    const std::size_t cl = r.find("Content-Length: ");
    if (cl == std::string::npos || cl > end) break;
    if (r.size() >= end + 4 + std::stoul(r.substr(cl + 16))) break;
  }
  return r;
}

inline std::string get(int port, const std::string& request_line, const std::string& extra = "") {
  const int fd = connectTo(port);
  if (fd < 0) return "no connection";
  sendAll(fd, request_line + "\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n" + extra + "\r\n");
  const std::string r = readHttp(fd);
  ::close(fd);
  return r;
}

inline int status(const std::string& response) {
  return response.size() > 12 ? std::atoi(response.substr(9, 3).c_str()) : -1;
}

// A WebSocket handshake; returns the socket (or -1) and the response in *response.
inline int wsOpen(int port, const std::string& origin, std::string* response = nullptr) {
  const int fd = connectTo(port);
  if (fd < 0) return -1;
  sendAll(fd, "GET /ws HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                  "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                  "Sec-WebSocket-Version: 13\r\n" +
                  (origin.empty() ? "" : "Origin: " + origin + "\r\n") + "\r\n");
  std::string r;
  char c;
  while (r.find("\r\n\r\n") == std::string::npos && ::recv(fd, &c, 1, 0) == 1) r += c;
  if (response) *response = r;
  if (status(r) != 101) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// One server frame (unmasked); "" on close or timeout.
inline std::string wsRead(int fd) {
  unsigned char h[2];
  if (::recv(fd, h, 2, MSG_WAITALL) != 2) return {};
  std::uint64_t len = h[1] & 0x7f;
  if (len == 126) {
    unsigned char e[2];
    if (::recv(fd, e, 2, MSG_WAITALL) != 2) return {};
    len = (std::uint64_t{e[0]} << 8) | e[1];
  } else if (len == 127) {
    unsigned char e[8];
    if (::recv(fd, e, 8, MSG_WAITALL) != 8) return {};
    len = 0;
    for (unsigned char b : e) len = (len << 8) | b;
  }
  std::string payload(len, '\0');
  if (len > 0 && ::recv(fd, payload.data(), len, MSG_WAITALL) != static_cast<ssize_t>(len)) return {};
  if ((h[0] & 0x0f) == 0x8) return {};   // close
  return payload;
}

// A masked client frame (small payloads only).
inline std::string wsFrame(unsigned char first, const std::string& payload, bool mask = true) {
  std::string f;
  f += static_cast<char>(first);
  f += static_cast<char>((mask ? 0x80 : 0) | static_cast<unsigned char>(payload.size()));
  const unsigned char key[4] = {1, 2, 3, 4};
  if (mask) f.append(reinterpret_cast<const char*>(key), 4);
  for (std::size_t i = 0; i < payload.size(); ++i) f += static_cast<char>(payload[i] ^ (mask ? key[i % 4] : 0));
  return f;
}

}  // namespace lcdr::viewer::test_client
