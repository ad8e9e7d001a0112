// Frame I/O over a file descriptor: one struct can_frame per read/write, the same code for
// both kinds of bus:
//
//   socketcan:IFNAME   Linux SocketCAN raw socket (PF_CAN, SOCK_RAW, CAN_RAW) bound to IFNAME
//                      (production: can0; tests: a vcan interface, when the kernel has one).
//   unix:/PATH         the test bus: a UNIX-domain SOCK_SEQPACKET connection carrying one
//                      can_frame (16 bytes) per datagram. CAN is a broadcast medium, but the
//                      HIL set-up has exactly two parties (the gateway, and the simulator that
//                      hosts all six drives in one process), so a point-to-point connection is
//                      the whole bus: the simulator (the "bus side") binds and listens on PATH
//                      (UnixBusListener), the gateway connects (Bus::open). No hub process.
//                      SEQPACKET keeps frame boundaries and order, and a closed peer is seen
//                      as end-of-file (read() returns kClosed), like a bus-off.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "lcdr/canopen/frame.h"

namespace lcdr::canopen {

/// A bus specification that cannot be used (bad syntax, interface missing, path too long).
class BusError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct BusSpec {
  enum class Kind { kSocketCan, kUnix };
  Kind kind = Kind::kUnix;
  std::string target;   ///< interface name or socket path
};

/// Parses "socketcan:IF" or "unix:/path"; throws BusError naming the value otherwise.
BusSpec parseBusSpec(const std::string& spec);

class Bus {
 public:
  enum ReadResult { kClosed = -1, kTimeout = 0, kFrame = 1 };

  /// Takes ownership of fd (a connected SEQPACKET socket or a bound CAN_RAW socket).
  Bus(int fd, std::string name);
  ~Bus();
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  /// Opens the master's side: socketcan binds the interface; unix connects to PATH,
  /// retrying until connect_timeout_ms (the simulator may still be starting). Throws BusError.
  static std::unique_ptr<Bus> open(const std::string& spec, int connect_timeout_ms = 0);

  int fd() const { return fd_; }
  const std::string& name() const { return name_; }

  /// Writes one frame; false (and closed() afterwards if the peer is gone) on failure.
  bool write(const Frame& f);
  /// Reads one frame, waiting up to timeout_us (0: do not wait, < 0: forever).
  ReadResult read(Frame& f, std::int64_t timeout_us);
  bool closed() const { return closed_; }

  std::int64_t framesSent() const { return sent_; }
  std::int64_t framesReceived() const { return received_; }
  std::int64_t writeErrors() const { return write_errors_; }

 private:
  int fd_ = -1;
  std::string name_;
  bool closed_ = false;
  std::int64_t sent_ = 0, received_ = 0, write_errors_ = 0;
};

/// The bus side of a unix test bus: binds PATH (replacing a stale socket file) and listens.
class UnixBusListener {
 public:
  explicit UnixBusListener(const std::string& path);   ///< throws BusError
  ~UnixBusListener();                                  ///< closes and unlinks PATH
  UnixBusListener(const UnixBusListener&) = delete;
  UnixBusListener& operator=(const UnixBusListener&) = delete;

  int fd() const { return fd_; }
  /// Accepts one connection, waiting up to timeout_us (< 0 forever); nullptr on timeout.
  std::unique_ptr<Bus> accept(std::int64_t timeout_us);

 private:
  int fd_ = -1;
  std::string path_;
};

/// True if a SocketCAN interface of that name can be opened; else false with the reason
/// (e.g. "the kernel has no CAN support (socket(PF_CAN): Address family not supported)").
bool socketCanAvailable(const std::string& ifname, std::string* why);

}  // namespace lcdr::canopen
