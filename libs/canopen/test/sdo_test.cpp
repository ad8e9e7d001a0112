// SDO server answers and aborts, and the client over a real unix seqpacket bus: a
// successful transfer, an abort from the drive, and a timeout (client sends 0x05040000).
#include <sys/socket.h>

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "lcdr/canopen/sdo.h"

namespace lcdr::canopen {
namespace {

ObjectDictionary drive() {
  ObjectDictionary od;
  od.add(0x6060, 0, 1, 0, Access::kReadWrite);
  od.add(0x6041, 0, 2, 0x0250, Access::kReadOnly, true);
  od.add(0x1017, 0, 2, 0, Access::kReadWrite);
  od.add(0x1600, 0, 1, 0, Access::kReadWrite);
  od.add(0x1600, 1, 4, 0, Access::kReadWrite);
  od.add(0x2001, 0, 4, 0, Access::kWriteOnly);
  od.setWriteHook([](std::uint16_t index, std::uint8_t, std::uint32_t value) -> std::uint32_t {
    if (index == 0x6060 && value != 10) return sdo::kAbortValueRange;   // only mode 10 supported
    return 0;
  });
  return od;
}

TEST(SdoServer, AnswersUploadAndDownload) {
  ObjectDictionary od = drive();
  SdoServer server(3, od);
  auto r = server.handle(sdoUploadRequest(3, 0x6041, 0));
  ASSERT_TRUE(r);
  EXPECT_EQ(toString(*r), "0x583 [8] 4B 41 60 00 50 02 00 00");
  r = server.handle(sdoDownloadRequest(3, 0x6060, 0, 10, 1));
  ASSERT_TRUE(r);
  EXPECT_EQ(toString(*r), "0x583 [8] 60 60 60 00 00 00 00 00");
  EXPECT_EQ(od.get(0x6060, 0), 10u);
  EXPECT_FALSE(server.handle(sdoUploadRequest(4, 0x6041, 0)));   // another node's request
  EXPECT_FALSE(server.handle(heartbeatFrame(3, NmtState::kOperational)));
  EXPECT_EQ(server.aborts(), 0);
}

TEST(SdoServer, AbortsWithTheCia301Codes) {
  ObjectDictionary od = drive();
  SdoServer server(1, od);
  const auto code = [&](const Frame& req) {
    const auto r = server.handle(req);
    EXPECT_TRUE(r);
    const auto m = decodeSdo(*r);
    EXPECT_TRUE(m && m->kind == SdoMessage::Kind::kAbort);
    return m ? m->value : 0u;
  };
  EXPECT_EQ(code(sdoUploadRequest(1, 0x2000, 0)), 0x06020000u);               // no object
  EXPECT_EQ(code(sdoUploadRequest(1, 0x1600, 9)), 0x06090011u);               // no sub-index
  EXPECT_EQ(code(sdoDownloadRequest(1, 0x6041, 0, 1, 2)), 0x06010002u);       // read only
  EXPECT_EQ(code(sdoUploadRequest(1, 0x2001, 0)), 0x06010001u);               // write only
  EXPECT_EQ(code(sdoDownloadRequest(1, 0x1017, 0, 100, 4)), 0x06070010u);     // 4 bytes into a u16
  EXPECT_EQ(code(sdoDownloadRequest(1, 0x6060, 0, 8, 1)), 0x06090030u);       // hook: value range
  EXPECT_EQ(code(makeFrame(0x601, {0xE0, 0x60, 0x60, 0, 0, 0, 0, 0})), 0x05040001u);   // unknown cs
  EXPECT_EQ(od.get(0x6060, 0), 0u);   // nothing was written
  EXPECT_EQ(server.aborts(), 7);
  // An abort from the client is not answered.
  EXPECT_FALSE(server.handle(sdoAbort(1, 0x6060, 0, sdo::kAbortTimeout, true)));
}

// A socketpair is the same SEQPACKET transport as the unix bus (one frame per datagram).
struct Pair {
  Pair() {
    int fds[2];
    EXPECT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds), 0);
    master = std::make_unique<Bus>(fds[0], "master");
    slave = std::make_unique<Bus>(fds[1], "slave");
  }
  std::unique_ptr<Bus> master, slave;
};

TEST(SdoClient, DownloadUploadAndDriveAbort) {
  Pair pair;
  ObjectDictionary od = drive();
  SdoServer server(2, od);
  std::atomic<bool> stop{false};
  std::thread slave([&] {
    Frame f;
    while (!stop) {
      if (pair.slave->read(f, 10000) != Bus::kFrame) continue;
      if (auto r = server.handle(f)) pair.slave->write(*r);
    }
  });
  std::vector<Frame> others;
  SdoClient client(*pair.master, 500, [&](const Frame& f) { others.push_back(f); });
  client.download(2, 0x6060, 0, 10, 1);
  EXPECT_EQ(od.get(0x6060, 0), 10u);
  EXPECT_EQ(client.upload(2, 0x6041, 0), 0x0250u);
  try {
    client.download(2, 0x2000, 0, 1, 4);
    ADD_FAILURE() << "no abort";
  } catch (const SdoError& e) {
    EXPECT_EQ(e.abort_code, sdo::kAbortNoObject);
    EXPECT_EQ(e.index, 0x2000);
    EXPECT_NE(std::string(e.what()).find("object does not exist"), std::string::npos) << e.what();
  }
  stop = true;
  slave.join();
}

TEST(SdoClient, TimeoutThrowsAndAbortsTheTransfer) {
  Pair pair;
  SdoClient client(*pair.master, 50);
  pair.slave->write(heartbeatFrame(2, NmtState::kBootUp));   // unrelated traffic meanwhile
  try {
    client.upload(2, 0x6041, 0);
    ADD_FAILURE() << "no timeout";
  } catch (const SdoError& e) {
    EXPECT_EQ(e.abort_code, 0x05040000u);
    EXPECT_NE(std::string(e.what()).find("SDO protocol timed out"), std::string::npos) << e.what();
  }
  // The silent drive sees the request, then the client's abort with 0x05040000.
  Frame f;
  ASSERT_EQ(pair.slave->read(f, 100000), Bus::kFrame);
  EXPECT_EQ(toString(f), "0x602 [8] 40 41 60 00 00 00 00 00");
  ASSERT_EQ(pair.slave->read(f, 100000), Bus::kFrame);
  EXPECT_EQ(toString(f), "0x602 [8] 80 41 60 00 00 00 04 05");
}

}  // namespace
}  // namespace lcdr::canopen
