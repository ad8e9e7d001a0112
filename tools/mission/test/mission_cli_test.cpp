// Tests of lcdr-mission's logic without a process: argument parsing, the request it builds, the
// wait's state machine.
#include "lcdr/mission_cli/mission_cli.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/channels.h"

#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/cli/args.h"

namespace lcdr::mission_cli {
namespace {

using planning::MissionKind;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

struct Parsed {
  bool ok = false;
  int exit_code = -1;
  Options options;
  std::string out, err;
};

Parsed parse(std::vector<std::string> args) {
  args.insert(args.begin(), "lcdr-mission");
  Parsed p;
  std::ostringstream out, err;
  p.ok = parseCommandLine(args, p.options, &p.exit_code, out, err);
  p.out = out.str();
  p.err = err.str();
  return p;
}

planner_status_t status(std::int64_t request_id, std::int8_t s, std::int64_t trajectory_id,
                        const std::string& reason = "") {
  planner_status_t m{};
  m.request_id = request_id;
  m.status = s;
  m.active_trajectory_id = trajectory_id;
  m.reason = reason;
  return m;
}

TEST(ParseCommandLine, BuildsEachKindOfRequest) {
  Parsed c = parse({"circle"});
  ASSERT_TRUE(c.ok) << c.err;
  EXPECT_EQ(c.options.request.kind, MissionKind::kCircle);
  EXPECT_EQ(c.options.request.radius_m, 0.0);   // the planner's default
  EXPECT_EQ(c.options.request.center_O, Eigen::Vector3d::Zero());
  EXPECT_EQ(c.options.request.request_id, 0);   // run() fills in the default
  EXPECT_EQ(c.options.timeout_s, kDefaultTimeout_s);
  EXPECT_FALSE(c.options.wait_complete);

  c = parse({"circle", "--center", "-0.1,0,-0.4", "--radius", "0.05", "--duration", "4", "--wait-complete",
             "--request-id", "77", "--lcm-url", "memq://", "--timeout", "2.5"});
  ASSERT_TRUE(c.ok) << c.err;
  EXPECT_EQ(c.options.request.center_O, Eigen::Vector3d(-0.1, 0, -0.4));
  EXPECT_EQ(c.options.request.radius_m, 0.05);
  EXPECT_EQ(c.options.request.duration_s, 4.0);
  EXPECT_EQ(c.options.request.request_id, 77);
  EXPECT_EQ(c.options.lcm_url, "memq://");
  EXPECT_EQ(c.options.timeout_s, 2.5);
  EXPECT_TRUE(c.options.wait_complete);

  Parsed m = parse({"--wait-complete", "move-to", "--target=-0.1, 0.05, -0.5", "--max-speed", "0.2"});
  ASSERT_TRUE(m.ok) << m.err;
  EXPECT_EQ(m.options.request.kind, MissionKind::kMoveTo);
  EXPECT_EQ(m.options.request.target_O, Eigen::Vector3d(-0.1, 0.05, -0.5));
  EXPECT_EQ(m.options.request.max_speed_mps, 0.2);
  EXPECT_TRUE(m.options.wait_complete);

  Parsed w = parse({"waypoints", "--points", "0,0,-0.5; 0.1,0,-0.5;"});
  ASSERT_TRUE(w.ok) << w.err;
  EXPECT_EQ(w.options.request.kind, MissionKind::kWaypoints);
  ASSERT_EQ(w.options.request.waypoints_O.size(), 2u);
  EXPECT_EQ(w.options.request.waypoints_O[1], Eigen::Vector3d(0.1, 0, -0.5));

  Parsed s = parse({"stop"});
  ASSERT_TRUE(s.ok) << s.err;
  EXPECT_EQ(s.options.request.kind, MissionKind::kStop);
}

TEST(ParseCommandLine, BadArgumentsExitWithTwoAndSayWhy) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{}, "subcommand"},
      {{"dance"}, "subcommand"},
      {{"move-to"}, "--target"},
      {{"move-to", "--target", "1,2"}, "--target: expected 3 comma-separated numbers"},
      {{"move-to", "--target", "0,nan,-0.4"}, "NaN is not allowed"},
      {{"circle", "--radius", "-1"}, "--radius must be > 0, got -1"},
      {{"circle", "--duration", "0"}, "--duration must be > 0, got 0"},
      {{"stop", "--timeout", "0"}, "--timeout must be > 0"},
      {{"stop", "--request-id", "-4"}, "--request-id must be > 0, got -4"},
      {{"waypoints", "--points", "0,0,-0.5;;0,0,-0.4"}, "(point 2)"},
  };
  for (const auto& [args, why] : cases) {
    const Parsed p = parse(args);
    EXPECT_FALSE(p.ok);
    EXPECT_EQ(p.exit_code, kExitUsage);
    EXPECT_TRUE(contains(p.err, why)) << "expected \"" << why << "\" in: " << p.err;
  }
  const Parsed help = parse({"--help"});
  EXPECT_FALSE(help.ok);
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_TRUE(contains(help.out, "Exit codes")) << help.out;
}

