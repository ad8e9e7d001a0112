#include "lcdr/canopen/frame.h"

#include <cstdio>
#include <cstring>

namespace lcdr::canopen {

Frame makeFrame(std::uint32_t cob_id, const std::uint8_t* data, std::size_t size) {
  Frame f;
  std::memset(&f, 0, sizeof f);
  f.can_id = cob_id & CAN_SFF_MASK;
  f.can_dlc = static_cast<std::uint8_t>(size > 8 ? 8 : size);
  for (std::size_t i = 0; i < f.can_dlc; ++i) f.data[i] = data[i];
  return f;
}

Frame makeFrame(std::uint32_t cob_id, const std::vector<std::uint8_t>& data) {
  return makeFrame(cob_id, data.data(), data.size());
}

Frame makeFrame(std::uint32_t cob_id, std::initializer_list<std::uint8_t> data) {
  return makeFrame(cob_id, data.begin(), data.size());
}

void putU16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void putU32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
std::uint16_t getU16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t getU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

static bool standard(const Frame& f) { return (f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) == 0; }

Frame nmtFrame(NmtCommand cmd, int node) {
  return makeFrame(cob::kNmt, {static_cast<std::uint8_t>(cmd), static_cast<std::uint8_t>(node)});
}

bool decodeNmt(const Frame& f, NmtCommand& cmd, int& node) {
  if (!standard(f) || cobId(f) != cob::kNmt || f.can_dlc != 2) return false;
  switch (f.data[0]) {
    case 0x01: case 0x02: case 0x80: case 0x81: case 0x82: break;
    default: return false;
  }
  if (f.data[1] > kMaxNodeId) return false;
  cmd = static_cast<NmtCommand>(f.data[0]);
  node = f.data[1];
  return true;
}

const char* toString(NmtState s) {
  switch (s) {
    case NmtState::kBootUp: return "boot-up";
    case NmtState::kStopped: return "stopped";
    case NmtState::kOperational: return "operational";
    case NmtState::kPreOperational: return "pre-operational";
  }
  return "unknown";
}

Frame syncFrame() { return makeFrame(cob::kSync, {}); }
bool isSync(const Frame& f) { return standard(f) && cobId(f) == cob::kSync && f.can_dlc == 0; }

Frame heartbeatFrame(int node, NmtState state) {
  return makeFrame(cob::kHeartbeat + static_cast<std::uint32_t>(node), {static_cast<std::uint8_t>(state)});
}

bool decodeHeartbeat(const Frame& f, int& node, NmtState& state) {
  if (!standard(f) || functionCode(f) != cob::kHeartbeat || nodeOf(f) == 0 || f.can_dlc != 1) return false;
  const std::uint8_t s = f.data[0] & 0x7F;   // bit 7 is the toggle bit of node guarding
  if (s != 0x00 && s != 0x04 && s != 0x05 && s != 0x7F) return false;
  node = nodeOf(f);
  state = static_cast<NmtState>(s);
  return true;
}

Frame emcyFrame(const Emcy& e) {
  Frame f = makeFrame(cob::kEmcy + static_cast<std::uint32_t>(e.node), std::vector<std::uint8_t>(8, 0));
  putU16(f.data, e.error_code);
  f.data[2] = e.error_register;
  for (int i = 0; i < 5; ++i) f.data[3 + i] = e.manufacturer[i];
  return f;
}

bool decodeEmcy(const Frame& f, Emcy& e) {
  if (!standard(f) || functionCode(f) != cob::kEmcy || nodeOf(f) == 0 || f.can_dlc != 8) return false;
  e.node = nodeOf(f);
  e.error_code = getU16(f.data);
  e.error_register = f.data[2];
  for (int i = 0; i < 5; ++i) e.manufacturer[i] = f.data[3 + i];
  return true;
}

namespace sdo {
std::string abortText(std::uint32_t code) {
  const char* what = "unknown abort code";
  switch (code) {
    case kAbortTimeout: what = "SDO protocol timed out"; break;
    case kAbortCommandSpecifier: what = "command specifier not valid or unknown"; break;
    case kAbortUnsupportedAccess: what = "unsupported access to an object"; break;
    case kAbortWriteOnly: what = "attempt to read a write only object"; break;
    case kAbortReadOnly: what = "attempt to write a read only object"; break;
    case kAbortNoObject: what = "object does not exist in the object dictionary"; break;
    case kAbortCannotMap: what = "object cannot be mapped to the PDO"; break;
    case kAbortPdoLength: what = "number and length of the objects to be mapped would exceed PDO length"; break;
    case kAbortLengthMismatch: what = "data type does not match, length of service parameter does not match"; break;
    case kAbortNoSubIndex: what = "sub-index does not exist"; break;
    case kAbortValueRange: what = "value range of parameter exceeded"; break;
    case kAbortGeneral: what = "general error"; break;
    case kAbortDeviceState: what = "data cannot be transferred because of the present device state"; break;
    default: break;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%08X ", code);
  return buf + std::string(what);
}
}  // namespace sdo

static Frame sdoFrame(std::uint32_t cob, std::uint8_t cs, std::uint16_t index, std::uint8_t sub, std::uint32_t data) {
  Frame f = makeFrame(cob, std::vector<std::uint8_t>(8, 0));
  f.data[0] = cs;
  putU16(f.data + 1, index);
  f.data[3] = sub;
  putU32(f.data + 4, data);
  return f;
}

static std::uint32_t maskToSize(std::uint32_t value, int size) {
  return size >= 4 ? value : value & ((1u << (8 * size)) - 1u);
}

Frame sdoDownloadRequest(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size) {
  if (size < 1) size = 1;
  if (size > 4) size = 4;
  // ccs = 1, n = 4 - size (bits 3-2), e = 1 (bit 1), s = 1 (bit 0).
  const std::uint8_t cs = static_cast<std::uint8_t>((sdo::kCcsDownloadInitiate << 5) | ((4 - size) << 2) | 0x03);
  return sdoFrame(cob::kSdoRx + static_cast<std::uint32_t>(node), cs, index, sub, maskToSize(value, size));
}

Frame sdoUploadRequest(int node, std::uint16_t index, std::uint8_t sub) {
  return sdoFrame(cob::kSdoRx + static_cast<std::uint32_t>(node), sdo::kCcsUploadInitiate << 5, index, sub, 0);
}

Frame sdoDownloadResponse(int node, std::uint16_t index, std::uint8_t sub) {
  return sdoFrame(cob::kSdoTx + static_cast<std::uint32_t>(node), sdo::kScsDownloadInitiate << 5, index, sub, 0);
}

Frame sdoUploadResponse(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size) {
  if (size < 1) size = 1;
  if (size > 4) size = 4;
  const std::uint8_t cs = static_cast<std::uint8_t>((sdo::kScsUploadInitiate << 5) | ((4 - size) << 2) | 0x03);
  return sdoFrame(cob::kSdoTx + static_cast<std::uint32_t>(node), cs, index, sub, maskToSize(value, size));
}

Frame sdoAbort(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t code, bool to_server) {
  return sdoFrame((to_server ? cob::kSdoRx : cob::kSdoTx) + static_cast<std::uint32_t>(node), sdo::kCsAbort << 5,
                  index, sub, code);
}

std::optional<SdoMessage> decodeSdo(const Frame& f) {
  if (!standard(f) || f.can_dlc != 8 || nodeOf(f) == 0) return std::nullopt;
  const bool to_server = functionCode(f) == cob::kSdoRx;
  const bool to_client = functionCode(f) == cob::kSdoTx;
  if (!to_server && !to_client) return std::nullopt;
  SdoMessage m;
  m.node = nodeOf(f);
  m.index = getU16(f.data + 1);
  m.sub = f.data[3];
  m.value = getU32(f.data + 4);
  const std::uint8_t cs = f.data[0] >> 5;
  const bool expedited = (f.data[0] & 0x02) != 0;
  const bool size_indicated = (f.data[0] & 0x01) != 0;
  const int n = (f.data[0] >> 2) & 0x03;
  if (cs == sdo::kCsAbort) {
    m.kind = SdoMessage::Kind::kAbort;
    return m;
  }
  if (to_server) {
    if (cs == sdo::kCcsDownloadInitiate) {
      if (!expedited) return std::nullopt;   // segmented download: not supported
      m.kind = SdoMessage::Kind::kDownloadRequest;
      m.size = size_indicated ? 4 - n : 0;
      if (m.size > 0) m.value = maskToSize(m.value, m.size);
      return m;
    }
    if (cs == sdo::kCcsUploadInitiate) {
      m.kind = SdoMessage::Kind::kUploadRequest;
      m.value = 0;
      return m;
    }
    return std::nullopt;
  }
  if (cs == sdo::kScsDownloadInitiate) {
    m.kind = SdoMessage::Kind::kDownloadResponse;
    m.value = 0;
    return m;
  }
  if (cs == sdo::kScsUploadInitiate) {
    if (!expedited) return std::nullopt;
    m.kind = SdoMessage::Kind::kUploadResponse;
    m.size = size_indicated ? 4 - n : 0;
    if (m.size > 0) m.value = maskToSize(m.value, m.size);
    return m;
  }
  return std::nullopt;
}

int pdoLength(const std::vector<MappedObject>& mapping) {
  int bytes = 0;
  for (const MappedObject& m : mapping) {
    if (m.bits != 8 && m.bits != 16 && m.bits != 32) return -1;
    bytes += m.bits / 8;
  }
  return bytes > 8 ? -1 : bytes;
}

Frame packPdo(std::uint32_t cob_id, const std::vector<MappedObject>& mapping, const std::vector<std::uint32_t>& values) {
  return packPdo(cob_id, mapping, values.data(), values.size());
}

Frame packPdo(std::uint32_t cob_id, const std::vector<MappedObject>& mapping, std::initializer_list<std::uint32_t> values) {
  return packPdo(cob_id, mapping, values.begin(), values.size());
}

Frame packPdo(std::uint32_t cob_id, const std::vector<MappedObject>& mapping, const std::uint32_t* values,
              std::size_t count) {
  const int len = pdoLength(mapping);
  static const std::uint8_t kZeros[8] = {};
  Frame f = makeFrame(cob_id, kZeros, static_cast<std::size_t>(len < 0 ? 0 : len));
  int at = 0;
  for (std::size_t i = 0; i < mapping.size() && len >= 0; ++i) {
    const std::uint32_t v = i < count ? values[i] : 0;
    for (int b = 0; b < mapping[i].bits / 8; ++b) f.data[at++] = static_cast<std::uint8_t>((v >> (8 * b)) & 0xFF);
  }
  return f;
}

bool unpackPdo(const Frame& f, const std::vector<MappedObject>& mapping, std::vector<std::uint32_t>& values) {
  const int len = pdoLength(mapping);
  if (!standard(f) || len < 0 || f.can_dlc != len) return false;
  values.resize(mapping.size());
  int at = 0;
  for (std::size_t i = 0; i < mapping.size(); ++i) {
    std::uint32_t v = 0;
    for (int b = 0; b < mapping[i].bits / 8; ++b) v |= static_cast<std::uint32_t>(f.data[at++]) << (8 * b);
    values[i] = v;
  }
  return true;
}

std::string toString(const Frame& f) {
  char buf[64];
  int n = std::snprintf(buf, sizeof buf, "0x%03X [%d]", cobId(f), f.can_dlc);
  for (int i = 0; i < f.can_dlc && i < 8; ++i) n += std::snprintf(buf + n, sizeof buf - n, " %02X", f.data[i]);
  return buf;
}

}  // namespace lcdr::canopen
