// Message-level tests of the lcdr-planner process: the test plays the estimator (POSE_ESTIMATE)
// and the mission sender on a private LCM port, and reads PLANNER_STATUS, TRAJECTORY and
// HEARTBEAT. The child process is always stopped when the test ends.
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/planning/messages.h"
#include "lcdr/planning/planner.h"
#include "lcdr/testing/process.h"
#include "lcdr/trajectory_t.hpp"
#include "pose_feeder.h"
#include "test_helpers.h"

namespace lcdr::planning {
namespace {

using lcdr::testing::ChildProcess;
using lcdr::testing::TempDir;
using test::contains;

// LCM port slots of this file (tests/CMakeLists.txt: 20..29 are the planner's; 25..29 are used
// by tools/mission/test).
enum Slot { kAccepts = 20, kRejects = 21 };

class PlannerProcessTest : public ::testing::Test {
 protected:
  void start(int slot) {
    url_ = lcdr::testing::privateLcmUrl(slot);
    node_ = std::make_unique<lcmio::Node>("test", url_);
    node_->subscribe<planner_status_t>(channels::PLANNER_STATUS,
                                       [this](const planner_status_t& m) { statuses_.push_back(m); });
    node_->subscribe<trajectory_t>(channels::TRAJECTORY, [this](const trajectory_t& m) { trajectories_.push_back(m); });
    node_->subscribe<heartbeat_t>(channels::HEARTBEAT, [this](const heartbeat_t& m) {
      if (m.name == "planner") beats_.push_back(m);
    });
    planner_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{lcdr::testing::binary("lcdr-planner"), "--lcm-url", url_},
        dir_.path() + "/planner.log");
    ASSERT_TRUE(spinUntil([this] { return !beats_.empty(); }, 10.0)) << "no HEARTBEAT; log:\n" << planner_->log();
  }

  // Handles LCM traffic until `done()` or `timeout_s` of wall time; returns done().
  bool spinUntil(const std::function<bool()>& done, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!done() && std::chrono::steady_clock::now() < end) node_->handle(10);
    return done();
  }

  const planner_status_t* answerTo(std::int64_t request_id) const {
    for (const auto& s : statuses_) {
      if (s.request_id == request_id &&
          (s.status == planner_status_t::STATUS_ACCEPTED || s.status == planner_status_t::STATUS_REJECTED)) {
        return &s;
      }
    }
    return nullptr;
  }

  // Sends a request and waits for its answer.
  const planner_status_t* ask(const mission_request_t& m) {
    mission_request_t copy = m;
    node_->publish(channels::MISSION_REQUEST, copy);
    spinUntil([&] { return answerTo(m.request_id) != nullptr; }, 10.0);
    return answerTo(m.request_id);
  }

  std::int64_t counter(const heartbeat_t& hb, const std::string& name) const {
    for (std::size_t i = 0; i < hb.counter_names.size(); ++i) {
      if (hb.counter_names[i] == name) return hb.counter_values[i];
    }
    return -1;
  }

  TempDir dir_;
  std::string url_;
  std::unique_ptr<lcmio::Node> node_;
  std::unique_ptr<ChildProcess> planner_;
  std::vector<planner_status_t> statuses_;
  std::vector<trajectory_t> trajectories_;
  std::vector<heartbeat_t> beats_;
};

TEST_F(PlannerProcessTest, AcceptsTheCirclePublishesItsTrajectoryAndReportsCompletion) {
  start(kAccepts);
  // The sensor clock runs 20x faster than the wall clock: the 5 s circle lasts 0.25 s.
  test::PoseFeeder feeder(url_, 20.0);
  ASSERT_TRUE(spinUntil([&] { return feeder.latest() > 0; }, 5.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));   // the planner has an estimate
  const std::int64_t before = feeder.latest();
  const planner_status_t* answer = ask(toMessage(test::circle(101)));
  ASSERT_NE(answer, nullptr) << planner_->log();
  ASSERT_EQ(answer->status, planner_status_t::STATUS_ACCEPTED) << answer->reason;
  const std::int64_t id = answer->active_trajectory_id;
  ASSERT_TRUE(spinUntil([&] { return !trajectories_.empty(); }, 5.0));
  const trajectory_t& t = trajectories_.front();
  EXPECT_EQ(t.trajectory_id, id);
  EXPECT_EQ(t.num_segments, 500);
  EXPECT_GE(t.start_utime, before + kStartLead_us);   // a lead after the sensor clock it saw
  EXPECT_LE(t.start_utime, feeder.latest() + kStartLead_us);
  trajectory::PiecewisePolynomial path;
  EXPECT_EQ(contract::trajectoryFromMessage(t, contract::boundsFor(test::defaultConfig()), path), "");

  // ACTIVE reports, then COMPLETED once.
  const auto completed = [&] {
    for (const auto& s : statuses_) {
      if (s.status == planner_status_t::STATUS_COMPLETED && s.active_trajectory_id == id) return true;
    }
    return false;
  };
  ASSERT_TRUE(spinUntil(completed, 10.0)) << planner_->log();
  int active = 0, done = 0;
  for (const auto& s : statuses_) {
    if (s.active_trajectory_id != id) continue;
    if (s.status == planner_status_t::STATUS_ACTIVE) {
      ++active;
      EXPECT_EQ(s.request_id, 101);
      EXPECT_GE(s.progress, 0.0);
      EXPECT_LE(s.progress, 1.0);
    }
    if (s.status == planner_status_t::STATUS_COMPLETED) ++done;
  }
  EXPECT_GE(active, 20);   // ~50 at 10 Hz of sensor time; UDP on loopback may lose a few
  EXPECT_EQ(done, 1);
  // Re-published at 1 Hz of sensor time, same id.
  spinUntil([&] { return trajectories_.size() >= 3; }, 5.0);
  EXPECT_GE(trajectories_.size(), 3u);
  for (const auto& tr : trajectories_) EXPECT_EQ(tr.trajectory_id, id);
  EXPECT_TRUE(planner_->running());
  EXPECT_EQ(planner_->stop(), 0) << planner_->log();
}

