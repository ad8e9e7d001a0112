// BridgeCore on a real LCM bus in memory (memq://) with a clock the test advances: staleness,
// decimation, command forwarding and acks, rate limit, and that nothing but MISSION_REQUEST,
// CONTROL_MODE and HEARTBEAT is ever published.
#include "lcdr/dds_bridge/bridge_core.h"

#include <cmath>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/channels.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/testing/messages.h"

namespace lcdr::dds_bridge {
namespace {

// What the bridge hands to DDS, recorded.
struct Recorder : OutputSink {
  std::vector<StateSample> states;
  std::vector<Eigen::Vector3d> positions;
  std::vector<HealthSample> healths;
  std::vector<AckSample> acks;
  void publishState(const StateSample& s) override { states.push_back(s); }
  void publishPosition(const Eigen::Vector3d& p, std::int64_t) override { positions.push_back(p); }
  void publishHealth(const HealthSample& h) override { healths.push_back(h); }
  void publishAck(const AckSample& a) override { acks.push_back(a); }
};

class BridgeCoreTest : public ::testing::Test {
 protected:
  BridgeCoreTest()
      : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)),
        node_("dds_bridge", "memq://"),
        core_(config_, node_, sink_, [this] { return now_; }) {
    node_.subscribe<mission_request_t>(channels::MISSION_REQUEST, [this](const mission_request_t& m) { missions_.push_back(m); });
    node_.subscribe<control_mode_t>(channels::CONTROL_MODE, [this](const control_mode_t& m) { modes_.push_back(m); });
    node_.lcm().subscribe(".*", &BridgeCoreTest::onAny, this);
  }

  void onAny(const lcm::ReceiveBuffer*, const std::string& channel) { channels_.insert(channel); }

  void pump() {
    while (node_.handle(0) > 0) {
    }
  }

  void publishPose(double x, double y, double z) {
    pose_estimate_t m{};
    m.position_m[0] = x;
    m.position_m[1] = y;
    m.position_m[2] = z;
    m.num_winches = 6;
    m.residual_m.assign(6, 0.0);
    m.health = pose_estimate_t::HEALTH_OK;
    m.excluded_winch = -1;
    node_.lcm().publish(channels::POSE_ESTIMATE, &m);
    pump();
  }

  void publishStatus(std::int8_t mode, const std::string& reason = "") {
    controller_status_t m{};
    m.mode = mode;
    m.mode_reason = reason;
    m.desired_position_m[2] = m.estimated_position_m[2] = -0.4;
    m.min_tension_n = 20.0;
    m.max_tension_n = 40.0;
    node_.lcm().publish(channels::CONTROLLER_STATUS, &m);
    pump();
  }

  void publishPlanner(std::int64_t id, std::int8_t status, const std::string& reason = "") {
    planner_status_t m{};
    m.request_id = id;
    m.status = status;
    m.reason = reason;
    node_.lcm().publish(channels::PLANNER_STATUS, &m);
    pump();
  }

  MissionCommand moveTo(std::int64_t id, const Eigen::Vector3d& target) {
    MissionCommand c;
    c.kind = 1;
    c.request.kind = planning::MissionKind::kMoveTo;
    c.request.request_id = id;
    c.request.target_O = target;
    return c;
  }

  void advance(std::int64_t us) {
    now_ += us;
    core_.tick();
    pump();
  }

  std::int64_t now_ = 1000000;
  config::LcdrConfig config_;
  lcmio::Node node_;
  Recorder sink_;
  BridgeCore core_;
  std::vector<mission_request_t> missions_;
  std::vector<control_mode_t> modes_;
  std::set<std::string> channels_;
};