TEST(ParseWaypoints, ParsesListsAndNamesTheBadPoint) {
  const auto points = parseWaypoints(" 0,0,-0.5 ;0.1, 0.2, -0.3", "--points");
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0], Eigen::Vector3d(0, 0, -0.5));
  EXPECT_EQ(points[1], Eigen::Vector3d(0.1, 0.2, -0.3));
  EXPECT_THROW(parseWaypoints("", "--points"), cli::ArgumentError);
  try {
    parseWaypoints("0,0,-0.5;1,2", "--points");
    FAIL();
  } catch (const cli::ArgumentError& e) {
    EXPECT_TRUE(contains(e.what(), "--points (point 2)")) << e.what();
  }
}

TEST(DefaultRequestId, IsPositiveAndChangesWithTime) {
  const std::int64_t a = defaultRequestId();
  EXPECT_GT(a, 0);
  EXPECT_EQ(a % 100000, ::getpid() % 100000);
}

TEST(StatusWaiter, AnswerEndsTheWaitUnlessWaitingForCompletion) {
  StatusWaiter w(5, false);
  EXPECT_FALSE(w.onStatus(status(4, planner_status_t::STATUS_ACCEPTED, 9)));   // someone else's
  EXPECT_FALSE(w.onStatus(status(5, planner_status_t::STATUS_ACTIVE, 9)));     // not an answer
  EXPECT_FALSE(w.done());
  EXPECT_TRUE(w.onStatus(status(5, planner_status_t::STATUS_ACCEPTED, 10, "trajectory 10: CIRCLE")));
  EXPECT_TRUE(w.done());
  EXPECT_EQ(w.outcome().exit_code, kExitAccepted);
  EXPECT_EQ(w.outcome().message, "ACCEPTED request 5: trajectory 10: CIRCLE");

  StatusWaiter r(6, true);
  EXPECT_TRUE(r.onStatus(status(6, planner_status_t::STATUS_REJECTED, 0, "busy: send STOP first")));
  EXPECT_TRUE(r.done());
  EXPECT_EQ(r.outcome().exit_code, kExitRejected);
  EXPECT_EQ(r.outcome().message, "REJECTED request 6: busy: send STOP first");
}

TEST(StatusWaiter, WaitsForTheCompletionOfItsOwnTrajectory) {
  StatusWaiter w(5, true);
  w.onStatus(status(5, planner_status_t::STATUS_ACCEPTED, 10));
  EXPECT_FALSE(w.done());
  EXPECT_TRUE(w.accepted());
  EXPECT_TRUE(w.onStatus(status(5, planner_status_t::STATUS_ACTIVE, 10)));
  // Another request's answer, naming our trajectory as the running one: it is alive.
  EXPECT_TRUE(w.onStatus(status(8, planner_status_t::STATUS_REJECTED, 10)));
  EXPECT_FALSE(w.done());
  EXPECT_TRUE(w.onStatus(status(5, planner_status_t::STATUS_COMPLETED, 10)));
  EXPECT_TRUE(w.done());
  EXPECT_EQ(w.outcome().exit_code, kExitAccepted);
  EXPECT_EQ(w.outcome().message, "COMPLETED request 5: trajectory 10");
}

TEST(StatusWaiter, AReplacedTrajectoryEndsTheWaitAsNotCompleted) {
  StatusWaiter w(5, true);
  w.onStatus(status(5, planner_status_t::STATUS_ACCEPTED, 10));
  EXPECT_TRUE(w.onStatus(status(6, planner_status_t::STATUS_ACCEPTED, 11, "STOP")));
  EXPECT_TRUE(w.done());
  EXPECT_EQ(w.outcome().exit_code, kExitRejected);
  EXPECT_TRUE(contains(w.outcome().message, "replaced by trajectory 11 (request 6)")) << w.outcome().message;
}