TEST_F(PlannerProcessTest, BadRequestsAreRejectedWithReasonsCountedAndTheProcessKeepsRunning) {
  start(kRejects);
  // No estimate yet.
  const planner_status_t* early = ask(toMessage(test::moveTo(201, Eigen::Vector3d(0, 0, -0.5))));
  ASSERT_NE(early, nullptr) << planner_->log();
  EXPECT_EQ(early->status, planner_status_t::STATUS_REJECTED);
  EXPECT_TRUE(contains(early->reason, "no POSE_ESTIMATE received yet")) << early->reason;

  test::PoseFeeder feeder(url_, 1.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));

  mission_request_t nan_radius = toMessage(test::circle(202));
  nan_radius.radius_m = std::nan("");
  const planner_status_t* a = ask(nan_radius);
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->status, planner_status_t::STATUS_REJECTED);
  EXPECT_EQ(a->reason, "radius must be > 0 and finite, got nan");

  const planner_status_t* b = ask(toMessage(test::moveTo(203, Eigen::Vector3d(0.5, 0, -0.4))));
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->reason, "target (0.5, 0, -0.4) m is outside the workspace box x in [-0.3, 0.3] m");

  const planner_status_t* c = ask(toMessage(test::moveTo(204, Eigen::Vector3d(0.25, 0, -0.4))));
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->status, planner_status_t::STATUS_REJECTED);
  EXPECT_TRUE(contains(c->reason, "needs tensions outside [21, 1999] N")) << c->reason;

  mission_request_t kind = toMessage(test::stop(205));
  kind.kind = 42;
  const planner_status_t* d = ask(kind);
  ASSERT_NE(d, nullptr);
  EXPECT_TRUE(contains(d->reason, "unknown mission kind 42")) << d->reason;

  const planner_status_t* e = ask(toMessage(test::moveTo(0, Eigen::Vector3d(0, 0, -0.5))));
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->reason, "request_id must be > 0, got 0");

  // A message that does not decode: a valid request with num_waypoints patched to -1.
  mission_request_t w = toMessage(test::stop(206));
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(w.getEncodedSize()));
  ASSERT_GT(w.encode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  // Layout: 8 hash, 8 utime, 8 seq, 8 request_id, 1 kind, 24 target, 24 center, 8 radius,
  // 8 duration, then the int16 num_waypoints.
  buf[97] = 0xff;
  buf[98] = 0xff;
  node_->lcm().publish(channels::MISSION_REQUEST, buf.data(), static_cast<unsigned>(buf.size()));

  // Counted in HEARTBEAT; the process keeps running and planning.
  const auto counted = [&] {
    return !beats_.empty() && counter(beats_.back(), "decode_errors") >= 1 &&
           counter(beats_.back(), "rejected_msgs") >= 3;
  };
  ASSERT_TRUE(spinUntil(counted, 5.0)) << planner_->log();
  const heartbeat_t& hb = beats_.back();
  EXPECT_EQ(counter(hb, "requests"), 6);
  EXPECT_EQ(counter(hb, "rejected"), 6);
  EXPECT_EQ(counter(hb, "accepted"), 0);
  EXPECT_EQ(counter(hb, "rejected_msgs"), 3);   // NaN radius, unknown kind, request_id 0
  EXPECT_EQ(hb.state, heartbeat_t::STATE_RUNNING);
  EXPECT_TRUE(planner_->running());

  const planner_status_t* ok = ask(toMessage(test::moveTo(207, Eigen::Vector3d(0, 0, -0.5))));
  ASSERT_NE(ok, nullptr) << planner_->log();
  EXPECT_EQ(ok->status, planner_status_t::STATUS_ACCEPTED) << ok->reason;
  EXPECT_EQ(planner_->stop(), 0) << planner_->log();
}

}  // namespace
}  // namespace lcdr::planning