TEST_F(BridgeCoreTest, StateIsFreshOnlyWhileInputsArriveAndNeverRepeatsOldValues) {
  StateSample s = core_.currentState();
  EXPECT_FALSE(s.estimate_fresh);
  EXPECT_FALSE(s.controller_fresh);
  EXPECT_TRUE(std::isnan(s.estimated_position.x()));
  EXPECT_EQ(s.mode, kUnknown);

  publishPose(0.01, 0.02, -0.4);
  publishStatus(controller_status_t::MODE_HOLD, "start");
  s = core_.currentState();
  EXPECT_TRUE(s.estimate_fresh);
  EXPECT_TRUE(s.controller_fresh);
  EXPECT_DOUBLE_EQ(s.estimated_position.y(), 0.02);
  EXPECT_EQ(s.mode, controller_status_t::MODE_HOLD);
  EXPECT_DOUBLE_EQ(s.max_tension, 40.0);

  // The publishers go quiet: after stale_ms the state says so, with NaN instead of old values,
  // and rt/lcdr/position is not published.
  advance(static_cast<std::int64_t>(config_.dds.stale_ms * 1e3) + 1000);
  s = core_.currentState();
  EXPECT_FALSE(s.estimate_fresh);
  EXPECT_FALSE(s.controller_fresh);
  EXPECT_TRUE(std::isnan(s.estimated_position.x()));
  EXPECT_TRUE(std::isnan(s.max_tension));
  const std::size_t positions = sink_.positions.size();
  for (int i = 0; i < 100; ++i) advance(1000);
  EXPECT_EQ(sink_.positions.size(), positions);
  EXPECT_FALSE(sink_.states.back().estimate_fresh);
  EXPECT_EQ(node_.state(), heartbeat_t::STATE_DEGRADED);

  // A restarted publisher (seq from 0 again) is heard again.
  publishPose(0.03, 0.0, -0.45);
  publishStatus(controller_status_t::MODE_TRACK);
  advance(20000);
  EXPECT_TRUE(sink_.states.back().estimate_fresh);
  EXPECT_DOUBLE_EQ(sink_.states.back().estimated_position.x(), 0.03);
  EXPECT_GT(sink_.positions.size(), positions);
}

TEST_F(BridgeCoreTest, BadLcmInputsAreCountedAndNotUsed) {
  publishPose(NAN, 0.0, -0.4);
  controller_status_t m{};
  m.mode = controller_status_t::MODE_HOLD;
  m.max_tension_n = INFINITY;
  node_.lcm().publish(channels::CONTROLLER_STATUS, &m);
  m.max_tension_n = 40.0;
  m.mode = 9;
  node_.lcm().publish(channels::CONTROLLER_STATUS, &m);
  pump();
  EXPECT_EQ(node_.counters().value("rejected_msgs"), 3);
  const StateSample s = core_.currentState();
  EXPECT_FALSE(s.estimate_fresh);
  EXPECT_FALSE(s.controller_fresh);
}

TEST_F(BridgeCoreTest, DecimatesToTheConfiguredRate) {
  for (int i = 0; i < 2000; ++i) {   // 2 s of 1 kHz inputs
    now_ += 1000;
    publishPose(0, 0, -0.4);
    publishStatus(controller_status_t::MODE_HOLD);
    core_.tick();
  }
  EXPECT_NEAR(static_cast<double>(sink_.states.size()), 2.0 * config_.dds.state_rate_hz, 1.0);
  EXPECT_NEAR(static_cast<double>(sink_.healths.size()), 2.0 * config_.dds.health_rate_hz, 1.0);
  for (std::size_t i = 1; i < sink_.states.size(); ++i) EXPECT_EQ(sink_.states[i].seq, sink_.states[i - 1].seq + 1);
}