TEST(StatusWaiter, AnAcceptedNoOpIsCompleteAtOnce) {
  StatusWaiter w(5, true);
  w.onStatus(status(5, planner_status_t::STATUS_ACCEPTED, 0, "nothing to stop: no trajectory is running"));
  EXPECT_TRUE(w.done());
  EXPECT_EQ(w.outcome().exit_code, kExitAccepted);
}

TEST(StatusWaiter, TimeoutsSayWhatWasMissing) {
  StatusWaiter w(5, true);
  EXPECT_TRUE(contains(w.timedOut(5, "udpm://x").message, "no answer to request 5 within 5 s"));
  EXPECT_EQ(w.timedOut(5, "udpm://x").exit_code, kExitUsage);
  w.onStatus(status(5, planner_status_t::STATUS_ACCEPTED, 10));
  EXPECT_TRUE(contains(w.timedOut(5, "udpm://x").message, "nothing was heard about trajectory 10"));
}

TEST(ModeCommand, ParsesTheModeNames) {
  EXPECT_EQ(parse({"mode", "track"}).options.mode, 2);
  EXPECT_EQ(parse({"mode", "HOLD"}).options.mode, 1);
  EXPECT_EQ(parse({"mode", "disable", "--timeout", "2"}).options.mode, 0);
  EXPECT_EQ(parse({"circle"}).options.mode, -1);
  const Parsed bad = parse({"mode", "fly"});
  EXPECT_FALSE(bad.ok);
  EXPECT_EQ(bad.exit_code, kExitUsage);
  EXPECT_TRUE(contains(bad.err, "mode: expected hold, track or disable, got 'fly'")) << bad.err;
}

TEST(ModeWaiter, AcceptedWhenTheControllerIsInItRejectedWhenItStaysElsewhere) {
  ModeWaiter w(5, controller_status_t::MODE_TRACK);
  w.onStatus(controller_status_t::MODE_HOLD, "POSE_ESTIMATE stale", 0.05);   // not yet switched
  EXPECT_FALSE(w.done());
  w.onStatus(controller_status_t::MODE_TRACK, "CONTROL_MODE from mission-cli", 0.1);
  ASSERT_TRUE(w.done());
  EXPECT_EQ(w.outcome().exit_code, kExitAccepted);
  EXPECT_TRUE(contains(w.outcome().message, "ACCEPTED mode request 5: controller in TRACK")) << w.outcome().message;
  ModeWaiter r(6, controller_status_t::MODE_TRACK);
  r.onStatus(controller_status_t::MODE_HOLD, "POSE_ESTIMATE stale", kModeConfirm_s + 0.01);
  ASSERT_TRUE(r.done());
  EXPECT_EQ(r.outcome().exit_code, kExitRejected);
  EXPECT_TRUE(contains(r.outcome().message, "controller stays in HOLD: POSE_ESTIMATE stale")) << r.outcome().message;
}

// Over an in-process bus with a stand-in controller that takes every requested mode.
TEST(ModeCommand, SendsControlModeAndWaitsForTheControllerThroughTheBridgesCheck) {
  lcmio::Node node("mission-cli-test", "memq://");
  controller_status_t status{};
  int requested = -1;
  node.subscribe<control_mode_t>(channels::CONTROL_MODE, [&](const control_mode_t& m) {
    requested = m.mode;
    status.mode = m.mode;
    status.mode_reason = "CONTROL_MODE: " + m.reason;
    node.publish(channels::CONTROLLER_STATUS, status);
  });
  const Outcome ok = sendModeAndWait(node, 17, controller_status_t::MODE_TRACK, 2.0);
  EXPECT_EQ(ok.exit_code, kExitAccepted) << ok.message;
  EXPECT_EQ(requested, controller_status_t::MODE_TRACK);
  EXPECT_TRUE(contains(ok.message, "controller in TRACK")) << ok.message;
  // The DDS bridge's own check refuses a request without id; nothing is sent.
  requested = -1;
  const Outcome refused = sendModeAndWait(node, 0, controller_status_t::MODE_HOLD, 0.5);
  EXPECT_EQ(refused.exit_code, kExitUsage);
  EXPECT_TRUE(contains(refused.message, "request_id missing")) << refused.message;
  EXPECT_EQ(requested, -1);
}

}  // namespace
}  // namespace lcdr::mission_cli
