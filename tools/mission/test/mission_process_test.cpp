// Runs build/bin/lcdr-mission against a running build/bin/lcdr-planner on a private LCM port
// (slots 25..29 of the planner's 20..29, tests/CMakeLists.txt), with the test playing the
// estimator: exit codes and what it prints.
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/testing/process.h"
#include "pose_feeder.h"

namespace lcdr {
namespace {

using testing::ChildProcess;
using testing::TempDir;

enum Slot { kWithPlanner = 25, kNobody = 26 };

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

struct Result {
  int code = -1;
  std::string out;
};

Result mission(const std::string& url, std::vector<std::string> args) {
  args.insert(args.begin(), testing::binary("lcdr-mission"));
  args.push_back("--lcm-url");
  args.push_back(url);
  Result r;
  r.code = testing::runCommand(args, &r.out, std::chrono::seconds(30));
  return r;
}

class MissionProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    url_ = testing::privateLcmUrl(kWithPlanner);
    planner_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{testing::binary("lcdr-planner"), "--lcm-url", url_}, dir_.path() + "/planner.log");
    // Wait until it heart-beats, then start the sensor clock (20x wall time).
    lcmio::Node node("test", url_);
    bool up = false;
    node.subscribe<heartbeat_t>(channels::HEARTBEAT, [&](const heartbeat_t& hb) { up = up || hb.name == "planner"; });
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!up && std::chrono::steady_clock::now() < end) node.handle(10);
    ASSERT_TRUE(up) << planner_->log();
    feeder_ = std::make_unique<planning::test::PoseFeeder>(url_, 20.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }

  TempDir dir_;
  std::string url_;
  std::unique_ptr<ChildProcess> planner_;
  std::unique_ptr<planning::test::PoseFeeder> feeder_;
};

TEST_F(MissionProcessTest, ExitCodesFollowTheAnswers) {
  // Bad arguments: 2, nothing sent.
  Result bad = mission(url_, {"move-to", "--target", "1,2"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(bad.out, "");

  // Rejected: 1, with the planner's reason.
  Result outside = mission(url_, {"move-to", "--target", "0.5,0,-0.4", "--request-id", "11"});
  EXPECT_EQ(outside.code, 1) << outside.out << planner_->log();
  EXPECT_TRUE(contains(outside.out, "REJECTED request 11: target (0.5, 0, -0.4) m is outside the workspace box"))
      << outside.out;

  // Accepted and completed: the paper's circle (0.25 s of wall time at 20x).
  Result circle = mission(url_, {"circle", "--wait-complete", "--request-id", "12"});
  EXPECT_EQ(circle.code, 0) << circle.out << planner_->log();
  EXPECT_TRUE(contains(circle.out, "ACCEPTED request 12: trajectory ")) << circle.out;
  EXPECT_TRUE(contains(circle.out, "COMPLETED request 12")) << circle.out;

  // Accepted without waiting; a second motion while it runs is refused (busy), STOP is accepted.
  Result move = mission(url_, {"move-to", "--target=-0.2,0.1,-0.6", "--max-speed", "0.05"});
  EXPECT_EQ(move.code, 0) << move.out;
  EXPECT_TRUE(contains(move.out, "ACCEPTED")) << move.out;
  Result busy = mission(url_, {"waypoints", "--points", "0,0,-0.5;0,0.1,-0.5"});
  EXPECT_EQ(busy.code, 1) << busy.out;
  EXPECT_TRUE(contains(busy.out, "busy: send STOP first")) << busy.out;
  Result stop = mission(url_, {"stop", "--wait-complete"});
  EXPECT_EQ(stop.code, 0) << stop.out;
  EXPECT_TRUE(contains(stop.out, "COMPLETED")) << stop.out;

  // Nothing running: STOP is accepted and complete at once.
  Result idle_stop = mission(url_, {"stop", "--wait-complete"});
  EXPECT_EQ(idle_stop.code, 0) << idle_stop.out;
  EXPECT_TRUE(contains(idle_stop.out, "nothing to stop")) << idle_stop.out;
  EXPECT_TRUE(planner_->running());
}

TEST(MissionProcess, NoPlannerMeansATimeoutWithCodeTwo) {
  const auto t0 = std::chrono::steady_clock::now();
  Result r = mission(testing::privateLcmUrl(kNobody), {"stop", "--timeout", "0.3"});
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out, "");   // the message goes to stderr
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
}

}  // namespace
}  // namespace lcdr
