// lcdr-launch applies a process's real-time settings (manifest `realtime:`) and the process
// reports in HEARTBEAT what it got: an lcdr-planner child under SCHED_FIFO, pinned to one
// CPU, with its memory locked; `lcdr-launch --status` shows it. Then the same manifest under
// `capsh --drop=cap_sys_nice,cap_ipc_lock` with a small RLIMIT_MEMLOCK: the launcher warns,
// the child runs under SCHED_OTHER without a lock (the documented fallback) and puts what was
// refused into HEARTBEAT's rt_warning. LCM port slots 68, 69 (tests/CMakeLists.txt).
// A real-time child starts at normal priority and raises itself once loaded.
#include <sched.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/launch/realtime.h"
#include "lcdr/launch/recorder.h"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;

enum Slot { kAllowedUrl = 68, kRefusedUrl = 69 };
constexpr int kPriority = 11;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

struct Beats {
  std::optional<heartbeat_t> last;
  void handle(const lcm::ReceiveBuffer*, const std::string&, const heartbeat_t* h) {
    if (h->name == "planner") last = *h;
  }
};

// The planner's first HEARTBEAT on `url` (within 15 s; it stays STARTING without an estimate).
std::optional<heartbeat_t> plannerHeartbeat(const std::string& url, ChildProcess& launcher) {
  lcm::LCM lcm(url);
  if (!lcm.good()) return std::nullopt;
  Beats beats;
  lcm.subscribe(channels::HEARTBEAT, &Beats::handle, &beats);
  const auto deadline = std::chrono::steady_clock::now() + 15s;
  while (std::chrono::steady_clock::now() < deadline && launcher.running()) {
    lcm.handleTimeout(50);
    if (beats.last) return beats.last;
  }
  return std::nullopt;
}

class LaunchRealtimeTest : public ::testing::Test {
 protected:
  std::string writeManifest(const std::string& url) {
    cpu_ = launch::onlineCpuCount() - 1;   // the last CPU: a real pinning whenever there are two
    const std::string path = dir_.path() + "/rt.yaml";
    std::ofstream(path) << "lcm_url: \"" << url << "\"\nprocesses:\n"
                        << "  - name: planner\n    command: [lcdr-planner, --config, \"${LCDR_CONFIG}\"]\n"
                        << "    realtime: {policy: fifo, priority: " << kPriority << ", cpus: [" << cpu_
                        << "], lock_memory: true}\n";
    return path;
  }

  testing::TempDir dir_;
  int cpu_ = 0;
};

TEST_F(LaunchRealtimeTest, ChildGetsFifoAffinityAndLockAndReportsThemInHeartbeat) {
  if (!launch::realtimePriorityAllowed(kPriority)) GTEST_SKIP() << "SCHED_FIFO is not permitted here (no CAP_SYS_NICE)";
  const std::string url = testing::privateLcmUrl(kAllowedUrl);
  ChildProcess launcher({testing::binary("lcdr-launch"), writeManifest(url), "--lcm-url", url},
                        dir_.path() + "/launch.log");
  const std::optional<heartbeat_t> h = plannerHeartbeat(url, launcher);
  ASSERT_TRUE(h) << launcher.log();
  EXPECT_EQ(h->sched_policy, heartbeat_t::POLICY_FIFO);
  EXPECT_EQ(h->sched_priority, kPriority);
  EXPECT_EQ(h->cpu_mask, std::int64_t{1} << cpu_);
  EXPECT_TRUE(h->memory_locked);
  EXPECT_EQ(h->rt_warning, "");
  EXPECT_FALSE(contains(launcher.log(), "WARNING")) << launcher.log();

  std::string status;
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-launch"), "--status", "--lcm-url", url}, &status), 0) << status;
  EXPECT_TRUE(contains(status, "sched: FIFO " + std::to_string(kPriority) + " cpus " + std::to_string(cpu_) + " locked"))
      << status;
  EXPECT_FALSE(contains(status, "real-time warning")) << status;
  launcher.stop();
}

// A real-time process starts at normal priority (an LCDR program raises itself once loaded, as
// the test above shows): its loading never runs at the loop's priority (deploy/README.md,
// "Real-time settings"). A child that is not an LCDR program shows what it was started with.
TEST_F(LaunchRealtimeTest, ARealtimeChildStartsAtNormalPriority) {
  if (!launch::realtimePriorityAllowed(kPriority)) GTEST_SKIP() << "SCHED_FIFO is not permitted here (no CAP_SYS_NICE)";
  const std::string out = dir_.path() + "/sched.txt";
  const std::string path = dir_.path() + "/start.yaml";
  std::ofstream(path) << "lcm_url: \"" << testing::privateLcmUrl(kAllowedUrl) << "\"\nprocesses:\n"
                      << "  - name: probe\n    command: [/bin/sh, -c, \"chrt -p $$ > " << out << "\"]\n    realtime: {policy: fifo, priority: " << kPriority << "}\n    restart: never\n";
  std::string log;
  testing::runCommand({testing::binary("lcdr-launch"), path}, &log);
  const std::string got = testing::readFile(out);
  EXPECT_TRUE(contains(got, "SCHED_OTHER")) << got << log;
}

