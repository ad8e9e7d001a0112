// lcdr-dds-bridge end to end, with lcdr-dds-supervisor as the external supervisor (a separate
// process on a private DDS domain, loopback only). LCM slots 70..72, DDS domains 170..172.
//   EndToEnd: deploy/sim.yaml (realtime) with the bridge: state at the configured rate, the ROS 2
//     type name on the wire, MOVE_TO -> ACCEPTED -> arrives, invalid commands REJECTED with a
//     reason and the robot does not move, a mode request acked.
//   LcmRestart: the estimator is stopped and restarted under a running bridge: the state says
//     "not fresh" with no position instead of repeating the last one, then is fresh again.
//   Security: with the DDS-Security profile (make_test_profile), an authorised supervisor reads
//     state and is answered; an unauthenticated one and one with another CA's certificate get no
//     data and their commands never reach the bridge (its HEARTBEAT counters say so).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

const std::string kSourceDir = LCDR_SOURCE_DIR;
const std::string kConfig = LCDR_DEFAULT_CONFIG;

struct Result {
  int code = -1;
  std::string out;
};

// Runs lcdr-dds-supervisor to completion.
Result supervisor(int domain, const std::vector<std::string>& args, const std::vector<std::string>& security = {}) {
  std::vector<std::string> argv{testing::binary("lcdr-dds-supervisor"), "--domain", std::to_string(domain)};
  argv.insert(argv.end(), security.begin(), security.end());
  argv.insert(argv.end(), args.begin(), args.end());
  Result r;
  r.code = testing::runCommand(argv, &r.out, std::chrono::seconds(60));
  return r;
}

// The value of `key=` in the first line starting with `line` (e.g. "state_samples"), or "".
std::string field(const std::string& out, const std::string& line, const std::string& key) {
  std::istringstream in(out);
  std::string l;
  while (std::getline(in, l)) {
    if (l.rfind(line, 0) != 0) continue;
    const std::regex re("(^| )" + key + "=([^ ]*)");
    std::smatch m;
    if (std::regex_search(l, m, re)) return m[2];
  }
  return "";
}

double number(const std::string& out, const std::string& line, const std::string& key) {
  const std::string v = field(out, line, key);
  return v.empty() ? std::nan("") : std::strtod(v.c_str(), nullptr);
}

std::vector<double> position(const std::string& out) {
  std::vector<double> p;
  std::stringstream ss(field(out, "last_state", "position"));
  std::string item;
  while (std::getline(ss, item, ',')) p.push_back(std::strtod(item.c_str(), nullptr));
  return p;
}

// Watches until the estimate is fresh (the chain is up), at most `tries` times `seconds`.
Result watchUntilFresh(int domain, int tries = 15, const std::string& seconds = "1") {
  Result r;
  for (int i = 0; i < tries; ++i) {
    r = supervisor(domain, {"watch", "--duration", seconds, "--match-timeout", "3"});
    if (number(r.out, "state_samples", "estimate_fresh") > 0) break;
  }
  return r;
}

