// Recording and replay with LCM's own tools: lcdr-launch --record (lcm-logger) records a
// short simulator run; lcm-logplayer replays the log onto another bus, where a
// subscriber sees the recorded channels. LCM slots 50 and 51.
#include <chrono>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/testing/process.h"

namespace lcdr {
namespace {

const std::string kConfig = LCDR_DEFAULT_CONFIG;

std::map<std::string, int> countEvents(const std::string& path) {
  std::map<std::string, int> events;
  lcm::LogFile log(path, "r");
  if (!log.good()) return events;
  for (const lcm::LogEvent* e = log.readNextEvent(); e != nullptr; e = log.readNextEvent()) ++events[e->channel];
  return events;
}

TEST(RecordReplay, LaunchRecordsAndLogplayerReplays) {
  testing::TempDir dir;
  const std::string manifest = dir.path() + "/sim_only.yaml";
  {
    std::ofstream(manifest) << "lcm_url: \"" << testing::privateLcmUrl(50) << "\"\n"
                            << "processes:\n"
                            << "  - name: sim\n"
                            << "    command: [lcdr-sim, --mode, realtime, --duration, \"0.5\", --config, \"${LCDR_CONFIG}\"]\n";
  }
  const std::string log = dir.path() + "/run.lcmlog";
  std::string out;
  ASSERT_EQ(testing::runCommand({testing::binary("lcdr-launch"), manifest, "--record", log, "--dry-run"}, &out), 0)
      << out;
  EXPECT_NE(out.find("recorder (not required): "), std::string::npos) << out;
  EXPECT_NE(out.find("--lcm-url=" + testing::privateLcmUrl(50)), std::string::npos) << out;

  // The simulator runs 0.5 s in real time and exits 0: the deployment ends by itself.
  testing::ChildProcess launch({testing::binary("lcdr-launch"), manifest, "--record", log}, dir.path() + "/launch.log");
  int code = -1;
  ASSERT_TRUE(launch.wait(std::chrono::seconds(20), &code)) << launch.log();
  EXPECT_EQ(code, 0) << launch.log();
  const auto events = countEvents(log);
  EXPECT_GT(events.count("CABLE_STATE") ? events.at("CABLE_STATE") : 0, 250) << launch.log();
  EXPECT_GT(events.count("SIM_TRUTH") ? events.at("SIM_TRUTH") : 0, 250);
  EXPECT_GT(events.count("HEARTBEAT") ? events.at("HEARTBEAT") : 0, 0);

  // Replay onto another bus; a subscriber sees the recorded messages, decodable.
  const std::string replay_url = testing::privateLcmUrl(51);
  lcmio::Node node("test", replay_url);
  int states = 0, truths = 0;
  node.subscribe<cable_state_t>(channels::CABLE_STATE, [&](const cable_state_t& m) {
    states += m.num_winches == 6 ? 1 : 0;
  });
  node.subscribe<sim_truth_t>(channels::SIM_TRUTH, [&](const sim_truth_t&) { ++truths; });
  testing::ChildProcess player({LCDR_LCM_LOGPLAYER, "--lcm-url=" + replay_url, "--speed=4", log},
                               dir.path() + "/player.log");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < deadline && (player.running() || node.handle(0) > 0)) node.handle(10);
  while (node.handle(20) > 0) {
  }
  EXPECT_GT(states, 100) << player.log();
  EXPECT_GT(truths, 100);
  EXPECT_EQ(node.counters().value("decode_errors"), 0);
}

}  // namespace
}  // namespace lcdr
