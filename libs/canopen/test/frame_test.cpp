// CANopen frames against hand-computed bytes from the CiA 301 definitions (COB-IDs of the
// predefined connection set, SDO command specifiers, little-endian data).
#include <gtest/gtest.h>

#include "lcdr/canopen/frame.h"

namespace lcdr::canopen {
namespace {

std::vector<std::uint8_t> bytes(const Frame& f) { return std::vector<std::uint8_t>(f.data, f.data + f.can_dlc); }

TEST(CanopenFrame, NmtStartNode5IsCs01Node05OnCobId0) {
  const Frame f = nmtFrame(NmtCommand::kStart, 5);
  EXPECT_EQ(cobId(f), 0x000u);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x01, 0x05}));
  NmtCommand cmd;
  int node = -1;
  ASSERT_TRUE(decodeNmt(f, cmd, node));
  EXPECT_EQ(cmd, NmtCommand::kStart);
  EXPECT_EQ(node, 5);
  EXPECT_EQ(bytes(nmtFrame(NmtCommand::kEnterPreOperational, 0)), (std::vector<std::uint8_t>{0x80, 0x00}));
  EXPECT_EQ(bytes(nmtFrame(NmtCommand::kResetNode, 3)), (std::vector<std::uint8_t>{0x81, 0x03}));
  Frame bad = makeFrame(0x000, {0x03, 0x01});   // 0x03 is no NMT command
  EXPECT_FALSE(decodeNmt(bad, cmd, node));
  EXPECT_FALSE(decodeNmt(makeFrame(0x000, {0x01}), cmd, node));
}

TEST(CanopenFrame, SyncIsCobId080WithoutData) {
  const Frame f = syncFrame();
  EXPECT_EQ(cobId(f), 0x080u);
  EXPECT_EQ(f.can_dlc, 0);
  EXPECT_TRUE(isSync(f));
  EXPECT_FALSE(isSync(makeFrame(0x081, {})));
}

TEST(CanopenFrame, HeartbeatOperationalNode3Is703With05) {
  const Frame f = heartbeatFrame(3, NmtState::kOperational);
  EXPECT_EQ(cobId(f), 0x703u);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x05}));
  int node = 0;
  NmtState s;
  ASSERT_TRUE(decodeHeartbeat(makeFrame(0x77F, {0x7F}), node, s));
  EXPECT_EQ(node, 127);
  EXPECT_EQ(s, NmtState::kPreOperational);
  ASSERT_TRUE(decodeHeartbeat(makeFrame(0x701, {0x00}), node, s));   // boot-up
  EXPECT_EQ(s, NmtState::kBootUp);
  EXPECT_FALSE(decodeHeartbeat(makeFrame(0x701, {0x06}), node, s));  // no such state
  EXPECT_FALSE(decodeHeartbeat(makeFrame(0x700, {0x05}), node, s));  // node 0
}

TEST(CanopenFrame, EmcyOvercurrentNode2) {
  Emcy e;
  e.node = 2;
  e.error_code = 0x2310;   // CiA 402: continuous over-current
  e.error_register = 0x03; // generic + current
  const Frame f = emcyFrame(e);
  EXPECT_EQ(cobId(f), 0x082u);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x10, 0x23, 0x03, 0, 0, 0, 0, 0}));
  Emcy d;
  ASSERT_TRUE(decodeEmcy(makeFrame(0x085, {0x00, 0x55, 0x01, 1, 2, 3, 4, 5}), d));
  EXPECT_EQ(d.node, 5);
  EXPECT_EQ(d.error_code, 0x5500);
  EXPECT_EQ(d.error_register, 0x01);
  EXPECT_EQ(d.manufacturer[4], 5);
  EXPECT_FALSE(decodeEmcy(makeFrame(0x080, {0, 0, 0, 0, 0, 0, 0, 0}), d));   // that is SYNC's COB-ID
  EXPECT_FALSE(decodeEmcy(makeFrame(0x085, {0, 0, 0}), d));
}

TEST(CanopenFrame, SdoExpeditedDownloadCommandSpecifiers) {
  // 1 byte: 0x2F (ccs 1, n 3, e 1, s 1): modes of operation 0x6060 = 10 (cyclic sync torque).
  Frame f = sdoDownloadRequest(1, 0x6060, 0x00, 10, 1);
  EXPECT_EQ(cobId(f), 0x601u);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0}));
  // 2 bytes: 0x2B: heartbeat producer time 0x1017 = 100 ms on node 4.
  f = sdoDownloadRequest(4, 0x1017, 0x00, 100, 2);
  EXPECT_EQ(cobId(f), 0x604u);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0}));
  // 4 bytes: 0x23: RPDO1 mapping entry 1 = controlword 0x6040:00, 16 bits.
  f = sdoDownloadRequest(1, 0x1600, 0x01, 0x60400010, 4);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x23, 0x00, 0x16, 0x01, 0x10, 0x00, 0x40, 0x60}));
  const auto m = decodeSdo(f);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->kind, SdoMessage::Kind::kDownloadRequest);
  EXPECT_EQ(m->node, 1);
  EXPECT_EQ(m->index, 0x1600);
  EXPECT_EQ(m->sub, 0x01);
  EXPECT_EQ(m->value, 0x60400010u);
  EXPECT_EQ(m->size, 4);
  // 0x2B with garbage in the unused bytes: only the two indicated bytes count.
  const auto m2 = decodeSdo(makeFrame(0x602, {0x2B, 0x71, 0x60, 0x00, 0x34, 0x12, 0xAA, 0xBB}));
  ASSERT_TRUE(m2);
  EXPECT_EQ(m2->value, 0x1234u);
  EXPECT_EQ(m2->size, 2);
}

