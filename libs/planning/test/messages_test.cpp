// Tests of the message conversions and their validation.
#include "lcdr/planning/messages.h"

// lcm-gen's decode(), inlined into a test body by -O2, trips a false -Wmaybe-uninitialized on
// its hash check (the hash is always written unless the buffer is short, and then it returns).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/testing/messages.h"
#include "test_helpers.h"

namespace lcdr::planning {
namespace {

using test::contains;

mission_request_t waypointsMessage(std::int64_t id, const std::vector<std::vector<double>>& rows) {
  mission_request_t m{};
  m.request_id = id;
  m.kind = mission_request_t::KIND_WAYPOINTS;
  m.num_waypoints = static_cast<std::int16_t>(rows.size());
  m.waypoints_m = rows;
  return m;
}

pose_estimate_t pose(std::int64_t sensor_utime) {
  return testing::poseEstimateAt(sensor_utime, Eigen::Vector3d(0.0, 0.0, -0.4));
}

TEST(MissionMessages, RoundTripForEveryKind) {
  std::vector<MissionRequest> requests(4);
  requests[0] = test::moveTo(5, Eigen::Vector3d(0.1, -0.1, -0.5), 0.3);
  requests[1] = test::circle(6, Eigen::Vector3d(-0.1, 0, -0.4), 0.1, 5.0);
  requests[2].request_id = 7;
  requests[2].kind = MissionKind::kWaypoints;
  requests[2].waypoints_O = {{0, 0, -0.5}, {0.1, 0, -0.5}};
  requests[3] = test::stop(8);
  for (const MissionRequest& r : requests) {
    mission_request_t msg = toMessage(r);
    // Through the wire, as the planner receives it.
    std::vector<std::uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
    ASSERT_GT(msg.encode(buf.data(), 0, static_cast<int>(buf.size())), 0);
    mission_request_t decoded{};
    ASSERT_GT(decoded.decode(buf.data(), 0, static_cast<int>(buf.size())), 0);
    MissionRequest back;
    EXPECT_EQ(fromMessage(decoded, back), "") << toString(r.kind);
    EXPECT_EQ(back.request_id, r.request_id);
    EXPECT_EQ(back.kind, r.kind);
    EXPECT_EQ(back.target_O, r.kind == MissionKind::kMoveTo ? r.target_O : Eigen::Vector3d::Zero());
    EXPECT_EQ(back.waypoints_O, r.waypoints_O);
    EXPECT_EQ(back.radius_m, r.radius_m);
  }
}

TEST(MissionMessages, InconsistentSizesAndUnknownKindsAreRejected) {
  MissionRequest out;
  mission_request_t m = waypointsMessage(3, {{0, 0, -0.5}, {0.1, 0, -0.5}});
  m.num_waypoints = 3;
  EXPECT_EQ(fromMessage(m, out), "num_waypoints = 3 does not match the 2 rows of waypoints_m");
  EXPECT_EQ(out.request_id, 3);   // the answer can still echo it
  m = waypointsMessage(3, {{0, 0, -0.5}, {0.1, 0}});
  EXPECT_EQ(fromMessage(m, out), "waypoint 2 has 2 values, expected 3 (x, y, z)");
  EXPECT_EQ(fromMessage(waypointsMessage(3, {}), out), "WAYPOINTS needs at least 1 waypoint, got 0");
  m = waypointsMessage(3, {{0, std::nan(""), -0.5}});
  EXPECT_TRUE(contains(fromMessage(m, out), "waypoint 1 of 1 must be finite"));
  mission_request_t k{};
  k.request_id = 4;
  k.kind = 0;
  EXPECT_EQ(fromMessage(k, out), "unknown mission kind 0 (expected 1 = MOVE_TO, 2 = CIRCLE, 3 = WAYPOINTS or 4 = STOP)");
  // Waypoints of another kind are ignored, as the message contract says.
  m = waypointsMessage(9, {{0, 0}});
  m.kind = mission_request_t::KIND_STOP;
  EXPECT_EQ(fromMessage(m, out), "");
  // Unused fields are ignored even when they are garbage.
  mission_request_t s{};
  s.request_id = 10;
  s.kind = mission_request_t::KIND_STOP;
  s.radius_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(fromMessage(s, out), "");
  s.kind = mission_request_t::KIND_CIRCLE;
  EXPECT_EQ(fromMessage(s, out), "radius must be > 0 and finite, got inf");
}

TEST(PoseMessages, ValidEstimatesPassAndBadOnesAreNamed) {
  const contract::Bounds b = contract::boundsFor(test::defaultConfig());
  PoseInput in;
  EXPECT_EQ(fromMessage(pose(123), b, in), "");
  EXPECT_EQ(in.sensor_utime, 123);
  EXPECT_TRUE(in.position_valid);
  pose_estimate_t lost = pose(124);
  lost.health = pose_estimate_t::HEALTH_LOST;
  EXPECT_EQ(fromMessage(lost, b, in), "");
  EXPECT_FALSE(in.position_valid);
  pose_estimate_t bad = pose(125);
  bad.position_m[0] = std::nan("");
  EXPECT_TRUE(contains(fromMessage(bad, b, in), "position_m"));
  bad = pose(-1);
  EXPECT_TRUE(contains(fromMessage(bad, b, in), "sensor_utime is negative"));
  bad = pose(126);
  bad.health = 7;
  EXPECT_TRUE(contains(fromMessage(bad, b, in), "unknown health 7"));
  bad = pose(127);
  bad.num_winches = 5;
  bad.residual_m.resize(5);
  EXPECT_TRUE(contains(fromMessage(bad, b, in), "num_winches = 5"));
  bad = pose(128);
  bad.excluded_winch = 6;
  EXPECT_TRUE(contains(fromMessage(bad, b, in), "excluded_winch = 6"));
  bad = pose(129);
  bad.position_m[0] = 1e9;   // well formed, not this robot
  EXPECT_TRUE(contains(fromMessage(bad, b, in), "outside the workspace box"));
}

TEST(TrajectoryMessages, RoundTripIsBitExact) {
  Planner planner(test::defaultConfig());
  planner.observe(5000, test::home(), true);
  ASSERT_TRUE(planner.handle(test::circle(1)).accepted);
  const ActiveTrajectory& a = *planner.active();
  trajectory_t msg = toMessage(a, 5000);
  EXPECT_EQ(msg.trajectory_id, a.trajectory_id);
  EXPECT_EQ(msg.start_utime, a.start_utime);
  EXPECT_EQ(msg.utime, 5000);
  EXPECT_EQ(msg.num_segments, 500);
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  ASSERT_GT(msg.encode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  trajectory_t decoded{};
  ASSERT_GT(decoded.decode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  trajectory::PiecewisePolynomial back;
  EXPECT_EQ(contract::trajectoryFromMessage(decoded, contract::boundsFor(test::defaultConfig()), back), "");
  ASSERT_EQ(back.numSegments(), a.path.numSegments());
  for (std::size_t k = 0; k < back.numSegments(); ++k) {
    EXPECT_EQ(back.segments()[k].duration_s, a.path.segments()[k].duration_s);
    EXPECT_EQ(back.segments()[k].coeffs, a.path.segments()[k].coeffs);
  }
}

}  // namespace
}  // namespace lcdr::planning