TEST_F(LaunchRealtimeTest, WithoutCapSysNiceItWarnsAndFallsBackToSchedOther) {
  const std::string capsh = "/usr/sbin/capsh";
  if (::access(capsh.c_str(), X_OK) != 0) GTEST_SKIP() << "capsh (Debian package libcap2-bin) is not installed";
  const std::string url = testing::privateLcmUrl(kRefusedUrl);
  // Without CAP_SYS_NICE no real-time policy; without CAP_IPC_LOCK and with a 64 KiB
  // RLIMIT_MEMLOCK no mlockall (a process needs megabytes).
  ChildProcess launcher({capsh, "--drop=cap_sys_nice,cap_ipc_lock", "--", "-c",
                         "ulimit -l 64 && exec \"$0\" \"$@\"", testing::binary("lcdr-launch"), writeManifest(url),
                         "--lcm-url", url},
                        dir_.path() + "/launch.log");
  const std::optional<heartbeat_t> h = plannerHeartbeat(url, launcher);
  ASSERT_TRUE(h) << launcher.log();
  EXPECT_EQ(h->sched_policy, heartbeat_t::POLICY_OTHER);   // the fallback
  EXPECT_EQ(h->sched_priority, 0);
  EXPECT_EQ(h->cpu_mask, std::int64_t{1} << cpu_);          // affinity needs no privilege
  EXPECT_FALSE(h->memory_locked);
  EXPECT_TRUE(contains(h->rt_warning, "asked for SCHED_FIFO " + std::to_string(kPriority) + ", runs under SCHED_OTHER"))
      << h->rt_warning;
  EXPECT_TRUE(contains(h->rt_warning, "mlockall refused")) << h->rt_warning;

  // The launcher said so, once, and printed the process's own warning from its HEARTBEAT.
  std::this_thread::sleep_for(300ms);
  const std::string log = launcher.log();
  const std::string refused = "lcdr-launch: WARNING: SCHED_FIFO " + std::to_string(kPriority) +
                              " refused (Operation not permitted: needs CAP_SYS_NICE";
  EXPECT_TRUE(contains(log, refused)) << log;
  EXPECT_EQ(log.find(refused), log.rfind(refused)) << "warned more than once:\n" << log;
  EXPECT_TRUE(contains(log, "'planner' (pid " + std::to_string(h->pid) + ") real-time warning: ")) << log;
  EXPECT_TRUE(contains(log, "[planner] planner: real-time: WARNING: ")) << log;

  std::string status;
  EXPECT_EQ(testing::runCommand({testing::binary("lcdr-launch"), "--status", "--lcm-url", url}, &status), 0) << status;
  EXPECT_TRUE(contains(status, "sched: OTHER cpus " + std::to_string(cpu_) + " not locked")) << status;
  EXPECT_TRUE(contains(status, "real-time warning: ")) << status;
  launcher.stop();
}

// The recorder never outranks the loop: SCHED_FIFO 1 below a real-time chain (asked for in the
// manifest, or inherited from a launcher under chrt), normal priority beside a normal one.
TEST_F(LaunchRealtimeTest, RecorderRunsBelowTheChain) {
  if (!launch::realtimePriorityAllowed(kPriority)) GTEST_SKIP() << "SCHED_FIFO is not permitted here (no CAP_SYS_NICE)";
  const std::string url = testing::privateLcmUrl(kAllowedUrl);
  const std::string rt_manifest = writeManifest(url);
  const std::string plain = dir_.path() + "/plain.yaml";
  std::ofstream(plain) << "lcm_url: \"" << url << "\"\nprocesses:\n  - name: a\n    command: [/bin/true]\n";
  const std::string log = dir_.path() + "/x.lcmlog";
  const auto recorderLine = [&](const std::vector<std::string>& argv) {
    std::string out;
    EXPECT_EQ(testing::runCommand(argv, &out), 0) << out;
    const std::size_t at = out.find("recorder (not required): ");
    return at == std::string::npos ? std::string("(none)") : out.substr(at, out.find('\n', at) - at);
  };
  const std::string launcher = testing::binary("lcdr-launch");
  std::string line = recorderLine({launcher, rt_manifest, "--record", log, "--dry-run"});
  EXPECT_TRUE(contains(line, "chrt -f 1 ")) << line;
  line = recorderLine({launcher, plain, "--record", log, "--dry-run"});
  EXPECT_FALSE(contains(line, "chrt")) << line;
  EXPECT_TRUE(contains(line, "lcdr-record")) << line;
  line = recorderLine({"/usr/bin/chrt", "-f", "10", launcher, plain, "--record", log, "--dry-run"});
  EXPECT_TRUE(contains(line, "chrt -f 1 ")) << line;
}

}  // namespace
}  // namespace lcdr