TEST(CanopenFrame, SdoUploadDownloadResponsesAndAbort) {
  EXPECT_EQ(bytes(sdoUploadRequest(1, 0x6041, 0x00)), (std::vector<std::uint8_t>{0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}));
  Frame f = sdoUploadResponse(1, 0x6041, 0x00, 0x0237, 2);
  EXPECT_EQ(cobId(f), 0x581u);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0, 0}));
  f = sdoUploadResponse(1, 0x6064, 0x00, 0xFFFFFF9C, 4);   // position actual -100
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x43, 0x64, 0x60, 0x00, 0x9C, 0xFF, 0xFF, 0xFF}));
  f = sdoDownloadResponse(6, 0x6060, 0x00);
  EXPECT_EQ(cobId(f), 0x586u);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}));
  f = sdoAbort(1, 0x2000, 0x00, sdo::kAbortNoObject, false);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x02, 0x06}));
  f = sdoAbort(1, 0x6060, 0x00, sdo::kAbortTimeout, true);
  EXPECT_EQ(cobId(f), 0x601u);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x80, 0x60, 0x60, 0x00, 0x00, 0x00, 0x04, 0x05}));
  const auto m = decodeSdo(f);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->kind, SdoMessage::Kind::kAbort);
  EXPECT_EQ(m->value, 0x05040000u);
  // Segmented download (e = 0) and unknown specifiers are not decoded.
  EXPECT_FALSE(decodeSdo(makeFrame(0x601, {0x21, 0x00, 0x20, 0x00, 0x10, 0, 0, 0})));
  EXPECT_FALSE(decodeSdo(makeFrame(0x601, {0xE0, 0x00, 0x20, 0x00, 0, 0, 0, 0})));
  EXPECT_FALSE(decodeSdo(makeFrame(0x601, {0x40, 0x41, 0x60})));   // short frame
  EXPECT_EQ(sdo::abortText(0x06020000), "0x06020000 object does not exist in the object dictionary");
}

TEST(CanopenFrame, PdoPackingMatchesHandComputedBytes) {
  // RPDO1 of node 1: controlword 0x000F (enable operation), target torque -250 per mille.
  const std::vector<MappedObject> rpdo = {{0x6040, 0, 16}, {0x6071, 0, 16}};
  EXPECT_EQ(pdoLength(rpdo), 4);
  EXPECT_EQ(mappingEntry(rpdo[1]), 0x60710010u);
  Frame f = packPdo(0x201, rpdo, {0x000F, static_cast<std::uint16_t>(-250)});
  EXPECT_EQ(cobId(f), 0x201u);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x0F, 0x00, 0x06, 0xFF}));
  // TPDO1: statusword 0x0637 (operation enabled + remote + target reached), position
  // 0x00012345 counts, torque actual 100 per mille.
  const std::vector<MappedObject> tpdo = {{0x6041, 0, 16}, {0x6064, 0, 32}, {0x6077, 0, 16}};
  f = packPdo(0x181, tpdo, {0x0637, 0x00012345, 100});
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x37, 0x06, 0x45, 0x23, 0x01, 0x00, 0x64, 0x00}));
  std::vector<std::uint32_t> v;
  ASSERT_TRUE(unpackPdo(f, tpdo, v));
  EXPECT_EQ(v, (std::vector<std::uint32_t>{0x0637, 0x00012345, 100}));
  EXPECT_FALSE(unpackPdo(makeFrame(0x181, {1, 2, 3}), tpdo, v));
  // 12 bytes do not fit a classic CAN frame.
  EXPECT_EQ(pdoLength({{0x6041, 0, 16}, {0x6064, 0, 32}, {0x606C, 0, 32}, {0x6077, 0, 16}}), -1);
  EXPECT_EQ(pdoLength({{0x6041, 0, 12}}), -1);
  const MappedObject back = mappedObject(0x606C0020);
  EXPECT_EQ(back.index, 0x606C);
  EXPECT_EQ(back.sub, 0);
  EXPECT_EQ(back.bits, 32);
}

TEST(CanopenFrame, ToStringShowsCobIdDlcAndBytes) {
  EXPECT_EQ(toString(sdoDownloadRequest(1, 0x6060, 0, 10, 1)), "0x601 [8] 2F 60 60 00 0A 00 00 00");
}

}  // namespace
}  // namespace lcdr::canopen
