// libs/experiment: lcdr-run's sim clock takes only plausible, monotonic SIM_TRUTH times,
// never a far jump (a hostile utime of 9e12 s, or one far ahead of the wall time).
#include <limits>

#include <gtest/gtest.h>

#include "lcdr/experiment/sim_clock.h"

namespace lcdr::experiment {
namespace {

sim_truth_t truth(std::int64_t utime) {
  sim_truth_t t{};
  t.utime = utime;
  t.position_m[2] = -0.4;
  t.num_cables = 9;
  t.tension_n.assign(9, 20.0);
  return t;
}

TEST(SimClock, FollowsTheSimulatorAndRejectsJumps) {
  SimClock clock;
  EXPECT_EQ(clock.now(), -1);
  EXPECT_TRUE(clock.offer(truth(1000), 0.0));
  EXPECT_TRUE(clock.offer(truth(2000), 0.001));
  EXPECT_EQ(clock.now(), 2000);
  // A far jump (9223372036854 s, as one hostile sender sent), and one 10 s ahead after 10 ms of wall time.
  EXPECT_FALSE(clock.offer(truth(9'223'372'036'854'775'000), 0.002));
  EXPECT_FALSE(clock.offer(truth(10'002'000), 0.01));
  EXPECT_EQ(clock.now(), 2000);
  // Going back is not adopted either; a repeat is harmless.
  EXPECT_FALSE(clock.offer(truth(1500), 0.011));
  EXPECT_TRUE(clock.offer(truth(2000), 0.011));
  EXPECT_EQ(clock.rejected(), 3);
  // After 1 s of wall time, 5 s of sim time is fine (a fast lockstep run).
  EXPECT_TRUE(clock.offer(truth(5'002'000), 1.011));
  EXPECT_EQ(clock.now(), 5'002'000);
}

TEST(SimClock, RejectsImplausibleSamplesAndALateFirstTime) {
  SimClock clock;
  EXPECT_FALSE(clock.offer(truth(3'600'000'000), 0.0));   // the first time must be near the start
  sim_truth_t bad = truth(1000);
  bad.num_cables = 100;
  EXPECT_FALSE(clock.offer(bad, 0.0));
  bad = truth(1000);
  bad.position_m[0] = 1e9;
  EXPECT_FALSE(clock.offer(bad, 0.0));
  bad = truth(1000);
  bad.tension_n[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(clock.offer(bad, 0.0));
  EXPECT_EQ(clock.now(), -1);
  EXPECT_EQ(clock.rejected(), 4);
  EXPECT_TRUE(clock.offer(truth(1000), 0.0));
}

}  // namespace
}  // namespace lcdr::experiment
