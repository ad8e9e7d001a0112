#include "lcdr/lcmio/node.h"

#include <unistd.h>

#include <cstdlib>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"

namespace lcdr::lcmio {
namespace {

TEST(LcmUrl, ExplicitBeatsEnvironmentBeatsDefault) {
  ::unsetenv("LCM_DEFAULT_URL");
  EXPECT_EQ(lcmUrl(), "udpm://239.255.76.67:7667?ttl=0");
  ::setenv("LCM_DEFAULT_URL", "udpm://239.255.76.67:7701?ttl=0", 1);
  EXPECT_EQ(lcmUrl(), "udpm://239.255.76.67:7701?ttl=0");
  EXPECT_EQ(lcmUrl("memq://"), "memq://");
  ::unsetenv("LCM_DEFAULT_URL");
}

TEST(LcmUrl, AReceiveBufferIsAskedForOnUdpmOnly) {
  EXPECT_EQ(withReceiveBuffer("udpm://239.255.76.67:7667?ttl=0", 100), "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=100");
  EXPECT_EQ(withReceiveBuffer("udpm://239.255.76.67:7667", 100), "udpm://239.255.76.67:7667?recv_buf_size=100");
  EXPECT_EQ(withReceiveBuffer("udpm://239.255.76.67:7667?recv_buf_size=5", 100), "udpm://239.255.76.67:7667?recv_buf_size=5");
  EXPECT_EQ(withReceiveBuffer("memq://", 100), "memq://");
  EXPECT_EQ(withReceiveBuffer("mpudpm://239.255.76.67:7667?ttl=0", 100), "mpudpm://239.255.76.67:7667?ttl=0");
}

// Every Node's UDP socket gets kNodeReceiveBufferBytes (as far as net.core.rmem_max allows):
// a large TRAJECTORY's fragments must fit beside the loop's traffic (port 7827, slot 127).
TEST(Node, ItsUdpSocketHasTheLargeReceiveBuffer) {
  long rmem_max = 0;
  std::ifstream("/proc/sys/net/core/rmem_max") >> rmem_max;
  if (rmem_max < kNodeReceiveBufferBytes) {
    GTEST_SKIP() << "net.core.rmem_max is " << rmem_max << " (scripts/setup raises it as root)";
  }
  Node node("test", "udpm://239.255.76.67:7827?ttl=0");
  ASSERT_GE(node.lcm().getFileno(), 0);   // LCM opens its receive socket (its fileno is a notify pipe)
  // The socket bound to the URL's port, among this process's descriptors.
  int size = -1;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd")) {
    const int fd = std::stoi(entry.path().filename().string());
    sockaddr_in addr{};
    socklen_t addr_len = sizeof addr;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &addr_len) != 0 || addr.sin_family != AF_INET ||
        ntohs(addr.sin_port) != 7827) {
      continue;
    }
    socklen_t len = sizeof size;
    ASSERT_EQ(::getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &size, &len), 0);
  }
  ASSERT_GE(size, 0) << "no socket on port 7827";
  EXPECT_GE(size, kNodeReceiveBufferBytes);   // the kernel reports twice what was set
}

TEST(Node, PublishesWithSequenceNumbersAndReceivesTyped) {
  Node node("test", "memq://");
  std::vector<std::int64_t> seqs;
  node.subscribe<cable_state_t>(channels::CABLE_STATE, [&](const cable_state_t& m) {
    seqs.push_back(m.seq);
    EXPECT_EQ(m.num_winches, 2);
  });
  for (int i = 0; i < 3; ++i) {
    cable_state_t m{};
    m.num_winches = 2;
    m.length_m = {1.0, 2.0};
    m.speed_mps = {0, 0};
    m.tension_n = {0, 0};
    m.setpoint_tension_n = {0, 0};
    m.fault = {0, 0};
    m.drive_state = {0, 0};
    node.publish(channels::CABLE_STATE, m);
  }
  while (node.handle(10) > 0) {
  }
  EXPECT_EQ(seqs, (std::vector<std::int64_t>{0, 1, 2}));
  EXPECT_EQ(node.counters().value("rx_CABLE_STATE"), 3);
  EXPECT_EQ(node.counters().value("tx_CABLE_STATE"), 3);
}

