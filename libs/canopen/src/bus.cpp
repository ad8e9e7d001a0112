#include "lcdr/canopen/bus.h"

#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

namespace lcdr::canopen {
namespace {

std::string errnoText(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

sockaddr_un unixAddress(const std::string& path) {
  sockaddr_un addr;
  std::memset(&addr, 0, sizeof addr);
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof addr.sun_path) {
    throw BusError("unix bus path '" + path + "' must be 1.." + std::to_string(sizeof addr.sun_path - 1) +
                   " characters");
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  return addr;
}

int openSocketCan(const std::string& ifname, std::string* why) {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    *why = "the kernel has no CAN support (" + errnoText("socket(PF_CAN)") + ")";
    return -1;
  }
  const unsigned index = ::if_nametoindex(ifname.c_str());
  if (index == 0) {
    *why = "no CAN interface '" + ifname + "' (" + errnoText("if_nametoindex") + ")";
    ::close(fd);
    return -1;
  }
  sockaddr_can addr;
  std::memset(&addr, 0, sizeof addr);
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    *why = errnoText(("bind to " + ifname).c_str());
    ::close(fd);
    return -1;
  }
  return fd;
}

}  // namespace

BusSpec parseBusSpec(const std::string& spec) {
  BusSpec s;
  const auto colon = spec.find(':');
  const std::string scheme = colon == std::string::npos ? "" : spec.substr(0, colon);
  s.target = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (scheme == "socketcan" && !s.target.empty() && s.target.size() < IFNAMSIZ) {
    s.kind = BusSpec::Kind::kSocketCan;
    return s;
  }
  if (scheme == "unix" && !s.target.empty()) {
    s.kind = BusSpec::Kind::kUnix;
    unixAddress(s.target);   // checks the length
    return s;
  }
  throw BusError("--bus must be socketcan:IFNAME (e.g. socketcan:can0) or unix:/PATH, got '" + spec + "'");
}

Bus::Bus(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}

Bus::~Bus() {
  if (fd_ >= 0) ::close(fd_);
}

std::unique_ptr<Bus> Bus::open(const std::string& spec, int connect_timeout_ms) {
  const BusSpec s = parseBusSpec(spec);
  if (s.kind == BusSpec::Kind::kSocketCan) {
    std::string why;
    const int fd = openSocketCan(s.target, &why);
    if (fd < 0) throw BusError("cannot open " + spec + ": " + why);
    return std::make_unique<Bus>(fd, spec);
  }
  const sockaddr_un addr = unixAddress(s.target);
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::milliseconds(connect_timeout_ms);
  for (;;) {
    const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (fd < 0) throw BusError(errnoText("socket(AF_UNIX)"));
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0) {
      return std::make_unique<Bus>(fd, spec);
    }
    const int err = errno;
    ::close(fd);
    if (std::chrono::steady_clock::now() >= give_up || (err != ENOENT && err != ECONNREFUSED)) {
      errno = err;
      throw BusError("cannot connect to " + spec + ": " + errnoText("connect") +
                     " (is the bus side, e.g. lcdr-sim --drives canopen, running?)");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

bool Bus::write(const Frame& f) {
  if (closed_) return false;
  // send() with MSG_NOSIGNAL: a vanished peer is an error, not SIGPIPE. Same call for
  // CAN_RAW and SEQPACKET: one struct can_frame per write.
  const ssize_t n = ::send(fd_, &f, sizeof f, MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(sizeof f)) {
    ++sent_;
    return true;
  }
  ++write_errors_;
  if (n < 0 && (errno == EPIPE || errno == ECONNRESET || errno == ENOTCONN)) closed_ = true;
  return false;
}

Bus::ReadResult Bus::read(Frame& f, std::int64_t timeout_us) {
  if (closed_) return kClosed;
  for (;;) {
    pollfd p{fd_, POLLIN, 0};
    timespec ts{static_cast<time_t>(timeout_us / 1000000), static_cast<long>((timeout_us % 1000000) * 1000)};
    const int r = ::ppoll(&p, 1, timeout_us < 0 ? nullptr : &ts, nullptr);
    if (r < 0) {
      if (errno == EINTR) return kTimeout;
      closed_ = true;
      return kClosed;
    }
    if (r == 0) return kTimeout;
    const ssize_t n = ::recv(fd_, &f, sizeof f, MSG_DONTWAIT);
    if (n == 0) {   // SEQPACKET: the peer closed the connection
      closed_ = true;
      return kClosed;
    }
    if (n < 0) {
      if (errno == EAGAIN || errno == EINTR) return kTimeout;
      closed_ = true;
      return kClosed;
    }
    if (n != static_cast<ssize_t>(sizeof f) || f.can_dlc > 8) continue;   // not a classic CAN frame: skip
    ++received_;
    return kFrame;
  }
}

UnixBusListener::UnixBusListener(const std::string& path) : path_(path) {
  const sockaddr_un addr = unixAddress(path);
  fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw BusError(errnoText("socket(AF_UNIX)"));
  ::unlink(path.c_str());   // a stale socket file of an earlier run
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd_, 1) != 0) {
    const std::string why = errnoText(("bind/listen on unix:" + path).c_str());
    ::close(fd_);
    fd_ = -1;
    throw BusError(why);
  }
}

UnixBusListener::~UnixBusListener() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
}

std::unique_ptr<Bus> UnixBusListener::accept(std::int64_t timeout_us) {
  pollfd p{fd_, POLLIN, 0};
  timespec ts{static_cast<time_t>(timeout_us / 1000000), static_cast<long>((timeout_us % 1000000) * 1000)};
  const int r = ::ppoll(&p, 1, timeout_us < 0 ? nullptr : &ts, nullptr);
  if (r <= 0) return nullptr;
  const int fd = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
  if (fd < 0) return nullptr;
  return std::make_unique<Bus>(fd, "unix:" + path_);
}

bool socketCanAvailable(const std::string& ifname, std::string* why) {
  std::string reason;
  const int fd = openSocketCan(ifname, &reason);
  if (fd < 0) {
    if (why) *why = reason;
    return false;
  }
  ::close(fd);
  return true;
}

}  // namespace lcdr::canopen