TEST_F(BridgeCoreTest, AValidMissionIsForwardedAndAckedWithThePlannersAnswer) {
  core_.onMission(moveTo(11, {0.05, 0.0, -0.45}));
  pump();
  ASSERT_EQ(missions_.size(), 1u);
  EXPECT_EQ(missions_[0].request_id, 11);
  EXPECT_EQ(missions_[0].kind, mission_request_t::KIND_MOVE_TO);
  EXPECT_DOUBLE_EQ(missions_[0].target_m[0], 0.05);
  EXPECT_TRUE(sink_.acks.empty()) << "no ack before the planner answers";
  publishPlanner(99, planner_status_t::STATUS_ACCEPTED);   // someone else's
  EXPECT_TRUE(sink_.acks.empty());
  publishPlanner(11, planner_status_t::STATUS_ACCEPTED, "MOVE_TO 0.5 s");
  ASSERT_EQ(sink_.acks.size(), 1u);
  EXPECT_EQ(sink_.acks[0].request_id, 11);
  EXPECT_EQ(sink_.acks[0].result, kAccepted);
  EXPECT_NE(sink_.acks[0].reason.find("MOVE_TO 0.5 s"), std::string::npos);

  core_.onMission(moveTo(12, {0.05, 0.0, -0.45}));
  publishPlanner(12, planner_status_t::STATUS_REJECTED, "tension infeasible at t = 0.2 s");
  ASSERT_EQ(sink_.acks.size(), 2u);
  EXPECT_EQ(sink_.acks[1].result, kRejected);
  EXPECT_NE(sink_.acks[1].reason.find("planner: tension infeasible"), std::string::npos);

  // The same id again: rejected by the bridge.
  core_.onMission(moveTo(12, {0.05, 0.0, -0.45}));
  pump();
  EXPECT_EQ(missions_.size(), 2u);
  EXPECT_NE(sink_.acks.back().reason.find("already used"), std::string::npos);
}

TEST_F(BridgeCoreTest, InvalidCommandsAreRejectedWithAReasonAndNothingIsForwarded) {
  MissionCommand unknown = moveTo(21, {0, 0, -0.4});
  unknown.kind = 17;
  const std::vector<MissionCommand> bad = {moveTo(20, {NAN, 0, -0.4}), unknown, moveTo(22, {0, 0, -0.05}),
                                           moveTo(0, {0, 0, -0.4})};
  for (const auto& c : bad) core_.onMission(c);
  core_.onMode({23, 7, "x"});
  core_.onMode({0, 1, "x"});
  pump();
  EXPECT_TRUE(missions_.empty());
  EXPECT_TRUE(modes_.empty());
  ASSERT_EQ(sink_.acks.size(), 6u);
  for (const auto& a : sink_.acks) {
    EXPECT_EQ(a.result, kRejected);
    EXPECT_FALSE(a.reason.empty());
  }
  EXPECT_NE(sink_.acks[0].reason.find("finite"), std::string::npos);
  EXPECT_NE(sink_.acks[1].reason.find("unknown kind 17"), std::string::npos);
  EXPECT_NE(sink_.acks[2].reason.find("outside the workspace box"), std::string::npos);
  EXPECT_NE(sink_.acks[3].reason.find("request_id missing"), std::string::npos);
  EXPECT_EQ(sink_.acks[3].request_id, 0);
  EXPECT_NE(sink_.acks[4].reason.find("unknown mode 7"), std::string::npos);
  EXPECT_EQ(node_.counters().value("rejected_commands"), 6);
}

TEST_F(BridgeCoreTest, NoAnswerFromThePlannerIsARejection) {
  core_.onMission(moveTo(31, {0, 0, -0.4}));
  advance(static_cast<std::int64_t>(config_.dds.ack_timeout_ms * 1e3) - 1000);
  EXPECT_TRUE(sink_.acks.empty());
  advance(2000);
  ASSERT_EQ(sink_.acks.size(), 1u);
  EXPECT_EQ(sink_.acks[0].result, kRejected);
  EXPECT_NE(sink_.acks[0].reason.find("no PLANNER_STATUS"), std::string::npos);
}

