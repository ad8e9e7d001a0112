#include "lcdr/actuator/actuator_guard.h"

#include <limits>

#include <gtest/gtest.h>

#include "lcdr/cable_state_t.hpp"

namespace lcdr::actuator {
namespace {

class GuardTest : public ::testing::Test {
 protected:
  GuardTest() : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)), model_(config_.robot), guard_(config_, model_) {}

  cable_cmd_t command(std::int8_t mode, double tension = 30.0) const {
    cable_cmd_t c{};
    c.mode = mode;
    c.num_cables = 9;
    c.cable_tension_n.assign(9, tension);
    c.num_winches = 6;
    c.winch_tension_n = {2 * tension, 2 * tension, 2 * tension, tension, tension, tension};
    c.winch_speed_ff_mps.assign(6, 0.0);
    c.winch_accel_ff_mps2.assign(6, 0.0);
    return c;
  }

  config::LcdrConfig config_;
  model::RobotModel model_;
  ActuatorGuard guard_;
};

TEST_F(GuardTest, ValidCommandIsApplied) {
  EXPECT_EQ(guard_.state(), ActuatorGuard::State::kStartup);
  EXPECT_TRUE(guard_.offer(command(cable_cmd_t::MODE_TRACK, 42.0), 1000));
  EXPECT_EQ(guard_.state(), ActuatorGuard::State::kActive);
  EXPECT_EQ(guard_.setpoint().cable_tension_n[3], 42.0);
  EXPECT_EQ(guard_.setpoint().winch_tension_n[0], 84.0);
  EXPECT_EQ(guard_.actuatorMode(), cable_state_t::ACT_TRACK);
  EXPECT_EQ(guard_.faultBits(), 0);
}

TEST_F(GuardTest, BadCommandsAreRejectedAndThePreviousStays) {
  ASSERT_TRUE(guard_.offer(command(cable_cmd_t::MODE_HOLD, 42.0), 0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::pair<cable_cmd_t, std::string>> bad;
  {
    auto c = command(cable_cmd_t::MODE_HOLD, 50.0);
    c.cable_tension_n[4] = nan;
    bad.emplace_back(c, "cable_tension_n[4] is not finite");
  }
  {
    auto c = command(cable_cmd_t::MODE_HOLD, 50.0);
    c.num_cables = 8;
    c.cable_tension_n.resize(8);
    bad.emplace_back(c, "num_cables = 8, expected 9");
  }
  {
    auto c = command(cable_cmd_t::MODE_HOLD, 50.0);
    c.cable_tension_n[0] = 2500.0;
    bad.emplace_back(c, "cable_tension_n[0] = 2500");
  }
  {
    auto c = command(cable_cmd_t::MODE_HOLD, 50.0);
    c.cable_tension_n[0] = -1.0;
    bad.emplace_back(c, "outside [0");
  }
  {
    auto c = command(cable_cmd_t::MODE_HOLD, 50.0);
    c.winch_tension_n[0] = 4500.0;
    bad.emplace_back(c, "winch_tension_n[0]");
  }
  {
    auto c = command(cable_cmd_t::MODE_HOLD, 50.0);
    c.winch_speed_ff_mps[2] = std::numeric_limits<double>::infinity();
    bad.emplace_back(c, "winch_speed_ff_mps[2] is not finite");
  }
  {
    auto c = command(cable_cmd_t::MODE_HOLD, 50.0);
    c.mode = 7;
    bad.emplace_back(c, "unknown mode 7");
  }
  {
    auto c = command(cable_cmd_t::MODE_HOLD, 50.0);
    c.num_winches = 5;
    bad.emplace_back(c, "num_winches = 5");
  }
  for (const auto& [cmd, reason] : bad) {
    EXPECT_FALSE(guard_.offer(cmd, 10));
    EXPECT_NE(guard_.lastRejection().find(reason), std::string::npos) << guard_.lastRejection();
    EXPECT_EQ(guard_.setpoint().cable_tension_n[0], 42.0);   // unchanged
    EXPECT_TRUE(guard_.faultBits() & cable_state_t::FAULT_COMMS);
  }
  EXPECT_EQ(guard_.rejected(), static_cast<std::int64_t>(bad.size()));
  EXPECT_EQ(guard_.state(), ActuatorGuard::State::kActive);
}

TEST_F(GuardTest, WatchdogBrakesAndLatchesUntilDisabled) {
  const std::int64_t timeout_us = 50'000;   // rates.command_watchdog_ms = 50
  guard_.tick(10 * timeout_us);             // not armed before the first command
  EXPECT_EQ(guard_.state(), ActuatorGuard::State::kStartup);
  ASSERT_TRUE(guard_.offer(command(cable_cmd_t::MODE_TRACK), 0));
  guard_.tick(timeout_us);
  EXPECT_EQ(guard_.state(), ActuatorGuard::State::kActive);
  guard_.tick(timeout_us + 1);
  EXPECT_EQ(guard_.state(), ActuatorGuard::State::kBraked);
  EXPECT_TRUE(guard_.brakesOn());
  EXPECT_EQ(guard_.actuatorMode(), cable_state_t::ACT_BRAKED);
  EXPECT_TRUE(guard_.faultBits() & cable_state_t::FAULT_WATCHDOG);
  // TRACK again does not release the brakes ...
  EXPECT_TRUE(guard_.offer(command(cable_cmd_t::MODE_TRACK, 99.0), timeout_us + 2));
  EXPECT_EQ(guard_.state(), ActuatorGuard::State::kBraked);
  EXPECT_NE(guard_.setpoint().cable_tension_n[0], 99.0);
  // ... DISABLED, then HOLD does.
  EXPECT_TRUE(guard_.offer(command(cable_cmd_t::MODE_DISABLED, 0.0), timeout_us + 3));
  EXPECT_EQ(guard_.state(), ActuatorGuard::State::kDisabled);
  EXPECT_TRUE(guard_.brakesOn());
  EXPECT_TRUE(guard_.offer(command(cable_cmd_t::MODE_HOLD, 99.0), timeout_us + 4));
  EXPECT_EQ(guard_.state(), ActuatorGuard::State::kActive);
  EXPECT_EQ(guard_.setpoint().cable_tension_n[0], 99.0);
  EXPECT_EQ(guard_.watchdogTrips(), 1);
}

TEST_F(GuardTest, WatchdogCanBeDisabledForLockstep) {
  guard_.setWatchdogEnabled(false);
  ASSERT_TRUE(guard_.offer(command(cable_cmd_t::MODE_TRACK), 0));
  guard_.tick(1'000'000'000);
  EXPECT_EQ(guard_.state(), ActuatorGuard::State::kActive);
}

}  // namespace
}  // namespace lcdr::actuator
