// lcdr-spy: argument checks, and a real deployment seen through lcm-spy.
//
// The live test runs deploy/sim.yaml (realtime) on a private bus, publishes the channels that
// only tools publish (MISSION_REQUEST, CONTROL_MODE, SIM_DISTURBANCE), and then
//   - runs `lcdr-spy --check`, which resolves every channel's fingerprint with lcm-spy's own
//     class (lcm.spy.LCMTypeDatabase) and decodes every message: no channel may be "??";
//   - runs lcdr-spy (the lcm-spy window) under Xvfb, checks from its output that it found the
//     project's 12 types, and takes a screenshot (build/spy/lcm-spy.png).
// lcm-spy's window itself prints only the number of types it found; the "??" of its channel
// table is not in its output, hence --check. LCM slots 90 (deployment), 91 (an empty bus),
// 92 (a foreign type).
#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/channels.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/sim_disturbance_t.hpp"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

using namespace std::chrono_literals;

const std::string kSpy = testing::binary("lcdr-spy");

// The 11 channels of channels.h and their types (trajectory_segment_t has no channel).
const std::vector<std::pair<std::string, std::string>> kChannels = {
    {"CABLE_STATE", "lcdr.cable_state_t"},   {"CABLE_CMD", "lcdr.cable_cmd_t"},
    {"POSE_ESTIMATE", "lcdr.pose_estimate_t"}, {"TRAJECTORY", "lcdr.trajectory_t"},
    {"MISSION_REQUEST", "lcdr.mission_request_t"}, {"PLANNER_STATUS", "lcdr.planner_status_t"},
    {"CONTROL_MODE", "lcdr.control_mode_t"}, {"CONTROLLER_STATUS", "lcdr.controller_status_t"},
    {"SIM_TRUTH", "lcdr.sim_truth_t"},       {"SIM_DISTURBANCE", "lcdr.sim_disturbance_t"},
    {"HEARTBEAT", "lcdr.heartbeat_t"}};

// runCommand captures stdout only: the messages we check are on stderr, so go through sh.
int runWithStderr(const std::vector<std::string>& argv, std::string* out, std::chrono::milliseconds timeout = 30s) {
  std::string line;
  for (const auto& a : argv) {
    std::string q = "'";
    for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    line += q + "' ";
  }
  return testing::runCommand({"/bin/sh", "-c", line + "2>&1"}, out, timeout);
}

class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    const char* old = std::getenv(name);
    had_ = old != nullptr;
    if (had_) old_ = old;
    if (value != nullptr) ::setenv(name, value, 1);
    else ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (had_) ::setenv(name_.c_str(), old_.c_str(), 1);
    else ::unsetenv(name_.c_str());
  }

 private:
  std::string name_, old_;
  bool had_ = false;
};

// Waits until the child's log matches `re`; returns the match's `group`, or nothing if the
// child exited or `timeout` passed first.
std::optional<std::string> waitForLog(testing::ChildProcess& p, const std::regex& re, std::chrono::seconds timeout,
                                      int group = 0) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string log = p.log();
    std::smatch m;
    if (std::regex_search(log, m, re)) return m[group].str();
    if (!p.running()) return std::nullopt;
    std::this_thread::sleep_for(50ms);
  }
  return std::nullopt;
}

TEST(Spy, RefusesBadArguments) {
  std::string out;
  EXPECT_EQ(runWithStderr({kSpy, "--lcm-url", "not-a-url", "--print-command"}, &out), 2) << out;
  EXPECT_NE(out.find("--lcm-url: 'not-a-url' is not an LCM URL"), std::string::npos) << out;
  EXPECT_EQ(runWithStderr({kSpy, "--lcm-url", "", "--print-command"}, &out), 2) << out;
  EXPECT_EQ(runWithStderr({kSpy, "--bogus"}, &out), 2) << out;
  EXPECT_EQ(runWithStderr({kSpy, "--types-jar", "/nonexistent/types.jar", "--print-command"}, &out), 2) << out;
  EXPECT_NE(out.find("--types-jar: '/nonexistent/types.jar' is not a file"), std::string::npos) << out;
  EXPECT_EQ(runWithStderr({kSpy, "--java", "/nonexistent/java", "--print-command"}, &out), 2) << out;
  EXPECT_NE(out.find("--java: '/nonexistent/java' is not an executable"), std::string::npos) << out;
  for (const char* bad : {"0", "-1", "abc", "nan", "1e9"}) {
    EXPECT_EQ(runWithStderr({kSpy, "--check", bad}, &out), 2) << bad << ": " << out;
  }
  EXPECT_EQ(runWithStderr({kSpy, "--max-heap", "lots", "--print-command"}, &out), 2) << out;
  {
    ScopedEnv no_display("DISPLAY", nullptr);
    EXPECT_EQ(runWithStderr({kSpy, "--lcm-url", testing::privateLcmUrl(91)}, &out), 2) << out;
    EXPECT_NE(out.find("no X display"), std::string::npos) << out;
  }
}

