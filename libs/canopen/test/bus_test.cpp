// Frame I/O over the unix seqpacket test bus (listener + connect in a per-test TempDir),
// bus specifications, and SocketCAN on a vcan interface when the kernel has one.
#include <gtest/gtest.h>

#include <cstdlib>

#include "lcdr/canopen/bus.h"
#include "lcdr/testing/process.h"

namespace lcdr::canopen {
namespace {

TEST(CanopenBus, ParsesSpecsAndRejectsBadOnesByValue) {
  EXPECT_EQ(parseBusSpec("socketcan:can0").kind, BusSpec::Kind::kSocketCan);
  EXPECT_EQ(parseBusSpec("socketcan:can0").target, "can0");
  EXPECT_EQ(parseBusSpec("unix:/tmp/x.sock").kind, BusSpec::Kind::kUnix);
  for (const char* bad : {"can0", "socketcan:", "unix:", "tcp:1.2.3.4", "socketcan:averyveryverylongname"}) {
    try {
      parseBusSpec(bad);
      ADD_FAILURE() << bad;
    } catch (const BusError& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(parseBusSpec("unix:/" + std::string(200, 'x')), BusError);
}

TEST(CanopenBus, UnixSeqpacketCarriesOneFramePerDatagramBothWays) {
  lcdr::testing::TempDir dir;
  const std::string path = dir.path() + "/bus.sock";
  UnixBusListener listener(path);
  auto master = Bus::open("unix:" + path, 1000);
  auto slave = listener.accept(1000000);
  ASSERT_TRUE(slave);
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(master->write(makeFrame(0x200 + 1 + (i % 6), {static_cast<std::uint8_t>(i), 0x00, 0x06, 0xFF})));
  }
  ASSERT_TRUE(master->write(syncFrame()));
  Frame f;
  for (int i = 0; i < 100; ++i) {
    ASSERT_EQ(slave->read(f, 100000), Bus::kFrame);
    EXPECT_EQ(cobId(f), 0x200u + 1 + (i % 6));
    EXPECT_EQ(f.data[0], i);
  }
  ASSERT_EQ(slave->read(f, 100000), Bus::kFrame);
  EXPECT_TRUE(isSync(f));
  EXPECT_EQ(slave->read(f, 1000), Bus::kTimeout);
  ASSERT_TRUE(slave->write(heartbeatFrame(1, NmtState::kOperational)));
  ASSERT_EQ(master->read(f, 100000), Bus::kFrame);
  EXPECT_EQ(toString(f), "0x701 [1] 05");
  EXPECT_EQ(master->framesSent(), 101);
  // The peer going away is seen as a closed bus, on read and on write.
  slave.reset();
  EXPECT_EQ(master->read(f, 100000), Bus::kClosed);
  EXPECT_FALSE(master->write(syncFrame()));
}

TEST(CanopenBus, ConnectWithoutListenerFailsWithAHint) {
  lcdr::testing::TempDir dir;
  try {
    Bus::open("unix:" + dir.path() + "/nobody.sock", 50);
    ADD_FAILURE();
  } catch (const BusError& e) {
    EXPECT_NE(std::string(e.what()).find("nobody.sock"), std::string::npos) << e.what();
  }
}

TEST(CanopenBus, SocketCanOnVcanWhenAvailable) {
  const char* env = std::getenv("LCDR_VCAN");
  const std::string ifname = env ? env : "vcan0";
  std::string why;
  if (!socketCanAvailable(ifname, &why)) {
    GTEST_SKIP() << "no SocketCAN interface " << ifname << " on this machine: " << why
                 << " (create one with: ip link add dev vcan0 type vcan && ip link set up vcan0)";
  }
  // Two raw sockets on one vcan see each other's frames (loopback is on by default).
  auto a = Bus::open("socketcan:" + ifname);
  auto b = Bus::open("socketcan:" + ifname);
  ASSERT_TRUE(a->write(sdoDownloadRequest(1, 0x6060, 0, 10, 1)));
  Frame f;
  ASSERT_EQ(b->read(f, 500000), Bus::kFrame);
  EXPECT_EQ(toString(f), "0x601 [8] 2F 60 60 00 0A 00 00 00");
}

TEST(CanopenBus, SocketCanUnavailableIsAClearError) {
  std::string why;
  if (socketCanAvailable("lcdrnosuch0", &why)) GTEST_SKIP() << "odd: lcdrnosuch0 exists";
  EXPECT_FALSE(why.empty());
  try {
    Bus::open("socketcan:lcdrnosuch0");
    ADD_FAILURE();
  } catch (const BusError& e) {
    EXPECT_NE(std::string(e.what()).find("socketcan:lcdrnosuch0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lcdr::canopen
