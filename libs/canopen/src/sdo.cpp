#include "lcdr/canopen/sdo.h"

#include <chrono>
#include <cstdio>

namespace lcdr::canopen {
namespace {
std::uint32_t key(std::uint16_t index, std::uint8_t sub) { return (static_cast<std::uint32_t>(index) << 8) | sub; }

std::string where(int node, std::uint16_t index, std::uint8_t sub) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "node %d object 0x%04X:%02X", node, index, sub);
  return buf;
}
}  // namespace

void ObjectDictionary::add(std::uint16_t index, std::uint8_t sub, int size, std::uint32_t value, Access access,
                           bool mappable) {
  entries_[key(index, sub)] = OdEntry{value, size, access, mappable};
}

OdEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t sub) {
  const auto it = entries_.find(key(index, sub));
  return it == entries_.end() ? nullptr : &it->second;
}

const OdEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t sub) const {
  const auto it = entries_.find(key(index, sub));
  return it == entries_.end() ? nullptr : &it->second;
}

bool ObjectDictionary::hasIndex(std::uint16_t index) const {
  const auto it = entries_.lower_bound(key(index, 0));
  return it != entries_.end() && (it->first >> 8) == index;
}

std::uint32_t ObjectDictionary::get(std::uint16_t index, std::uint8_t sub) const {
  const OdEntry* e = find(index, sub);
  return e ? e->value : 0;
}

void ObjectDictionary::set(std::uint16_t index, std::uint8_t sub, std::uint32_t value) {
  if (OdEntry* e = find(index, sub)) e->value = value;
}

std::optional<Frame> SdoServer::handle(const Frame& request) {
  if (functionCode(request) != cob::kSdoRx || nodeOf(request) != node_) return std::nullopt;
  const std::optional<SdoMessage> m = decodeSdo(request);
  const std::uint16_t index = request.can_dlc >= 3 ? getU16(request.data + 1) : 0;
  const std::uint8_t sub = request.can_dlc >= 4 ? request.data[3] : 0;
  const auto abort = [&](std::uint32_t code) {
    ++aborts_;
    return sdoAbort(node_, index, sub, code, false);
  };
  if (!m) return abort(sdo::kAbortCommandSpecifier);
  if (m->kind == SdoMessage::Kind::kAbort) return std::nullopt;   // the client gave up: nothing to answer
  OdEntry* e = od_.find(m->index, m->sub);
  if (!e) return abort(od_.hasIndex(m->index) ? sdo::kAbortNoSubIndex : sdo::kAbortNoObject);
  if (m->kind == SdoMessage::Kind::kUploadRequest) {
    if (e->access == Access::kWriteOnly) return abort(sdo::kAbortWriteOnly);
    return sdoUploadResponse(node_, m->index, m->sub, e->value, e->size);
  }
  if (m->kind != SdoMessage::Kind::kDownloadRequest) return abort(sdo::kAbortCommandSpecifier);
  if (e->access == Access::kReadOnly) return abort(sdo::kAbortReadOnly);
  if (m->size != 0 && m->size != e->size) return abort(sdo::kAbortLengthMismatch);
  if (od_.writeHook()) {
    if (const std::uint32_t code = od_.writeHook()(m->index, m->sub, m->value)) return abort(code);
  }
  e->value = m->value;
  return sdoDownloadResponse(node_, m->index, m->sub);
}

SdoError::SdoError(int node_id, std::uint16_t idx, std::uint8_t s, std::uint32_t code, const std::string& what)
    : std::runtime_error(what), node(node_id), index(idx), sub(s), abort_code(code) {}

SdoMessage SdoClient::transfer(const Frame& request, int node, std::uint16_t index, std::uint8_t sub,
                               SdoMessage::Kind expected) {
  if (!bus_.write(request)) {
    throw SdoError(node, index, sub, sdo::kAbortGeneral, "SDO to " + where(node, index, sub) + ": bus write failed");
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms_);
  Frame f;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    const Bus::ReadResult r = bus_.read(f, left.count());
    if (r == Bus::kClosed) {
      throw SdoError(node, index, sub, sdo::kAbortGeneral, "SDO to " + where(node, index, sub) + ": bus closed");
    }
    if (r == Bus::kTimeout) continue;
    if (functionCode(f) == cob::kSdoTx && nodeOf(f) == node) {
      const std::optional<SdoMessage> m = decodeSdo(f);
      if (m && m->index == index && m->sub == sub) {
        if (m->kind == SdoMessage::Kind::kAbort) {
          throw SdoError(node, index, sub, m->value,
                         "SDO to " + where(node, index, sub) + " aborted by the drive: " + sdo::abortText(m->value));
        }
        if (m->kind == expected) return *m;
      }
      // A response to something else (an old transfer): ignore.
      continue;
    }
    if (other_) other_(f);
  }
  // CiA 301: on a timeout the client aborts the transfer with 0x05040000.
  bus_.write(sdoAbort(node, index, sub, sdo::kAbortTimeout, true));
  throw SdoError(node, index, sub, sdo::kAbortTimeout,
                 "SDO to " + where(node, index, sub) + ": no answer within " + std::to_string(timeout_ms_) + " ms (" +
                     sdo::abortText(sdo::kAbortTimeout) + ")");
}

void SdoClient::download(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size) {
  transfer(sdoDownloadRequest(node, index, sub, value, size), node, index, sub, SdoMessage::Kind::kDownloadResponse);
}

std::uint32_t SdoClient::upload(int node, std::uint16_t index, std::uint8_t sub) {
  return transfer(sdoUploadRequest(node, index, sub), node, index, sub, SdoMessage::Kind::kUploadResponse).value;
}

}  // namespace lcdr::canopen