TEST(Spy, CommandUsesTheDeploymentUrlAndTheProjectJars) {
  std::string out;
  const std::string url = testing::privateLcmUrl(91);
  ASSERT_EQ(runWithStderr({kSpy, "--lcm-url", url, "--print-command"}, &out), 0) << out;
  EXPECT_NE(out.find(" lcm.spy.Spy '--lcm-url=" + url + "'"), std::string::npos) << out;
  EXPECT_NE(out.find("/share/java/lcdr_lcmtypes.jar"), std::string::npos) << out;
  EXPECT_NE(out.find("/usr/share/java/lcm.jar:"), std::string::npos) << out;
  EXPECT_NE(out.find("jchart2d.jar"), std::string::npos) << out;
  EXPECT_EQ(out.find("-Xincgc"), std::string::npos) << out;   // refused by Java 17
  EXPECT_EQ(out.find("lcdr_spy_check.jar"), std::string::npos) << out;
  {
    ScopedEnv env("LCM_DEFAULT_URL", "udpm://239.255.76.67:7791?ttl=0");
    ASSERT_EQ(runWithStderr({kSpy, "--print-command"}, &out), 0) << out;
    EXPECT_NE(out.find("'--lcm-url=udpm://239.255.76.67:7791?ttl=0'"), std::string::npos) << out;
    ASSERT_EQ(runWithStderr({kSpy, "--print-command", "--lcm-url", url}, &out), 0) << out;   // the option wins
    EXPECT_NE(out.find("'--lcm-url=" + url + "'"), std::string::npos) << out;
  }
  {
    ScopedEnv env("LCM_DEFAULT_URL", nullptr);
    ASSERT_EQ(runWithStderr({kSpy, "--print-command"}, &out), 0) << out;
    EXPECT_NE(out.find("'--lcm-url=" + std::string(kDefaultLcmUrl) + "'"), std::string::npos) << out;
  }
  ASSERT_EQ(runWithStderr({kSpy, "--print-command", "--check", "2.5", "--lcm-url", url}, &out), 0) << out;
  EXPECT_NE(out.find("lcdr_spy_check.jar"), std::string::npos) << out;
  EXPECT_NE(out.find(" lcdrspy.SpyCheck '" + url + "' 2.5"), std::string::npos) << out;
}

TEST(Spy, CheckFailsOnAnEmptyBusAndOnAForeignType) {
  std::string out;
  EXPECT_EQ(runWithStderr({kSpy, "--check", "1", "--lcm-url", testing::privateLcmUrl(91)}, &out), 1) << out;
  EXPECT_NE(out.find("no message received"), std::string::npos) << out;

  // A message whose fingerprint no class has: lcm-spy's "?? <fingerprint>".
  const std::string url = testing::privateLcmUrl(92);
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    lcm::LCM lcm(url);
    const std::array<unsigned char, 12> data = {0x12, 0x34, 0x56, 0x78, 0x9a, 0xbc, 0xde, 0xf0, 1, 2, 3, 4};
    while (!stop) {
      lcm.publish("NOT_LCDR", data.data(), data.size());
      std::this_thread::sleep_for(20ms);
    }
  });
  const int code = runWithStderr({kSpy, "--check", "2", "--lcm-url", url}, &out);
  stop = true;
  publisher.join();
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("?? 123456789abcdef0"), std::string::npos) << out;
  EXPECT_NE(out.find("1 of 1 channels not decoded"), std::string::npos) << out;
}

// Publishes what only tools publish in a deployment, 5 times a second, until destroyed.
class ToolTraffic {
 public:
  explicit ToolTraffic(const std::string& url) : thread_([this, url] { run(url); }) {}
  ~ToolTraffic() {
    stop_ = true;
    thread_.join();
  }

