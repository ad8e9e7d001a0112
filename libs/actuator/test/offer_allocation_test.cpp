// ActuatorContract::offer() and latch() run for every CABLE_CMD and every step of the 1 kHz
// loop: they must allocate nothing (valid, late and out-of-order commands). This binary links
// lcdr::test_allocations (a counting global operator new); the count is taken only around the
// loop under test. The time per call is printed, not asserted.
#include <chrono>
#include <cstdio>

#include <gtest/gtest.h>

#include "lcdr/actuator/contract.h"
#include "lcdr/testing/allocation_counter.h"


namespace lcdr::actuator {
namespace {

TEST(OfferRealTime, AllocatesNothing) {
  const config::LcdrConfig config = config::loadConfig(LCDR_DEFAULT_CONFIG);
  const model::RobotModel model(config.robot);
  ActuatorContract contract(config, model);
  LatencyMeter meter;
  cable_cmd_t c{};
  c.mode = cable_cmd_t::MODE_TRACK;
  c.num_cables = 9;
  c.cable_tension_n.assign(9, 30.0);
  c.num_winches = 6;
  Eigen::VectorXd tw;
  model.winchTensions(Eigen::VectorXd::Constant(9, 30.0), tw);
  c.winch_tension_n.assign(tw.data(), tw.data() + 6);
  c.winch_speed_ff_mps.assign(6, 0.01);
  c.winch_accel_ff_mps2.assign(6, 0.0);

  constexpr int kSteps = 200000;
  std::int64_t late = 0;
  const std::int64_t before = testing::allocations();
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < kSteps; ++k) {
    const std::int64_t utime = k * 1000LL;
    contract.sampleTaken(utime);
    meter.published(utime, utime);
    // Every 10th step the answer is late (a step behind), every 20th also a stale one after it.
    c.sensor_utime = (k % 10 == 0 && k > 0) ? utime - 1000 : utime;
    c.cable_tension_n[0] = 30.0 + (k % 7);
    c.winch_tension_n[0] = c.cable_tension_n[0] + c.cable_tension_n[1];
    const ActuatorContract::Decision d = contract.offer(c, utime + 300);
    late += d == ActuatorContract::Decision::kLate ? 1 : 0;
    meter.answered(c.sensor_utime, utime + 300);
    if (k % 20 == 0 && k > 0) {
      c.sensor_utime = utime - 5000;
      contract.offer(c, utime + 400);
    }
    contract.latch(utime + 1000);
  }
  const auto stop = std::chrono::steady_clock::now();
  const std::int64_t after = testing::allocations();
  EXPECT_EQ(after - before, 0) << "offer() / latch() allocated";
  EXPECT_EQ(contract.state(), ActuatorContract::State::kActive);
  EXPECT_EQ(late, contract.lateCommands());
  EXPECT_GT(late, 0);
  EXPECT_GT(contract.outOfOrder(), 0);
  const double ns = std::chrono::duration<double, std::nano>(stop - start).count() / kSteps;
  std::printf("offer + latch + latency bookkeeping: %.0f ns per step (%d steps)\n", ns, kSteps);

  EXPECT_TRUE(testing::counterWorks());
}

}  // namespace
}  // namespace lcdr::actuator
