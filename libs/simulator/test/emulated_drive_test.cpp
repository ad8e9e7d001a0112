// The emulated CiA 402 drive of lcdr-sim --drives canopen, frame by frame: NMT, SDO, PDO
// mapping rules, a real drive's behaviour (no torque without the state sequence, the torque
// limit 0x6072, quick stop), event-driven vs synchronous RPDOs, heartbeat and EMCY.
#include <gtest/gtest.h>

#include "lcdr/canopen/frame.h"
#include "lcdr/cia402/cia402.h"
#include "lcdr/simulator/emulated_drive.h"

namespace lcdr::simulator {
namespace {

using canopen::Frame;

cia402::WinchScaling scaling() {
  cia402::WinchScaling s;
  s.rated_torque_nm = 2.5;
  return s;
}

struct Rig {
  Rig() : drive(3, scaling()) { drive.boot(out); }
  std::vector<Frame> send(const Frame& f) {
    out.clear();
    drive.handleFrame(f, out);
    return out;
  }
  std::vector<Frame> sync() {
    out.clear();
    drive.onSync(0.5, 0.0, out);
    return out;
  }
  void rpdo(std::uint16_t cw, std::int16_t torque) {
    send(canopen::packPdo(0x203, {{0x6040, 0, 16}, {0x6071, 0, 16}}, {cw, static_cast<std::uint16_t>(torque)}));
  }
  std::uint32_t sdoAnswer(const Frame& request) {
    const auto r = send(request);
    EXPECT_EQ(r.size(), 1u);
    const auto m = canopen::decodeSdo(r.at(0));
    EXPECT_TRUE(m);
    return m->kind == canopen::SdoMessage::Kind::kAbort ? m->value : 0;
  }
  EmulatedDrive drive;
  std::vector<Frame> out;
};

TEST(EmulatedDrive, BootsPreOperationalAndSendsNoPdoBeforeNmtStart) {
  Rig r;
  ASSERT_EQ(r.out.size(), 1u);
  EXPECT_EQ(canopen::toString(r.out[0]), "0x703 [1] 00");   // boot-up
  EXPECT_EQ(r.drive.nmt(), canopen::NmtState::kPreOperational);
  EXPECT_TRUE(r.sync().empty());
  r.rpdo(cia402::cw::kShutdown, 0);
  EXPECT_EQ(r.drive.rpdosReceived(), 0);   // RPDOs only in operational
  r.send(canopen::nmtFrame(canopen::NmtCommand::kStart, 4));   // another node
  EXPECT_EQ(r.drive.nmt(), canopen::NmtState::kPreOperational);
  r.send(canopen::nmtFrame(canopen::NmtCommand::kStart, 0));   // all nodes
  EXPECT_EQ(r.drive.nmt(), canopen::NmtState::kOperational);
  const auto tpdos = r.sync();
  ASSERT_EQ(tpdos.size(), 2u);
  EXPECT_EQ(canopen::cobId(tpdos[0]), 0x183u);
  EXPECT_EQ(canopen::cobId(tpdos[1]), 0x283u);
  cia402::State s;
  ASSERT_TRUE(cia402::decodeStatusword(canopen::getU16(tpdos[0].data), s));
  EXPECT_EQ(s, cia402::State::kSwitchOnDisabled);
  // Stopped: neither PDOs nor SDO.
  r.send(canopen::nmtFrame(canopen::NmtCommand::kStop, 3));
  EXPECT_TRUE(r.sync().empty());
  EXPECT_TRUE(r.send(canopen::sdoUploadRequest(3, 0x6041, 0)).empty());
}

TEST(EmulatedDrive, MappingRulesAndModeAreEnforcedBySdoAborts) {
  Rig r;
  EXPECT_EQ(r.sdoAnswer(canopen::sdoUploadRequest(3, 0x1000, 0)), 0u);
  EXPECT_EQ(r.sdoAnswer(canopen::sdoDownloadRequest(3, 0x6060, 0, 8, 1)), 0x06090030u);   // only mode 10
  EXPECT_EQ(r.sdoAnswer(canopen::sdoDownloadRequest(3, 0x6060, 0, 10, 1)), 0u);
  EXPECT_EQ(r.drive.od().get(0x6061, 0), 10u);
  EXPECT_EQ(r.sdoAnswer(canopen::sdoDownloadRequest(3, 0x1600, 1, 0x60410010, 4)), 0x08000022u);   // PDO valid
  EXPECT_EQ(r.sdoAnswer(canopen::sdoDownloadRequest(3, 0x1400, 1, 0x80000203, 4)), 0u);
  EXPECT_EQ(r.sdoAnswer(canopen::sdoDownloadRequest(3, 0x1600, 1, 0x60410010, 4)), 0x08000022u);   // count not 0
  EXPECT_EQ(r.sdoAnswer(canopen::sdoDownloadRequest(3, 0x1600, 0, 0, 1)), 0u);
  EXPECT_EQ(r.sdoAnswer(canopen::sdoDownloadRequest(3, 0x1600, 1, 0x60410010, 4)), 0x06040041u);   // read-only into an RPDO
  EXPECT_EQ(r.sdoAnswer(canopen::sdoDownloadRequest(3, 0x1600, 1, 0x60400020, 4)), 0x06040041u);   // wrong length
  EXPECT_EQ(r.sdoAnswer(canopen::sdoDownloadRequest(3, 0x1600, 1, 0x20000010, 4)), 0x06040041u);   // no object
  EXPECT_EQ(r.sdoAnswer(canopen::sdoDownloadRequest(3, 0x6072, 0, 40000, 2)), 0x06090030u);
  EXPECT_EQ(r.sdoAnswer(canopen::sdoDownloadRequest(3, 0x6076, 0, 1, 4)), 0x06010002u);   // rated torque is read only
  EXPECT_EQ(r.drive.od().get(0x6076, 0), 2500u);
}

TEST(EmulatedDrive, TorqueOnlyInOperationEnabledClippedToTheLimitZeroInQuickStop) {
  Rig r;
  r.send(canopen::sdoDownloadRequest(3, 0x6072, 0, 1000, 2));
  r.send(canopen::nmtFrame(canopen::NmtCommand::kStart, 0));
  // Synchronous RPDO (type 1, the default): actuated at the next SYNC.
  r.rpdo(cia402::cw::kEnableOperation, 500);   // no skipping the sequence
  r.sync();
  EXPECT_EQ(r.drive.state(), cia402::State::kSwitchOnDisabled);
  EXPECT_EQ(r.drive.torqueActualPermille(), 0);
  for (std::uint16_t cw : {cia402::cw::kShutdown, cia402::cw::kSwitchOn}) {
    r.rpdo(cw, 500);
    r.sync();
    EXPECT_EQ(r.drive.torqueActualPermille(), 0);
  }
  r.rpdo(cia402::cw::kEnableOperation, 1500);
  EXPECT_EQ(r.drive.state(), cia402::State::kSwitchedOn);   // not before the SYNC
  r.sync();
  EXPECT_EQ(r.drive.state(), cia402::State::kOperationEnabled);
  EXPECT_EQ(r.drive.torqueActualPermille(), 1000);   // 0x6072 limit
  EXPECT_NEAR(r.drive.motorTorqueNm(), 2.5, 1e-12);
  auto tpdo = r.sync();
  EXPECT_TRUE(canopen::getU16(tpdo[0].data) & cia402::sw::kBitInternalLimit);
  EXPECT_EQ(static_cast<std::int16_t>(canopen::getU16(tpdo[0].data + 6)), 1000);   // torque actual
  r.rpdo(cia402::cw::kQuickStop, 800);
  r.sync();
  EXPECT_EQ(r.drive.state(), cia402::State::kQuickStopActive);
  EXPECT_EQ(r.drive.torqueActualPermille(), 0);
}

TEST(EmulatedDrive, EventDrivenRpdoActsOnReception) {
  Rig r;
  r.send(canopen::sdoDownloadRequest(3, 0x1400, 2, 255, 1));
  r.send(canopen::nmtFrame(canopen::NmtCommand::kStart, 0));
  r.rpdo(cia402::cw::kShutdown, 0);
  EXPECT_EQ(r.drive.state(), cia402::State::kReadyToSwitchOn);
  r.rpdo(cia402::cw::kSwitchOn, 0);
  r.rpdo(cia402::cw::kEnableOperation, -120);
  EXPECT_EQ(r.drive.state(), cia402::State::kOperationEnabled);
  EXPECT_EQ(r.drive.torqueActualPermille(), -120);
}

TEST(EmulatedDrive, FaultSendsEmcyAndResetClearsIt) {
  Rig r;
  r.send(canopen::nmtFrame(canopen::NmtCommand::kStart, 0));
  r.out.clear();
  r.drive.fault(0x2310, r.out);
  ASSERT_EQ(r.out.size(), 1u);
  EXPECT_EQ(canopen::toString(r.out[0]), "0x083 [8] 10 23 01 00 00 00 00 00");
  r.sync();
  EXPECT_EQ(r.drive.state(), cia402::State::kFault);
  EXPECT_EQ(r.drive.od().get(0x603F, 0), 0x2310u);
  r.rpdo(cia402::cw::kFaultReset, 0);
  const auto frames = r.sync();
  EXPECT_EQ(r.drive.state(), cia402::State::kSwitchOnDisabled);
  ASSERT_EQ(frames.size(), 3u);   // TPDO1, TPDO2, EMCY error reset
  EXPECT_EQ(canopen::toString(frames[2]), "0x083 [8] 00 00 00 00 00 00 00 00");
}

TEST(EmulatedDrive, HeartbeatProducerFollows0x1017) {
  Rig r;
  r.out.clear();
  r.drive.heartbeatIfDue(1'000'000, r.out);
  EXPECT_TRUE(r.out.empty());   // 0x1017 = 0: no heartbeat
  r.send(canopen::sdoDownloadRequest(3, 0x1017, 0, 20, 2));
  r.out.clear();
  int beats = 0;
  for (std::int64_t t = 2'000'000; t < 2'100'000; t += 1000) {
    r.drive.heartbeatIfDue(t, r.out);
  }
  for (const Frame& f : r.out) beats += canopen::cobId(f) == 0x703 ? 1 : 0;
  EXPECT_EQ(beats, 5);   // every 20 ms over 100 ms
  EXPECT_EQ(canopen::toString(r.out[0]), "0x703 [1] 7F");   // pre-operational
}

}  // namespace
}  // namespace lcdr::simulator