 private:
  void run(const std::string& url) {
    lcm::LCM lcm(url);
    for (std::int64_t seq = 0; !stop_; ++seq) {
      mission_request_t mission{};
      mission.seq = seq;
      mission.request_id = 1000 + seq;
      mission.kind = mission_request_t::KIND_MOVE_TO;
      mission.target_m[0] = seq % 2 == 0 ? 0.02 : -0.02;
      mission.target_m[2] = -0.4;
      lcm.publish(channels::MISSION_REQUEST, &mission);
      control_mode_t mode{};
      mode.seq = seq;
      mode.mode = control_mode_t::MODE_TRACK;
      mode.reason = "spy_test";
      lcm.publish(channels::CONTROL_MODE, &mode);
      sim_disturbance_t disturbance{};
      disturbance.seq = seq;
      disturbance.clear = true;
      lcm.publish(channels::SIM_DISTURBANCE, &disturbance);
      std::this_thread::sleep_for(200ms);
    }
  }
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(Spy, EveryChannelOfADeploymentDecodes) {
  testing::TempDir dir;
  const std::string url = testing::privateLcmUrl(90);
  testing::ChildProcess launch({testing::binary("lcdr-launch"), std::string(LCDR_SOURCE_DIR) + "/deploy/sim.yaml",
                                "--lcm-url", url, "--set", "SIM_MODE=realtime", "--set", "DDS_DOMAIN=190"},
                               dir.path() + "/launch.log");
  ASSERT_TRUE(waitForLog(launch, std::regex("started \\d+ processes"), 20s).has_value()) << launch.log();
  ToolTraffic traffic(url);
  std::this_thread::sleep_for(1500ms);   // let the planner answer and the controller report

  // Headless: every channel resolved by lcm-spy's own type database, every message decoded.
  std::string out;
  const int code = runWithStderr({kSpy, "--check", "3", "--lcm-url", url}, &out, 60s);
  std::cout << out;
  EXPECT_EQ(code, 0) << out;
  // One type per lcmtypes/*.lcm (lcm.jar and jchart2d.jar hold none).
  EXPECT_NE(out.find("Found " + std::to_string(LCDR_LCM_TYPE_COUNT) + " LCM types"), std::string::npos) << out;
  for (const auto& [channel, type] : kChannels) {
    EXPECT_TRUE(std::regex_search(out, std::regex("\n" + channel + " +" + type + " +[1-9][0-9]* +0\n")))
        << channel << " is not decoded as " << type << ":\n" << out;
  }
  EXPECT_EQ(out.find("??"), std::string::npos) << out;
  ASSERT_TRUE(launch.running()) << launch.log();

  // The window, under Xvfb.
  if (std::string(LCDR_XVFB).empty()) {
    GTEST_SKIP() << "Xvfb is not installed (Debian package xvfb, in scripts/setup): lcm-spy's window not tested";
  }
  testing::ChildProcess xvfb({LCDR_XVFB, "-displayfd", "1", "-nolisten", "tcp", "-screen", "0", "800x600x24"},
                             dir.path() + "/xvfb.log");
  const auto display_number = waitForLog(xvfb, std::regex("(^|\n)([0-9]+)\n"), 20s, 2);
  ASSERT_TRUE(display_number.has_value()) << xvfb.log();
  const std::string display = ":" + *display_number;
  testing::ChildProcess spy({kSpy, "--lcm-url", url}, dir.path() + "/spy.log", {"DISPLAY=" + display});
  const auto found = waitForLog(spy, std::regex("Found ([0-9]+) LCM types"), 30s, 1);
  ASSERT_TRUE(found.has_value()) << spy.log();
  // lcm.jar and jchart2d.jar hold no LCM types ("Found 0 LCM types" without the project's
  // jar): the ones found are the project's, one per lcmtypes/*.lcm (12).
  EXPECT_EQ(*found, std::to_string(LCDR_LCM_TYPE_COUNT)) << spy.log();
  // lcdr-spy exec'd java: the pid we started is the JVM, so SIGTERM reaches it.
  const std::string exe = std::filesystem::read_symlink("/proc/" + std::to_string(spy.pid()) + "/exe").string();
  EXPECT_NE(exe.find("java"), std::string::npos) << exe;
  std::this_thread::sleep_for(5s);   // the table fills and its rates settle
  ASSERT_TRUE(spy.running()) << spy.log();

  if (!std::string(LCDR_XWD).empty() && !std::string(LCDR_CONVERT).empty()) {
    const std::string png = std::string(LCDR_BINARY_DIR) + "/spy/lcm-spy.png";
    std::filesystem::create_directories(std::string(LCDR_BINARY_DIR) + "/spy");
    std::filesystem::remove(png);
    const std::string xwd = dir.path() + "/root.xwd";
    ASSERT_EQ(runWithStderr({LCDR_XWD, "-root", "-silent", "-display", display, "-out", xwd}, &out), 0) << out;
    ASSERT_EQ(runWithStderr({LCDR_CONVERT, "xwd:" + xwd, "png:" + png}, &out), 0) << out;
    EXPECT_GT(std::filesystem::file_size(png), 1000u);
    std::cout << "screenshot: " << png << "\n";
  } else {
    std::cout << "no xwd or convert (x11-apps, imagemagick): no screenshot\n";
  }
  EXPECT_EQ(spy.stop(), 128 + SIGTERM) << spy.log();
  std::cout << "lcm-spy output:\n" << spy.log();
}

}  // namespace
}  // namespace lcdr
