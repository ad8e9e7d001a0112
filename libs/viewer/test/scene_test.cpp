// The viewer's message -> scene-state logic, without a browser or a network: geometry, cables
// and slack, the path through the receivers' converter, latency on the receive clock, events,
// validation, and the per-client frames (late client, dropped frames, reset).
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "lcdr/channels.h"
#include "lcdr/config/config.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/model/robot_model.h"
#include "lcdr/planning/messages.h"
#include "lcdr/testing/messages.h"
#include "lcdr/trajectory/circle.h"
#include "lcdr/viewer/scene.h"
#include "lcdr/viewer/viewer_app.h"

namespace lcdr::viewer {
namespace {

using nlohmann::json;

const config::LcdrConfig& cfg() {
  static const config::LcdrConfig c = config::loadConfig(LCDR_DEFAULT_CONFIG);
  return c;
}

pose_estimate_t pose(std::int64_t sensor_utime, double x, double y, double z) {
  pose_estimate_t m{};
  m.sensor_utime = sensor_utime;
  m.utime = sensor_utime;
  m.position_m[0] = x;
  m.position_m[1] = y;
  m.position_m[2] = z;
  m.health = pose_estimate_t::HEALTH_OK;
  m.excluded_winch = -1;
  m.num_winches = 6;
  m.residual_m.assign(6, 0.0);
  return m;
}

sim_truth_t truth(std::int64_t utime, const Eigen::Vector3d& p, const Eigen::Quaterniond& q, double tension) {
  sim_truth_t m{};
  m.utime = utime;
  for (int i = 0; i < 3; ++i) m.position_m[i] = p[i];
  m.orientation_wxyz[0] = q.w();
  m.orientation_wxyz[1] = q.x();
  m.orientation_wxyz[2] = q.y();
  m.orientation_wxyz[3] = q.z();
  m.num_cables = 9;
  m.tension_n.assign(9, tension);
  return m;
}

controller_status_t status(std::int64_t sensor_utime, std::int8_t mode, const std::string& reason, double ex = 0.001) {
  controller_status_t m{};
  m.sensor_utime = sensor_utime;
  m.mode = mode;
  m.mode_reason = reason;
  m.desired_position_m[2] = m.estimated_position_m[2] = -0.4;   // inside the workspace box
  m.estimated_position_m[0] = -ex;
  m.tracking_error_m[0] = ex;
  return m;
}

heartbeat_t heartbeat(const std::string& name, std::int8_t state) { return testing::heartbeatOf(name, 42, state); }

TEST(Scene, FullFrameCarriesTheConfiguredGeometry) {
  SceneState s(cfg());
  Cursor c;
  const json f = json::parse(s.frameJson(c, 0));
  ASSERT_TRUE(f["full"].get<bool>());
  const json& g = f["geometry"];
  ASSERT_EQ(g["cables"].size(), cfg().robot.cables.size());
  for (std::size_t i = 0; i < cfg().robot.cables.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(g["cables"][i]["p_OA"][a].get<double>(), cfg().robot.cables[i].p_OA[a]);
      EXPECT_EQ(g["cables"][i]["p_MB"][a].get<double>(), cfg().robot.cables[i].p_MB[a]);
    }
  }
  EXPECT_EQ(g["t_min_n"].get<double>(), cfg().limits.t_min_n);
  EXPECT_EQ(g["t_max_n"].get<double>(), cfg().limits.t_max_n);
  // The next frame is a delta: no geometry again.
  EXPECT_FALSE(json::parse(s.frameJson(c, 0)).contains("geometry"));
}

TEST(Scene, CablesEndAtTheTruePoseAndSlackIsMarked) {
  SceneState s(cfg());
  const Eigen::Vector3d p(0.01, -0.02, -0.4);
  // 90 degrees about z: R (x, y, z) = (-y, x, z), written out rather than through Eigen.
  const Eigen::Quaterniond q(std::cos(M_PI / 4), 0, 0, std::sin(M_PI / 4));
  sim_truth_t t = truth(1000, p, q, cfg().limits.t_min_n);
  t.tension_n[3] = 0.0;   // slack
  ASSERT_EQ(s.onSimTruth(t, 5), "");
  const auto ends = s.cableEnds_O();
  for (std::size_t i = 0; i < ends.size(); ++i) {
    const Eigen::Vector3d& b = cfg().robot.cables[i].p_MB;
    EXPECT_NEAR(ends[i].x(), p.x() - b.y(), 1e-12);
    EXPECT_NEAR(ends[i].y(), p.y() + b.x(), 1e-12);
    EXPECT_NEAR(ends[i].z(), p.z() + b.z(), 1e-12);
  }
  const auto slack = s.slack();
  for (std::size_t i = 0; i < 9; ++i) EXPECT_EQ(slack[i], i == 3) << "cable " << i;
  Cursor c;
  const json f = json::parse(s.frameJson(c, 5));
  EXPECT_EQ(f["tension_source"], "SIM_TRUTH");
  EXPECT_TRUE(f["cables"][3]["slack"].get<bool>());
  EXPECT_DOUBLE_EQ(f["cables"][0]["level"].get<double>(), 0.0);   // t_min is the bottom of the colour scale
}

TEST(Scene, WithoutTruthTheCommandAndTheEstimateAreShown) {
  SceneState s(cfg());
  ASSERT_EQ(s.onPoseEstimate(pose(1000, 0.0, 0.0, -0.4), 1), "");
  cable_cmd_t cmd{};
  cmd.mode = cable_cmd_t::MODE_TRACK;
  cmd.num_cables = 9;
  cmd.cable_tension_n.assign(9, cfg().limits.t_max_n);
  ASSERT_EQ(s.onCableCmd(cmd, 2), "");
  Cursor c;
  const json f = json::parse(s.frameJson(c, 2));
  EXPECT_EQ(f["tension_source"], "CABLE_CMD");
  EXPECT_DOUBLE_EQ(f["cables"][0]["level"].get<double>(), 1.0);
  EXPECT_NEAR(f["cables"][0]["p_OB"][2].get<double>(), -0.4 + cfg().robot.cables[0].p_MB.z(), 1e-12);
  EXPECT_FALSE(f.contains("truth"));
}

TEST(Scene, ThePathIsThePlannersCircleSampled) {
  SceneState s(cfg());
  const trajectory::CircleTrajectory circle = trajectory::paperCircle();
  planning::ActiveTrajectory active;
  active.trajectory_id = 7;
  active.start_utime = 2000000;
  active.path = trajectory::PiecewisePolynomial::hermiteFit([&](double t) { return circle.evaluate(t); },
                                                            circle.duration_s(), 0.01);
  const trajectory_t msg = planning::toMessage(active, 0);
  ASSERT_EQ(s.onTrajectory(msg, 1), "");
  const auto& points = s.pathPoints();
  ASSERT_GT(points.size(), 100u);
  for (const Eigen::Vector3d& p : points) {
    EXPECT_NEAR((p - circle.centre_O()).norm(), circle.radius_m(), 1e-9);   // the Hermite fit is ~1e-15 m off
  }
  EXPECT_NEAR(points.front().x(), 0.0, 1e-12);   // the paper's circle starts and ends at (0, 0, -0.4)
  EXPECT_NEAR(points.back().x(), 0.0, 1e-9);
  Cursor c;
  const json f = json::parse(s.frameJson(c, 1));
  EXPECT_EQ(f["path"]["trajectory_id"], 7);
  EXPECT_DOUBLE_EQ(f["path"]["start_s"].get<double>(), 2.0);
  EXPECT_FALSE(json::parse(s.frameJson(c, 1)).contains("path"));   // sent once per trajectory

  trajectory_t bad = msg;
  bad.segments[3].coeffs[0][2] = NAN;
  EXPECT_NE(s.onTrajectory(bad, 1), "");
  bad = msg;
  bad.num_segments = 0;
  EXPECT_NE(s.onTrajectory(bad, 1), "");
  EXPECT_EQ(s.pathVersion(), 1);   // the rejected ones changed nothing
}

TEST(Scene, LatencyIsCableStateToCableCmdOnTheReceiveClock) {
  SceneState s(cfg());
  const model::RobotModel model(cfg().robot);
  cable_state_t st = testing::cableStateAt(model, 0, Eigen::Vector3d(0.0, 0.0, -0.4));
  cable_cmd_t cmd{};
  cmd.num_cables = 9;
  cmd.cable_tension_n.assign(9, 20.0);
  const std::int64_t delays[] = {300, 500, 400};
  for (int k = 0; k < 3; ++k) {
    st.utime = 1000 * (k + 1);
    ASSERT_EQ(s.onCableState(st, 1000000 + 1000 * k), "");
    cmd.sensor_utime = st.utime;
    ASSERT_EQ(s.onCableCmd(cmd, 1000000 + 1000 * k + delays[k]), "");
  }
  cmd.sensor_utime = 999999;   // answers no sample heard: not a latency
  ASSERT_EQ(s.onCableCmd(cmd, 2000000), "");
  const LatencyFigures l = s.latency();
  EXPECT_EQ(l.samples, 3u);
  EXPECT_DOUBLE_EQ(l.last_us, 400.0);
  EXPECT_DOUBLE_EQ(l.p50_us, 400.0);
  EXPECT_DOUBLE_EQ(l.max_us, 500.0);
}

TEST(Scene, HoldAndFaultsAreEventsOnTheSensorClock) {
  SceneState s(cfg());
  ASSERT_EQ(s.onControllerStatus(status(1000000, controller_status_t::MODE_TRACK, "tracking"), 1), "");
  EXPECT_TRUE(s.events().empty());
  ASSERT_EQ(s.onControllerStatus(status(2500000, controller_status_t::MODE_HOLD, "POSE_ESTIMATE stale"), 2), "");
  ASSERT_EQ(s.onHeartbeat(heartbeat("estimator", heartbeat_t::STATE_RUNNING), 3), "");
  ASSERT_EQ(s.onHeartbeat(heartbeat("estimator", heartbeat_t::STATE_FAULT), 4), "");
  ASSERT_EQ(s.onHeartbeat(heartbeat("estimator", heartbeat_t::STATE_FAULT), 5), "");   // no new event
  ASSERT_EQ(s.events().size(), 2u);
  EXPECT_EQ(s.events()[0].kind, "HOLD");
  EXPECT_DOUBLE_EQ(s.events()[0].t_s, 2.5);
  EXPECT_NE(s.events()[0].text.find("POSE_ESTIMATE stale"), std::string::npos);
  EXPECT_EQ(s.events()[1].kind, "FAULT");
  Cursor c;
  const json f = json::parse(s.frameJson(c, 5 + 2000000));   // 2 s later: the estimator is silent
  EXPECT_EQ(f["events"].size(), 2u);
  EXPECT_EQ(f["processes"][0]["state"], "SILENT");
  EXPECT_EQ(f["controller"]["mode"], "HOLD");
}

TEST(Scene, BadMessagesAreRejectedAndChangeNothing) {
  SceneState s(cfg());
  ASSERT_EQ(s.onPoseEstimate(pose(1000, 0.0, 0.0, -0.4), 1), "");
  pose_estimate_t p = pose(2000, NAN, 0.0, -0.4);
  EXPECT_NE(s.onPoseEstimate(p, 2), "");
  p = pose(2000, 0, 0, -0.4);
  p.num_winches = 5;
  EXPECT_NE(s.onPoseEstimate(p, 2), "");
  p = pose(2000, 0, 0, -0.4);
  p.health = 9;
  EXPECT_NE(s.onPoseEstimate(p, 2), "");
  sim_truth_t t = truth(2000, Eigen::Vector3d(0, 0, -0.4), Eigen::Quaterniond::Identity(), 10);
  t.orientation_wxyz[0] = 2.0;
  EXPECT_NE(s.onSimTruth(t, 2), "");
  t = truth(2000, Eigen::Vector3d(0, 0, -0.4), Eigen::Quaterniond::Identity(), 10);
  t.tension_n.pop_back();
  EXPECT_NE(s.onSimTruth(t, 2), "");
  EXPECT_NE(s.onControllerStatus(status(2000, 7, "x"), 2), "");
  EXPECT_NE(s.onHeartbeat(heartbeat("", heartbeat_t::STATE_RUNNING), 2), "");
  EXPECT_NE(s.onHeartbeat(heartbeat("a b<script>", heartbeat_t::STATE_RUNNING), 2), "");
  EXPECT_NE(s.onHeartbeat(heartbeat("x", 9), 2), "");
  cable_cmd_t cmd{};
  cmd.num_cables = 9;
  cmd.cable_tension_n.assign(9, INFINITY);
  EXPECT_NE(s.onCableCmd(cmd, 2), "");
  Cursor c;
  const json f = json::parse(s.frameJson(c, 2));
  EXPECT_DOUBLE_EQ(f["estimate"]["p_OM"][0].get<double>(), 0.0);
  EXPECT_EQ(f["estimate"]["sensor_utime"], 1000);
  EXPECT_FALSE(f.contains("truth"));
  EXPECT_TRUE(f["processes"].empty());
}

TEST(Scene, ALateClientGetsTheWholeSceneAndAnEarlyOneEveryDroppedSample) {
  SceneOptions o;
  o.history_rate_hz = 100.0;
  SceneState s(cfg(), o);
  Cursor early;
  std::size_t early_rows = 0;
  early_rows += json::parse(s.frameJson(early, 0))["history"].size();
  for (int k = 0; k < 1000; ++k) {   // 1 s at 1 kHz: 100 history samples
    ASSERT_EQ(s.onPoseEstimate(pose(1000 * k, 1e-4 * k, 0, -0.4), k), "");
    if (k == 500) {
      ASSERT_EQ(s.onControllerStatus(status(1000 * k, controller_status_t::MODE_HOLD, "operator"), k), "");
    }
    // The early client takes a frame only every 137 ms (the server dropped the others).
    if (k % 137 == 0) early_rows += json::parse(s.frameJson(early, k))["history"].size();
  }
  early_rows += json::parse(s.frameJson(early, 1000))["history"].size();
  EXPECT_EQ(early_rows, 100u);
  EXPECT_EQ(s.history().size(), 100u);
  Cursor late;
  const json f = json::parse(s.frameJson(late, 1000));
  EXPECT_TRUE(f["full"].get<bool>());
  EXPECT_EQ(f["history"].size(), 100u);
  EXPECT_EQ(f["events"].size(), 1u);
  EXPECT_NEAR(f["history"][99][1].get<double>(), 1e-4 * 990, 1e-12);
  // After a reset (a log seek) every client starts over with a full frame.
  s.reset();
  EXPECT_TRUE(json::parse(s.frameJson(early, 1000))["full"].get<bool>());
  EXPECT_TRUE(json::parse(s.frameJson(late, 1000))["history"].empty());
}

TEST(Scene, HistoryIsBoundedByItsWindow) {
  SceneOptions o;
  o.history_rate_hz = 50.0;
  o.history_window_s = 2.0;
  SceneState s(cfg(), o);
  for (int k = 0; k < 10000; ++k) ASSERT_EQ(s.onPoseEstimate(pose(1000 * k, 0, 0, -0.4), k), "");
  EXPECT_LE(s.history().size(), 101u);
  EXPECT_GE(s.history().size(), 99u);
  EXPECT_EQ(s.historyBase() + s.history().size(), 500u);
}

TEST(ClientMessages, OnlyKnownCommandsWithValidArguments) {
  ClientMessage m;
  EXPECT_EQ(parseClientMessage(R"({"cmd":"hold"})", m), "");
  EXPECT_EQ(m.kind, ClientMessage::Kind::kHold);
  EXPECT_EQ(parseClientMessage(R"({"cmd":"seek","t_s":2.5})", m), "");
  EXPECT_EQ(m.value, 2.5);
  EXPECT_EQ(parseClientMessage(R"({"cmd":"speed","value":4})", m), "");
  for (const char* bad : {"", "{", "[1,2]", "42", R"({"cmd":1})", R"({"cmd":"fly"})", R"({"cmd":"hold","x":1})",
                          R"({"cmd":"speed"})", R"({"cmd":"speed","value":"fast"})", R"({"cmd":"speed","value":1000})",
                          R"({"cmd":"speed","value":0})", R"({"cmd":"seek","t_s":-1})", R"({"cmd":"hold","value":1})",
                          "\xff\xfe"}) {
    EXPECT_NE(parseClientMessage(bad, m), "") << bad;
  }
}

TEST(Commands, HoldAndStopGoThroughTheBridgeChecksOnlyWhenEnabled) {
  lcmio::Node node("viewer", "memq://");
  int modes = 0, stops = 0;
  node.subscribe<control_mode_t>(channels::CONTROL_MODE, [&](const control_mode_t& m) {
    EXPECT_EQ(m.mode, control_mode_t::MODE_HOLD);
    ++modes;
  });
  node.subscribe<mission_request_t>(channels::MISSION_REQUEST, [&](const mission_request_t& m) {
    EXPECT_EQ(m.kind, mission_request_t::KIND_STOP);
    EXPECT_GT(m.request_id, 0);
    ++stops;
  });
  Commands off(cfg(), node, false);
  EXPECT_EQ(json::parse(off.hold())["result"], "REJECTED");
  EXPECT_EQ(json::parse(off.stop())["result"], "REJECTED");
  while (node.handle(0) > 0) {
  }
  EXPECT_EQ(modes + stops, 0);
  Commands on(cfg(), node, true);
  EXPECT_EQ(json::parse(on.hold())["result"], "FORWARDED");
  EXPECT_EQ(json::parse(on.stop())["result"], "FORWARDED");
  while (node.handle(0) > 0) {
  }
  EXPECT_EQ(modes, 1);
  EXPECT_EQ(stops, 1);
  // The bridge's rate limit: a burst beyond dds.command_burst is refused.
  int rejected = 0;
  for (int k = 0; k < cfg().dds.command_burst + 5; ++k) rejected += json::parse(on.hold())["result"] == "REJECTED";
  EXPECT_GE(rejected, 5);
}

}  // namespace
}  // namespace lcdr::viewer
