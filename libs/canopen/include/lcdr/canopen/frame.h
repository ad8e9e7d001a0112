// CANopen (CiA 301) frames: the small subset the drive gateway and the emulated drives use.
//
// A frame is Linux's struct can_frame (<linux/can.h>): 11-bit identifier, DLC 0..8, data.
// The identifier is the COB-ID = function code + node id (CiA 301 predefined connection set):
//   NMT 0x000, SYNC 0x080, EMCY 0x080+node, TPDO1 0x180+node, RPDO1 0x200+node,
//   TPDO2 0x280+node, SDO server->client (tx) 0x580+node, client->server (rx) 0x600+node,
//   heartbeat / NMT error control 0x700+node.
// Every multi-byte value is little-endian (CiA 301 §7.1.3). Decoders return false for a frame
// that is not what they decode (wrong COB-ID, DLC or command specifier), never guess.
#pragma once

#include <linux/can.h>

#include <cstdint>
#include <optional>
#include <string>
#include <initializer_list>
#include <vector>

namespace lcdr::canopen {

using Frame = struct can_frame;

namespace cob {
inline constexpr std::uint32_t kNmt = 0x000;
inline constexpr std::uint32_t kSync = 0x080;
inline constexpr std::uint32_t kEmcy = 0x080;
inline constexpr std::uint32_t kTpdo1 = 0x180;
inline constexpr std::uint32_t kRpdo1 = 0x200;
inline constexpr std::uint32_t kTpdo2 = 0x280;
inline constexpr std::uint32_t kSdoTx = 0x580;   // server (drive) -> client (master)
inline constexpr std::uint32_t kSdoRx = 0x600;   // client (master) -> server (drive)
inline constexpr std::uint32_t kHeartbeat = 0x700;
}  // namespace cob

inline constexpr int kMaxNodeId = 127;

/// 11-bit COB-ID of a frame (flags stripped).
inline std::uint32_t cobId(const Frame& f) { return f.can_id & CAN_SFF_MASK; }
/// Function code (COB-ID & 0x780) and node id (COB-ID & 0x7F).
inline std::uint32_t functionCode(const Frame& f) { return cobId(f) & 0x780; }
inline int nodeOf(const Frame& f) { return static_cast<int>(cobId(f) & 0x7F); }

Frame makeFrame(std::uint32_t cob_id, const std::uint8_t* data, std::size_t size);
Frame makeFrame(std::uint32_t cob_id, const std::vector<std::uint8_t>& data);
/// The same from a brace list (no allocation: the cyclic frames are built this way).
Frame makeFrame(std::uint32_t cob_id, std::initializer_list<std::uint8_t> data);

// Little-endian helpers.
void putU16(std::uint8_t* p, std::uint16_t v);
void putU32(std::uint8_t* p, std::uint32_t v);
std::uint16_t getU16(const std::uint8_t* p);
std::uint32_t getU32(const std::uint8_t* p);

// ---- NMT (CiA 301 §7.2.8.3.1): COB-ID 0, 2 bytes: command specifier, node id (0 = all).
enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};
Frame nmtFrame(NmtCommand cmd, int node);
bool decodeNmt(const Frame& f, NmtCommand& cmd, int& node);

/// NMT states as reported in the heartbeat (CiA 301 §7.2.8.3.2.1).
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};
const char* toString(NmtState s);

// ---- SYNC: COB-ID 0x080, no data (the optional counter byte is not used).
Frame syncFrame();
bool isSync(const Frame& f);

// ---- Heartbeat: COB-ID 0x700+node, 1 byte NMT state.
Frame heartbeatFrame(int node, NmtState state);
bool decodeHeartbeat(const Frame& f, int& node, NmtState& state);

// ---- EMCY (CiA 301 §7.2.7.3.1): COB-ID 0x080+node (node >= 1), 8 bytes: error code (u16),
// error register 0x1001 (u8), 5 manufacturer bytes. Error code 0x0000 = error reset.
struct Emcy {
  int node = 0;
  std::uint16_t error_code = 0;
  std::uint8_t error_register = 0;
  std::uint8_t manufacturer[5] = {0, 0, 0, 0, 0};
};
Frame emcyFrame(const Emcy& e);
bool decodeEmcy(const Frame& f, Emcy& e);