TEST(DdsBridge, EndToEnd) {
  const int domain = 170;
  testing::TempDir dir;
  // Lockstep (the default): the control chain cannot fall behind the simulator on a loaded
  // machine; the bridge publishes on its own (wall) clock either way.
  testing::ChildProcess launch({testing::binary("lcdr-launch"), kSourceDir + "/deploy/sim.yaml", "--lcm-url",
                                testing::privateLcmUrl(70), "--set", "DDS_DOMAIN=" + std::to_string(domain)},
                               dir.path() + "/launch.log");
  Result r = watchUntilFresh(domain);
  ASSERT_GT(number(r.out, "state_samples", "estimate_fresh"), 0) << r.out << launch.log();

  // Steady state: fresh samples at the configured rate (dds.state_rate_hz = 50), the position
  // on rt/lcdr/position under the ROS 2 type name. The rate is printed; checked are only what
  // the decimation guarantees (never above the configured rate, on the bridge's own clock) and
  // a sanity floor that a loaded machine still meets (no timing asserted).
  r = supervisor(domain, {"watch", "--duration", "3"});
  std::printf("%s", r.out.c_str());
  EXPECT_EQ(r.code, 0) << r.out;
  const double samples = number(r.out, "state_samples", "state_samples");
  EXPECT_GT(samples, 30) << r.out;
  EXPECT_GT(number(r.out, "state_samples", "estimate_fresh"), 0.5 * samples) << r.out;
  EXPECT_LE(number(r.out, "state_samples", "bridge_rate_hz"), 50.0 * 1.02) << r.out;
  EXPECT_GT(number(r.out, "state_samples", "bridge_rate_hz"), 50.0 * 0.5) << r.out;
  EXPECT_GT(number(r.out, "state_samples", "position_samples"), 0) << r.out;
  EXPECT_GT(number(r.out, "state_samples", "health_samples"), 0) << r.out;
  EXPECT_EQ(field(r.out, "writer_type", "rt/lcdr/position"), "geometry_msgs::msg::dds_::PointStamped_") << r.out;
  EXPECT_EQ(field(r.out, "writer_type", "lcdr/state"), "lcdr_msgs::msg::dds_::State_") << r.out;
  for (const char* p : {"sim", "estimator", "controller", "planner", "dds-bridge"}) {
    EXPECT_NE(r.out.find(std::string("process name=") + p + " "), std::string::npos) << p << "\n" << r.out;
  }

  // MOVE_TO -> ACCEPTED (the planner's answer) -> the state shows the robot there.
  r = supervisor(domain, {"move-to", "--target", "-0.05,0.02,-0.45", "--id", "7001", "--wait-at", "0.002", "--timeout", "30"});
  std::printf("%s", r.out.c_str());
  ASSERT_EQ(r.code, 0) << r.out << launch.log();
  EXPECT_EQ(field(r.out, "ack", "result"), "ACCEPTED") << r.out;
  EXPECT_NE(r.out.find("arrived position="), std::string::npos) << r.out;
  r = supervisor(domain, {"watch", "--duration", "1"});
  const std::vector<double> at = position(r.out);
  ASSERT_EQ(at.size(), 3u) << r.out;

  // Invalid commands: each REJECTED by the bridge with a reason; nothing reaches the planner.
  const std::vector<std::pair<std::vector<std::string>, std::string>> invalid = {
      {{"move-to", "--raw", "--target", "nan,0,-0.4", "--id", "7002"}, "finite"},
      {{"move-to", "--target", "0,0,-0.05", "--id", "7003"}, "outside the workspace box"},
      {{"move-to", "--target", "0,0,-0.4", "--kind", "9", "--id", "7004"}, "unknown kind 9"},
      {{"move-to", "--target", "0,0,-0.4", "--id", "0"}, "request_id missing"},
      {{"circle", "--radius", "0.1", "--duration-s", "0.2", "--id", "7005"}, "circle speed"},
      {{"mode", "TRACK", "--kind", "7", "--id", "7006"}, "unknown mode 7"},
  };
  for (const auto& [args, reason] : invalid) {
    r = supervisor(domain, args);
    std::printf("%s", r.out.c_str());
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_EQ(field(r.out, "ack", "result"), "REJECTED") << r.out;
    EXPECT_NE(r.out.find(reason), std::string::npos) << reason << "\n" << r.out;
  }
  r = supervisor(domain, {"watch", "--duration", "1"});
  const std::vector<double> after = position(r.out);
  ASSERT_EQ(after.size(), 3u) << r.out;
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(after[a], at[a], 0.5e-3) << "the robot moved\n" << r.out;
  EXPECT_EQ(field(r.out, "last_state", "planner_request"), "7001") << "a rejected mission reached the planner\n" << r.out;

  // A mode request, acked from CONTROLLER_STATUS.
  r = supervisor(domain, {"mode", "HOLD", "--id", "7007"});
  std::printf("%s", r.out.c_str());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("controller in HOLD"), std::string::npos) << r.out;
  r = supervisor(domain, {"watch", "--duration", "1"});
  EXPECT_EQ(field(r.out, "last_state", "mode"), "HOLD") << r.out;
  EXPECT_TRUE(launch.running()) << launch.log();
}

