#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/lcmio/node.h"

namespace lcdr::lcmio {
namespace {

// The loop's own HEARTBEATs come back to it on memq:// (one instance, its own subscriber).
struct Beats {
  explicit Beats(Node& node) {
    node.subscribe<heartbeat_t>(channels::HEARTBEAT, [this](const heartbeat_t& hb) { all.push_back(hb); });
  }
  std::vector<heartbeat_t> all;
};

TEST(NodeLoop, RejectsBadArgumentsNamingThem) {
  Node node("loop", "memq://");
  for (double rate : {0.0, -10.0, std::nan(""), HUGE_VAL}) {
    try {
      NodeLoop loop(node, rate);
      ADD_FAILURE() << "rate " << rate << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("heartbeat_rate_hz"), std::string::npos) << e.what();
    }
  }
  try {
    NodeLoop loop(node, 10.0, 0);
    ADD_FAILURE() << "idle_wait_us 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("idle_wait_us"), std::string::npos) << e.what();
  }
  NodeLoop loop(node, 10.0);
  EXPECT_THROW(loop.watch({}, [] {}), std::invalid_argument);
}

TEST(NodeLoop, SpinCallsTheWorkUntilStopThenSaysStopping) {
  Node node("loop", "memq://");
  Beats beats(node);
  node.setState(heartbeat_t::STATE_RUNNING);
  NodeLoop loop(node, 10.0, 100'000);
  constexpr int kCalls = 25;
  constexpr std::int64_t kPeriod_us = 2000;
  int calls = 0;
  std::int64_t last_now = 0;
  bool monotonic = true;
  const std::int64_t wall_before = wallUtime();
  loop.spin([&](std::int64_t now) {
    monotonic = monotonic && now >= last_now;
    last_now = now;
    if (++calls == kCalls) loop.stop();
    return now + kPeriod_us;
  });
  while (node.handle(0) > 0) {   // the STOPPING beat, published after the loop
  }
  const std::int64_t wall_after = wallUtime();
  EXPECT_EQ(calls, kCalls);   // stop() ends the loop after the current wake-up, not later
  EXPECT_TRUE(monotonic);
  EXPECT_GE(loop.wakeups(), kCalls);
  ASSERT_GE(beats.all.size(), 2u);   // start() and finish() at least
  EXPECT_EQ(beats.all.front().state, heartbeat_t::STATE_RUNNING);
  EXPECT_EQ(beats.all.back().state, heartbeat_t::STATE_STOPPING);
  for (std::size_t i = 0; i < beats.all.size(); ++i) {
    EXPECT_EQ(beats.all[i].seq, static_cast<std::int64_t>(i));
    EXPECT_GE(beats.all[i].utime, wall_before);   // the wall clock, whatever the node does
    EXPECT_LE(beats.all[i].utime, wall_after);
  }
  EXPECT_FALSE(loop.running());
}

TEST(NodeLoop, HeartbeatKeepsItsRateHoweverOftenTheLoopWakes) {
  Node node("loop", "memq://");
  Beats beats(node);
  constexpr double kRate_hz = 50.0;
  NodeLoop loop(node, kRate_hz, 100'000);
  // The work asks to run every 0.5 ms: ~40 wake-ups per heartbeat period.
  const std::int64_t start = monotonicUtime();
  constexpr std::int64_t kRun_us = 300'000;
  loop.spin([&](std::int64_t now) {
    if (now - start >= kRun_us) loop.stop();
    return now + 500;
  });
  const std::int64_t elapsed_us = monotonicUtime() - start;
  while (node.handle(0) > 0) {
  }
  // Periodic beats are at least 1/rate apart on the monotonic clock, so at most
  // elapsed * rate + 1 of them (the first one from start()), plus finish()'s.
  const auto bound = static_cast<std::size_t>(std::floor(elapsed_us * 1e-6 * kRate_hz)) + 2;
  std::printf("NodeLoop: %zu heartbeats in %.1f ms at %.0f Hz (bound %zu), %lld wake-ups\n", beats.all.size(),
              elapsed_us * 1e-3, kRate_hz, bound, static_cast<long long>(loop.wakeups()));
  EXPECT_LE(beats.all.size(), bound);
  EXPECT_GE(beats.all.size(), 2u);
  // The loop woke for the work far more often than it beat: the rate is the loop's, not the work's.
  EXPECT_GT(loop.wakeups(), static_cast<std::int64_t>(beats.all.size()));
}

TEST(NodeLoop, WatchedDescriptorIsHandledBeforeLcmAndNegativeIsNotPolled) {
  Node node("loop", "memq://");
  NodeLoop loop(node, 10.0);
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  bool watching = true;
  std::vector<std::string> order;
  loop.watch([&] { return watching ? fds[0] : -1; },
             [&] {
               char c = 0;
               ASSERT_EQ(::read(fds[0], &c, 1), 1);
               order.push_back(std::string("fd:") + c);
             });
  node.subscribe<cable_state_t>(channels::CABLE_STATE, [&](const cable_state_t&) { order.push_back("lcm"); });
  cable_state_t m{};
  node.publish(channels::CABLE_STATE, m);
  ASSERT_EQ(::write(fds[1], "a", 1), 1);
  EXPECT_EQ(loop.waitUntil(monotonicUtime() + 1'000'000), 1);
  EXPECT_EQ(order, (std::vector<std::string>{"fd:a", "lcm"}));
  // Nothing there and the deadline passed: at once, nothing handled.
  EXPECT_EQ(loop.waitUntil(monotonicUtime() - 1), 0);
  // Not watched (fd() < 0): a readable pipe is left alone.
  watching = false;
  ASSERT_EQ(::write(fds[1], "b", 1), 1);
  EXPECT_EQ(loop.waitUntil(monotonicUtime() + 1000), 0);
  EXPECT_EQ(order.size(), 2u);
  watching = true;
  EXPECT_EQ(loop.waitUntil(monotonicUtime() + 1'000'000), 0);   // the pipe only: no LCM message
  EXPECT_EQ(order.back(), "fd:b");
  ::close(fds[0]);
  ::close(fds[1]);
}

}  // namespace
}  // namespace lcdr::lcmio
