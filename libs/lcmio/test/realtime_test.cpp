// The process side of the real-time request: LCDR_REALTIME parsing, and the warning that
// compares the request with what the kernel gave (the scheduling is left as it is here: the
// test asks for something this process does not have and checks that it is named).
#include <sched.h>
#include <stdlib.h>

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "lcdr/lcmio/node.h"
#include "lcdr/lcmio/realtime.h"

namespace lcdr::lcmio {
namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(Realtime, ParsesTheLauncherFormat) {
  const RealtimeRequestEnv r = parseRealtimeRequest("policy=fifo priority=20 cpus=0,3 lock_memory=1");
  EXPECT_EQ(r.policy, SCHED_FIFO);
  EXPECT_EQ(r.priority, 20);
  EXPECT_EQ(r.cpu_mask, 0b1001);
  EXPECT_TRUE(r.lock_memory);
  EXPECT_EQ(parseRealtimeRequest("policy=other lock_memory=0").policy, SCHED_OTHER);
  EXPECT_EQ(parseRealtimeRequest("").policy, -1);
  EXPECT_THROW(parseRealtimeRequest("policy=batch"), std::invalid_argument);
  EXPECT_THROW(parseRealtimeRequest("priority=100"), std::invalid_argument);
  EXPECT_THROW(parseRealtimeRequest("cpus=0,x"), std::invalid_argument);
  EXPECT_THROW(parseRealtimeRequest("nice=3"), std::invalid_argument);
}

TEST(Realtime, WarnsAboutWhatWasAskedForAndNotObtained) {
  const SchedulingInfo now = currentScheduling();
  ::unsetenv("LCDR_LOCK_MEMORY");
  // What this process has: no warning.
  std::string asked = now.policy == SCHED_FIFO ? "policy=fifo priority=" + std::to_string(now.priority)
                      : now.policy == SCHED_OTHER ? std::string("policy=other")
                                                   : std::string("");
  ::setenv("LCDR_REALTIME", asked.c_str(), 1);
  EXPECT_EQ(applyRealtimeEnvironment(), "");

  // A priority it does not have, and a CPU set it does not run on.
  const int other_priority = now.priority == 42 ? 43 : 42;
  const std::int64_t other_mask = now.cpu_mask == 1 ? 2 : 1;
  asked = "policy=fifo priority=" + std::to_string(other_priority) + " cpus=" + (other_mask == 1 ? "0" : "1");
  ::setenv("LCDR_REALTIME", asked.c_str(), 1);
  const std::string w = applyRealtimeEnvironment();
  EXPECT_TRUE(contains(w, "asked for SCHED_FIFO " + std::to_string(other_priority) + ", runs under ")) << w;
  EXPECT_TRUE(contains(w, "asked for cpus " + std::string(other_mask == 1 ? "0" : "1") + ", runs on cpus ")) << w;

  ::setenv("LCDR_REALTIME", "policy=sideways", 1);
  EXPECT_TRUE(contains(applyRealtimeEnvironment(), "policy must be fifo, rr, other or inherit"));
  ::unsetenv("LCDR_REALTIME");
  EXPECT_EQ(applyRealtimeEnvironment(), "");
}

}  // namespace
}  // namespace lcdr::lcmio