// ---- SDO, expedited transfers only (CiA 301 §7.2.4.3): 8 bytes, byte 0 command specifier,
// bytes 1-2 index, byte 3 sub-index, bytes 4-7 data (or abort code).
namespace sdo {
// Client command specifiers (ccs) in bits 7-5 of byte 0, server (scs) likewise.
inline constexpr std::uint8_t kCcsDownloadInitiate = 1;   // 0x2_ : write
inline constexpr std::uint8_t kCcsUploadInitiate = 2;     // 0x40 : read
inline constexpr std::uint8_t kScsUploadInitiate = 2;     // 0x4_ : read response
inline constexpr std::uint8_t kScsDownloadInitiate = 3;   // 0x60 : write confirmed
inline constexpr std::uint8_t kCsAbort = 4;               // 0x80 : abort, both ways

// Abort codes (CiA 301 §7.2.4.3.17).
inline constexpr std::uint32_t kAbortTimeout = 0x05040000;          // SDO protocol timed out
inline constexpr std::uint32_t kAbortCommandSpecifier = 0x05040001; // unknown command specifier
inline constexpr std::uint32_t kAbortUnsupportedAccess = 0x06010000;
inline constexpr std::uint32_t kAbortReadOnly = 0x06010002;         // attempt to write a read-only object
inline constexpr std::uint32_t kAbortWriteOnly = 0x06010001;
inline constexpr std::uint32_t kAbortNoObject = 0x06020000;         // object does not exist
inline constexpr std::uint32_t kAbortCannotMap = 0x06040041;        // object cannot be mapped to the PDO
inline constexpr std::uint32_t kAbortPdoLength = 0x06040042;        // PDO length exceeded
inline constexpr std::uint32_t kAbortLengthMismatch = 0x06070010;   // data type does not match, length
inline constexpr std::uint32_t kAbortNoSubIndex = 0x06090011;       // sub-index does not exist
inline constexpr std::uint32_t kAbortValueRange = 0x06090030;       // value range exceeded
inline constexpr std::uint32_t kAbortGeneral = 0x08000000;
inline constexpr std::uint32_t kAbortDeviceState = 0x08000022;      // not possible in the device state

std::string abortText(std::uint32_t code);
}  // namespace sdo

/// One decoded SDO frame.
struct SdoMessage {
  enum class Kind { kDownloadRequest, kDownloadResponse, kUploadRequest, kUploadResponse, kAbort };
  Kind kind = Kind::kAbort;
  int node = 0;
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint32_t value = 0;   ///< data (download request, upload response) or abort code
  int size = 0;              ///< data bytes 1..4 (download request, upload response), 0 if not indicated
};

/// Client -> server (COB-ID 0x600+node). size = 1..4 bytes (e = 1, s = 1, n = 4 - size).
Frame sdoDownloadRequest(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size);
Frame sdoUploadRequest(int node, std::uint16_t index, std::uint8_t sub);
/// Server -> client (COB-ID 0x580+node).
Frame sdoDownloadResponse(int node, std::uint16_t index, std::uint8_t sub);
Frame sdoUploadResponse(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size);
/// Abort, either direction: to_server selects 0x600+node, else 0x580+node.
Frame sdoAbort(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t code, bool to_server);

/// Decodes a frame on 0x580+node or 0x600+node. Returns nothing for anything else, for
/// segmented/block transfers and for unknown command specifiers (the server answers those
/// with kAbortCommandSpecifier).
std::optional<SdoMessage> decodeSdo(const Frame& f);

// ---- PDO mapping (CiA 301 §7.4.8): a mapping entry is (index << 16) | (sub << 8) | bits.
struct MappedObject {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint8_t bits = 0;   ///< 8, 16 or 32
};
inline std::uint32_t mappingEntry(const MappedObject& m) {
  return (static_cast<std::uint32_t>(m.index) << 16) | (static_cast<std::uint32_t>(m.sub) << 8) | m.bits;
}
inline MappedObject mappedObject(std::uint32_t entry) {
  return {static_cast<std::uint16_t>(entry >> 16), static_cast<std::uint8_t>((entry >> 8) & 0xFF),
          static_cast<std::uint8_t>(entry & 0xFF)};
}
/// Total bytes of a mapping; -1 if an entry is not 8/16/32 bits or the total exceeds 8.
int pdoLength(const std::vector<MappedObject>& mapping);

/// Packs raw values (one per mapped object, the low `bits` used) into a PDO frame.
Frame packPdo(std::uint32_t cob_id, const std::vector<MappedObject>& mapping, const std::uint32_t* values,
              std::size_t count);
Frame packPdo(std::uint32_t cob_id, const std::vector<MappedObject>& mapping, const std::vector<std::uint32_t>& values);
/// The same from a brace list, e.g. {controlword, torque}: no allocation in the 1 kHz cycle.
Frame packPdo(std::uint32_t cob_id, const std::vector<MappedObject>& mapping, std::initializer_list<std::uint32_t> values);
/// Unpacks; false if the DLC differs from the mapping's length.
bool unpackPdo(const Frame& f, const std::vector<MappedObject>& mapping, std::vector<std::uint32_t>& values);

/// "0x601 [8] 2B 40 60 00 06 00 00 00", for logs and test messages.
std::string toString(const Frame& f);

}  // namespace lcdr::canopen
