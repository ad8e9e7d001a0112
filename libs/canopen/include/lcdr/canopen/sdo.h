// Object dictionary, SDO server (drive side) and SDO client (master side), expedited
// transfers only (values of 1..4 bytes: all the CiA 301/402 objects the gateway configures).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>

#include "lcdr/canopen/bus.h"
#include "lcdr/canopen/frame.h"

namespace lcdr::canopen {

enum class Access { kReadOnly, kWriteOnly, kReadWrite };

struct OdEntry {
  std::uint32_t value = 0;
  int size = 4;   ///< bytes: 1, 2 or 4
  Access access = Access::kReadWrite;
  bool mappable = false;   ///< may be mapped into a PDO
};

class ObjectDictionary {
 public:
  /// Called before an SDO write is stored: returns 0 to accept, else an abort code
  /// (e.g. sdo::kAbortValueRange). The device uses it for range checks and side effects.
  using WriteHook = std::function<std::uint32_t(std::uint16_t index, std::uint8_t sub, std::uint32_t value)>;

  void add(std::uint16_t index, std::uint8_t sub, int size, std::uint32_t value, Access access, bool mappable = false);
  OdEntry* find(std::uint16_t index, std::uint8_t sub);
  const OdEntry* find(std::uint16_t index, std::uint8_t sub) const;
  bool hasIndex(std::uint16_t index) const;
  /// Device-side access (no access check); get returns 0 for a missing entry.
  std::uint32_t get(std::uint16_t index, std::uint8_t sub) const;
  void set(std::uint16_t index, std::uint8_t sub, std::uint32_t value);
  void setWriteHook(WriteHook hook) { hook_ = std::move(hook); }
  const WriteHook& writeHook() const { return hook_; }

 private:
  std::map<std::uint32_t, OdEntry> entries_;   // key (index << 8) | sub
  WriteHook hook_;
};

/// The drive side of SDO: answers expedited upload/download requests addressed to `node`
/// (COB-ID 0x600+node) from its object dictionary, with the CiA 301 abort codes.
class SdoServer {
 public:
  SdoServer(int node, ObjectDictionary& od) : node_(node), od_(od) {}
  /// The response to `request`, or nothing if the frame is not an SDO request for this node.
  std::optional<Frame> handle(const Frame& request);
  std::int64_t aborts() const { return aborts_; }

 private:
  int node_;
  ObjectDictionary& od_;
  std::int64_t aborts_ = 0;
};

/// An SDO transfer that failed: the server aborted it, or it timed out (abort code
/// sdo::kAbortTimeout, which the client also sends to the server, CiA 301 §7.2.4.3.17).
class SdoError : public std::runtime_error {
 public:
  SdoError(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t code, const std::string& what);
  int node;
  std::uint16_t index;
  std::uint8_t sub;
  std::uint32_t abort_code;
};

/// The master side of SDO, one transfer at a time, blocking with a timeout. Frames read
/// meanwhile that are not the awaited response go to `other` (e.g. boot-up heartbeats).
class SdoClient {
 public:
  SdoClient(Bus& bus, int timeout_ms, std::function<void(const Frame&)> other = {})
      : bus_(bus), timeout_ms_(timeout_ms), other_(std::move(other)) {}

  /// Expedited download (write) of `size` bytes; throws SdoError.
  void download(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size);
  /// Expedited upload (read); throws SdoError.
  std::uint32_t upload(int node, std::uint16_t index, std::uint8_t sub);

 private:
  SdoMessage transfer(const Frame& request, int node, std::uint16_t index, std::uint8_t sub,
                      SdoMessage::Kind expected);
  Bus& bus_;
  int timeout_ms_;
  std::function<void(const Frame&)> other_;
};

}  // namespace lcdr::canopen