TEST_F(BridgeCoreTest, FloodsAreRateLimited) {
  for (int i = 0; i < 50; ++i) core_.onMission(moveTo(100 + i, {0, 0, -0.4}));
  pump();
  EXPECT_EQ(static_cast<int>(missions_.size()), config_.dds.command_burst);
  EXPECT_EQ(node_.counters().value("rate_limited_commands"), 50 - config_.dds.command_burst);
  EXPECT_NE(sink_.acks.back().reason.find("rate limit"), std::string::npos);
  // Tokens come back at max_commands_per_s.
  now_ += 1000000;
  core_.onMission(moveTo(200, {0, 0, -0.4}));
  pump();
  EXPECT_EQ(static_cast<int>(missions_.size()), config_.dds.command_burst + 1);
}

TEST_F(BridgeCoreTest, ModeIsAckedFromControllerStatus) {
  core_.onMode({41, controller_status_t::MODE_TRACK, "plant"});
  pump();
  ASSERT_EQ(modes_.size(), 1u);
  EXPECT_EQ(modes_[0].mode, control_mode_t::MODE_TRACK);
  EXPECT_NE(modes_[0].reason.find("plant"), std::string::npos);
  publishStatus(controller_status_t::MODE_TRACK, "CONTROL_MODE from dds-bridge");
  ASSERT_EQ(sink_.acks.size(), 1u);
  EXPECT_EQ(sink_.acks[0].result, kAccepted);

  // The controller refuses: it stays in HOLD; after kModeConfirm_us the request is REJECTED with its reason.
  core_.onMode({42, controller_status_t::MODE_TRACK, "plant"});
  publishStatus(controller_status_t::MODE_HOLD, "POSE_ESTIMATE stale");
  EXPECT_EQ(sink_.acks.size(), 1u);
  now_ += kModeConfirm_us + 1000;
  publishStatus(controller_status_t::MODE_HOLD, "POSE_ESTIMATE stale");
  ASSERT_EQ(sink_.acks.size(), 2u);
  EXPECT_EQ(sink_.acks[1].result, kRejected);
  EXPECT_NE(sink_.acks[1].reason.find("POSE_ESTIMATE stale"), std::string::npos);
}

TEST_F(BridgeCoreTest, HealthListsProcessesAndMarksSilentOnes) {
  heartbeat_t hb = testing::heartbeatOf("planner", 1234);
  node_.lcm().publish(channels::HEARTBEAT, &hb);
  pump();
  HealthSample h = core_.currentHealth();
  ASSERT_EQ(h.processes.size(), 1u);
  EXPECT_EQ(h.processes[0].name, "planner");
  EXPECT_EQ(h.processes[0].pid, 1234);
  EXPECT_EQ(h.processes[0].heartbeat_state, heartbeat_t::STATE_RUNNING);
  now_ += static_cast<std::int64_t>(config_.dds.heartbeat_timeout_ms * 1e3) + 1000;
  h = core_.currentHealth();
  EXPECT_EQ(h.processes[0].heartbeat_state, kSilent);
  // A bad HEARTBEAT is counted, not listed.
  hb.name = "";
  node_.lcm().publish(channels::HEARTBEAT, &hb);
  pump();
  EXPECT_EQ(core_.currentHealth().processes.size(), 1u);
  EXPECT_EQ(node_.counters().value("rejected_msgs"), 1);
}

TEST_F(BridgeCoreTest, PublishesOnlyMissionRequestControlModeAndHeartbeat) {
  core_.onMission(moveTo(51, {0, 0, -0.4}));
  core_.onMode({52, controller_status_t::MODE_HOLD, ""});
  MissionCommand stop;
  stop.kind = 4;
  stop.request.kind = planning::MissionKind::kStop;
  stop.request.request_id = 53;
  now_ += 1000000;
  core_.onMission(stop);
  node_.publishHeartbeat();
  for (int i = 0; i < 3000; ++i) advance(1000);
  pump();
  // Everything seen on the bus came from the bridge (the test publishes nothing here).
  EXPECT_EQ(channels_, (std::set<std::string>{channels::MISSION_REQUEST, channels::CONTROL_MODE, channels::HEARTBEAT}));
}

}  // namespace
}  // namespace lcdr::dds_bridge
