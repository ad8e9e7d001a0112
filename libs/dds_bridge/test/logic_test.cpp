// The bridge's command checks, rate limit and decimation (no DDS, no LCM).
#include "lcdr/dds_bridge/logic.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace lcdr::dds_bridge {
namespace {

const config::LcdrConfig& cfg() {
  static const config::LcdrConfig c = config::loadConfig(LCDR_DEFAULT_CONFIG);
  return c;
}

MissionCommand moveTo(const Eigen::Vector3d& target, std::int64_t id = 7) {
  MissionCommand c;
  c.kind = 1;
  c.request.kind = planning::MissionKind::kMoveTo;
  c.request.request_id = id;
  c.request.target_O = target;
  return c;
}

TEST(Validation, AcceptsAMoveInsideTheBox) { EXPECT_EQ(validateMission(moveTo({0.0, 0.0, -0.45}), cfg()), ""); }

TEST(Validation, RejectsMissingIdUnknownKindAndNonFinite) {
  EXPECT_NE(validateMission(moveTo({0, 0, -0.4}, 0), cfg()).find("request_id missing"), std::string::npos);
  MissionCommand c = moveTo({0, 0, -0.4});
  c.kind = 9;
  EXPECT_NE(validateMission(c, cfg()).find("unknown kind 9"), std::string::npos);
  EXPECT_NE(validateMission(moveTo({NAN, 0, -0.4}), cfg()).find("finite"), std::string::npos);
  EXPECT_NE(validateMission(moveTo({0, INFINITY, -0.4}), cfg()).find("finite"), std::string::npos);
}

// Random targets against an independent inside-the-box test (fixed seed).
TEST(Validation, BoxCheckMatchesAnIndependentReferenceOnRandomTargets) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d lo = cfg().limits.workspace_min_m, hi = cfg().limits.workspace_max_m;
  int inside = 0, outside = 0;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector3d p(u(rng) * 0.4, u(rng) * 0.4, -0.5 + u(rng) * 0.4);
    const bool in = lo.x() <= p.x() && p.x() <= hi.x() && lo.y() <= p.y() && p.y() <= hi.y() && lo.z() <= p.z() && p.z() <= hi.z();
    const std::string r = validateMission(moveTo(p), cfg());
    EXPECT_EQ(r.empty(), in) << p.transpose() << ": " << r;
    if (!in) {
      EXPECT_NE(r.find("outside the workspace box"), std::string::npos) << r;
    }
    (in ? inside : outside)++;
  }
  EXPECT_GT(inside, 500);
  EXPECT_GT(outside, 500);
}

TEST(Validation, CircleExtentSpeedAndDurationAreChecked) {
  MissionCommand c;
  c.kind = 2;
  c.request.kind = planning::MissionKind::kCircle;
  c.request.request_id = 3;
  EXPECT_EQ(validateMission(c, cfg()), "") << "the paper's circle (all defaults)";
  c.request.center_O = {0.25, 0.0, -0.4};
  c.request.radius_m = 0.1;   // reaches x = 0.35 > 0.30
  EXPECT_NE(validateMission(c, cfg()).find("outside the workspace box"), std::string::npos);
  c.request.center_O = {0.0, 0.0, -0.4};
  c.request.duration_s = 0.1;   // 2 pi 0.1 / 0.1 = 6.3 m/s > 1 m/s
  EXPECT_NE(validateMission(c, cfg()).find("circle speed"), std::string::npos);
  c.request.duration_s = 1e4;
  EXPECT_NE(validateMission(c, cfg()).find("max_duration_s"), std::string::npos);
}

TEST(Validation, SpeedWaypointsAndRequester) {
  MissionCommand c = moveTo({0, 0, -0.4});
  c.request.max_speed_mps = 5.0;
  EXPECT_NE(validateMission(c, cfg()).find("exceeds limits.max_speed_mps"), std::string::npos);
  c.request.max_speed_mps = -1.0;
  EXPECT_NE(validateMission(c, cfg()).find("max_speed"), std::string::npos);
  MissionCommand w;
  w.kind = 3;
  w.request.kind = planning::MissionKind::kWaypoints;
  w.request.request_id = 4;
  EXPECT_NE(validateMission(w, cfg()).find("at least 1 waypoint"), std::string::npos);
  w.request.waypoints_O = {{0, 0, -0.4}, {0.1, 0, -0.5}};
  EXPECT_EQ(validateMission(w, cfg()), "");
  w.request.waypoints_O.push_back({0.0, 0.0, 0.1});
  EXPECT_NE(validateMission(w, cfg()).find("waypoint 3"), std::string::npos);
  w.request.waypoints_O.assign(cfg().planner.max_waypoints + 1, Eigen::Vector3d(0, 0, -0.4));
  EXPECT_NE(validateMission(w, cfg()).find("exceed planner.max_waypoints"), std::string::npos);
  MissionCommand r = moveTo({0, 0, -0.4});
  r.requester.assign(kMaxTextLength + 1, 'x');
  EXPECT_NE(validateMission(r, cfg()).find("requester"), std::string::npos);
}

TEST(Validation, Mode) {
  EXPECT_EQ(validateMode({5, 2, "op"}), "");
  EXPECT_NE(validateMode({0, 1, ""}).find("request_id missing"), std::string::npos);
  EXPECT_NE(validateMode({5, 3, ""}).find("unknown mode 3"), std::string::npos);
}

TEST(TokenBucket, BurstThenRate) {
  TokenBucket b(10.0, 5);   // 10/s, burst 5
  int ok = 0;
  for (int i = 0; i < 20; ++i) ok += b.take(0) ? 1 : 0;
  EXPECT_EQ(ok, 5);
  EXPECT_FALSE(b.take(50000));    // 0.05 s: half a token
  EXPECT_TRUE(b.take(101000));    // 0.101 s: one token
  // Over 10 s at 1 kHz of attempts: the burst (already used) plus 10/s.
  ok = 0;
  for (std::int64_t t = 100000; t < 10100000; t += 1000) ok += b.take(t) ? 1 : 0;
  EXPECT_NEAR(ok, 100, 1);
}

TEST(Decimator, FiftyHertzFromOneKilohertz) {
  Decimator d(50.0);
  int due = 0;
  for (std::int64_t t = 0; t < 2000000; t += 1000) due += d.due(t) ? 1 : 0;
  EXPECT_EQ(due, 100);
  // A stall of 1 s gives one sample, not a burst of 50.
  EXPECT_TRUE(d.due(3000000));
  EXPECT_FALSE(d.due(3001000));
}

}  // namespace
}  // namespace lcdr::dds_bridge