TEST(DdsBridge, LcmRestart) {
  const int domain = 171;
  const std::string url = testing::privateLcmUrl(71);
  testing::TempDir dir;
  testing::ChildProcess sim({testing::binary("lcdr-sim"), "--mode", "realtime", "--config", kConfig, "--lcm-url", url},
                            dir.path() + "/sim.log");
  testing::ChildProcess bridge({testing::binary("lcdr-dds-bridge"), "--config", kConfig, "--lcm-url", url, "--domain",
                                std::to_string(domain)},
                               dir.path() + "/bridge.log");
  auto estimator = std::make_unique<testing::ChildProcess>(
      std::vector<std::string>{testing::binary("lcdr-estimator"), "--config", kConfig, "--lcm-url", url, "--cable-model",
                               "ideal"},
      dir.path() + "/estimator.log");
  Result r = watchUntilFresh(domain);
  ASSERT_GT(number(r.out, "state_samples", "estimate_fresh"), 0) << r.out << bridge.log();
  ASSERT_EQ(position(r.out).size(), 3u);
  EXPECT_TRUE(std::isfinite(position(r.out)[2])) << r.out;

  // The estimator stops: the bridge keeps publishing, says the estimate is not fresh, and has no
  // position (NaN on lcdr/state, nothing on rt/lcdr/position) rather than the last one.
  estimator->stop();
  estimator.reset();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  r = supervisor(domain, {"watch", "--duration", "1.5"});
  std::printf("%s", r.out.c_str());
  EXPECT_GT(number(r.out, "state_samples", "state_samples"), 10) << r.out;
  EXPECT_EQ(number(r.out, "state_samples", "estimate_fresh"), 0) << r.out;
  EXPECT_EQ(number(r.out, "state_samples", "position_samples"), 0) << r.out;
  EXPECT_EQ(field(r.out, "last_state", "estimate_fresh"), "0") << r.out;
  EXPECT_EQ(field(r.out, "last_state", "position"), "nan,nan,nan") << r.out;
  // lcdr/health: the estimator said STOPPING (4) or is SILENT (5).
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("process name=estimator pid=[0-9]+ state=([0-9])"))) << r.out;
  EXPECT_TRUE(m[1] == "4" || m[1] == "5") << r.out;

  // A new estimator (its seq starts at 0 again): fresh state again, from the same bridge.
  estimator = std::make_unique<testing::ChildProcess>(
      std::vector<std::string>{testing::binary("lcdr-estimator"), "--config", kConfig, "--lcm-url", url, "--cable-model",
                               "ideal"},
      dir.path() + "/estimator2.log");
  r = watchUntilFresh(domain);
  std::printf("%s", r.out.c_str());
  EXPECT_GT(number(r.out, "state_samples", "estimate_fresh"), 0) << r.out;
  EXPECT_GT(number(r.out, "state_samples", "position_samples"), 0) << r.out;
  EXPECT_TRUE(bridge.running()) << bridge.log();
}

// The dds-bridge's latest HEARTBEAT counters on `url`, after listening `ms`.
std::map<std::string, std::int64_t> bridgeCounters(lcmio::Node& node, std::map<std::string, std::int64_t>& latest, int ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (std::chrono::steady_clock::now() < end) node.handle(20);
  return latest;
}