TEST(Node, MalformedMessagesAreCountedNotFatal) {
  Node node("test", "memq://");
  int good = 0;
  node.subscribe<cable_state_t>(channels::CABLE_STATE, [&](const cable_state_t&) { ++good; });
  // A valid encoding whose num_winches is patched to -1: lcm-gen's decode throws.
  cable_state_t m{};
  m.num_winches = 0;
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  ASSERT_GT(m.encode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  // Layout: 8 fingerprint + 8 utime + 8 seq + 1 source + 1 actuator_mode, then int16 count.
  buf[26] = 0xff;
  buf[27] = 0xff;
  node.lcm().publish(channels::CABLE_STATE, buf.data(), static_cast<unsigned>(buf.size()));
  // Garbage and a truncated message too.
  const std::uint8_t garbage[5] = {1, 2, 3, 4, 5};
  node.lcm().publish(channels::CABLE_STATE, garbage, sizeof garbage);
  while (node.handle(10) > 0) {
  }
  EXPECT_EQ(good, 0);
  EXPECT_EQ(node.counters().value("decode_errors"), 2);
  EXPECT_NE(node.lastError().find("CABLE_STATE"), std::string::npos);
  // Still alive: a good message goes through.
  node.publish(channels::CABLE_STATE, m);
  while (node.handle(10) > 0) {
  }
  EXPECT_EQ(good, 1);
}

TEST(Node, HeartbeatCarriesNameStateAndCounters) {
  Node node("estimator", "memq://");
  node.counters()["rejected_msgs"] = 4;
  node.setState(heartbeat_t::STATE_DEGRADED);
  node.setError("something");
  std::vector<heartbeat_t> beats;
  node.subscribe<heartbeat_t>(channels::HEARTBEAT, [&](const heartbeat_t& hb) { beats.push_back(hb); });
  const std::int64_t before = wallUtime();
  node.publishHeartbeat();
  const std::int64_t after = wallUtime();
  while (node.handle(10) > 0) {
  }
  ASSERT_EQ(beats.size(), 1u);
  EXPECT_EQ(beats[0].name, "estimator");
  EXPECT_EQ(beats[0].pid, static_cast<std::int32_t>(::getpid()));
  EXPECT_EQ(beats[0].state, heartbeat_t::STATE_DEGRADED);
  EXPECT_EQ(beats[0].last_error, "something");
  // The one clock rule: HEARTBEAT is stamped with the wall clock.
  EXPECT_GE(beats[0].utime, before);
  EXPECT_LE(beats[0].utime, after);
  bool found = false;
  for (int i = 0; i < beats[0].num_counters; ++i) {
    if (beats[0].counter_names[i] == "rejected_msgs") found = beats[0].counter_values[i] == 4;
  }
  EXPECT_TRUE(found);
}

TEST(Node, HeartbeatCarriesIdentityAndScheduling) {
  Node a("controller", "memq://");
  Node b("controller", "memq://");
  std::vector<heartbeat_t> beats;
  a.subscribe<heartbeat_t>(channels::HEARTBEAT, [&](const heartbeat_t& hb) { beats.push_back(hb); });
  a.setRtWarning("SCHED_FIFO 20 refused: no CAP_SYS_NICE");
  a.publishHeartbeat();
  while (a.handle(10) > 0) {
  }
  ASSERT_EQ(beats.size(), 1u);
  EXPECT_EQ(beats[0].host, hostName());
  EXPECT_FALSE(beats[0].host.empty());
  EXPECT_EQ(beats[0].instance_id, a.instanceId());
  // "<boot id>:<pid>:<start>": the same boot id and pid for two nodes of one process.
  EXPECT_EQ(a.instanceId().substr(0, a.instanceId().rfind(':')), b.instanceId().substr(0, b.instanceId().rfind(':')));
  EXPECT_NE(a.instanceId().find(":" + std::to_string(::getpid()) + ":"), std::string::npos);
  EXPECT_EQ(beats[0].rt_warning, "SCHED_FIFO 20 refused: no CAP_SYS_NICE");
  const SchedulingInfo s = currentScheduling();
  EXPECT_EQ(beats[0].sched_policy, s.policy);
  EXPECT_EQ(beats[0].sched_priority, s.priority);
  EXPECT_NE(beats[0].cpu_mask, 0);   // the process runs on some CPU
  EXPECT_EQ(beats[0].cpu_mask, s.cpu_mask);
}

}  // namespace
}  // namespace lcdr::lcmio