TEST(DdsBridge, Security) {
  std::string which;
  if (testing::runCommand({"/bin/sh", "-c", "command -v openssl"}, &which) != 0) {
    GTEST_SKIP() << "no openssl command-line tool: cannot generate the test certificates";
  }
  const int domain = 172;
  const std::string url = testing::privateLcmUrl(72);
  testing::TempDir dir;
  const std::string script = kSourceDir + "/services/dds_bridge/security/make_test_profile";
  const std::string good = dir.path() + "/profile", other = dir.path() + "/other";
  std::string out;
  ASSERT_EQ(testing::runCommand({script, good, std::to_string(domain)}, &out), 0) << out;
  ASSERT_EQ(testing::runCommand({script, other, std::to_string(domain)}, &out), 0) << out;   // another CA

  // The bridge's config: config/lcdr.yaml with its dds: section plus the profile's security block.
  std::string text;
  {
    std::ifstream in(kConfig);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    std::ifstream block(good + "/bridge.yaml");
    const std::string security((std::istreambuf_iterator<char>(block)), std::istreambuf_iterator<char>());
    std::ofstream(dir.path() + "/secure.yaml") << text << security;
  }
  lcmio::Node node("test", url);
  std::map<std::string, std::int64_t> latest;
  node.subscribe<heartbeat_t>(channels::HEARTBEAT, [&](const heartbeat_t& hb) {
    if (hb.name != "dds-bridge") return;
    for (int i = 0; i < hb.num_counters; ++i) latest[hb.counter_names[i]] = hb.counter_values[i];
  });
  testing::ChildProcess bridge({testing::binary("lcdr-dds-bridge"), "--config", dir.path() + "/secure.yaml", "--lcm-url",
                                url, "--domain", std::to_string(domain)},
                               dir.path() + "/bridge.log");
  auto credentials = [](const std::string& p, const std::string& who) {
    return std::vector<std::string>{"--ca", p + "/ca.pem", "--cert", p + "/" + who + "_cert.pem", "--key",
                                    p + "/" + who + "_key.pem", "--governance", p + "/governance.p7s",
                                    "--permissions", p + "/" + who + "_permissions.p7s"};
  };
  const auto authorised = credentials(good, "supervisor");
  const auto foreign = credentials(other, "supervisor");   // valid, but signed by a CA the bridge does not trust

  Result r = supervisor(domain, {"watch", "--duration", "3"}, authorised);
  std::printf("authorised: %s", r.out.c_str());
  ASSERT_GT(number(r.out, "state_samples", "state_samples"), 0) << r.out << bridge.log();
  EXPECT_NE(bridge.log().find("DDS-Security on"), std::string::npos) << bridge.log();

  for (const auto& creds : {std::vector<std::string>{}, foreign}) {
    const std::string who = creds.empty() ? "unauthenticated" : "foreign CA";
    r = supervisor(domain, {"watch", "--duration", "3", "--match-timeout", "0"}, creds);
    std::printf("%s: %s", who.c_str(), r.out.c_str());
    EXPECT_EQ(number(r.out, "state_samples", "state_samples"), 0) << who << "\n" << r.out;
    EXPECT_EQ(number(r.out, "state_samples", "health_samples"), 0) << who << "\n" << r.out;
    r = supervisor(domain, {"move-to", "--target", "0,0,-0.05", "--id", "9001", "--timeout", "4"}, creds);
    std::printf("%s: %s", who.c_str(), r.out.c_str());
    EXPECT_EQ(r.code, 3) << who << "\n" << r.out;
    EXPECT_EQ(field(r.out, "ack", "result"), "") << who << "\n" << r.out;
  }
  auto counters = bridgeCounters(node, latest, 500);
  EXPECT_EQ(counters["rx_dds_mission"], 0) << "a command of an unauthenticated participant reached the bridge";
  std::printf("bridge: failed_authentications=%lld\n", static_cast<long long>(counters["failed_authentications"]));
  EXPECT_GT(counters["failed_authentications"], 0) << "the foreign-CA participant was not refused by authentication";

  // The authorised supervisor's command arrives and is answered (REJECTED: outside the box).
  r = supervisor(domain, {"move-to", "--target", "0,0,-0.05", "--id", "9002", "--timeout", "10"}, authorised);
  std::printf("authorised: %s", r.out.c_str());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("outside the workspace box"), std::string::npos) << r.out;
  counters = bridgeCounters(node, latest, 500);
  EXPECT_EQ(counters["rx_dds_mission"], 1);
  EXPECT_TRUE(bridge.running()) << bridge.log();
}

}  // namespace
}  // namespace lcdr
