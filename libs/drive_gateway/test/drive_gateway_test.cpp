// The gateway (CANopen master) against six emulated CiA 402 drives (libs/simulator's
// EmulatedDrive, the same drives lcdr-sim --drives canopen runs) over a unix SEQPACKET
// socketpair, cycle by cycle: start-up by SDO, the enable sequence, torques and conversions,
// and every safety path: drive fault, fault reset, command watchdog (hold, then the tension-controlled safe stop),
// rejected setpoints, heartbeat and TPDO loss, SDO aborts at start-up.
#include <sys/socket.h>

#include <gtest/gtest.h>

#include <atomic>
#include <deque>
#include <cmath>
#include <thread>

#include "lcdr/canopen/sdo.h"
#include "lcdr/drive_gateway/drive_gateway.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/simulator/emulated_drive.h"
#include "harness.h"

namespace lcdr::drive_gateway {
namespace {

using canopen::Bus;
using canopen::Frame;

config::LcdrConfig loadDefault() { return config::loadConfig(LCDR_DEFAULT_CONFIG); }

TEST(DriveGateway, StartupConfiguresEveryDriveBySdo) {
  Harness h(loadDefault());
  h.startup();
  for (const auto& d : h.drives) {
    EXPECT_EQ(d.nmt(), canopen::NmtState::kOperational);
    EXPECT_EQ(d.od().get(0x6060, 0), 10u);
    EXPECT_EQ(d.od().get(0x1017, 0), 20u);
    EXPECT_EQ(d.od().get(0x1600, 0), 2u);
    EXPECT_EQ(d.od().get(0x1600, 2), 0x60710010u);
    EXPECT_EQ(d.od().get(0x1A00, 2), 0x60640020u);
    EXPECT_EQ(d.od().get(0x1A01, 1), 0x606C0020u);
    EXPECT_EQ(d.od().get(0x1800, 1), 0x180u + static_cast<std::uint32_t>(d.node()));
    EXPECT_EQ(d.od().get(0x1800, 2), 1u);
  }
  // Upper winches carry two cables: 2 * 2000 N * 0.02 m = 80 N m = 32000 per mille of 2.5 N m.
  EXPECT_EQ(h.drives[0].od().get(0x6072, 0), 32000u);
  EXPECT_EQ(h.drives[3].od().get(0x6072, 0), 16000u);
  EXPECT_GT(h.gateway->counters().sdo_transfers, 6 * 20);
}

class DriveGatewayRpdo : public ::testing::TestWithParam<int> {};

TEST_P(DriveGatewayRpdo, EnablesThroughTheStateSequenceAndSendsTheConvertedTorque) {
  config::LcdrConfig c = loadDefault();
  c.drives.rpdo_transmission_type = GetParam();
  Harness h(c);
  h.startup();
  for (const auto& d : h.drives) EXPECT_EQ(d.od().get(0x1400, 2), static_cast<std::uint32_t>(GetParam()));
  for (int w = 0; w < 6; ++w) h.lengths[static_cast<std::size_t>(w)] = 0.4 + 0.01 * w;
  h.speeds[2] = -0.05;
  EXPECT_TRUE(h.cycle());
  cable_state_t s{};
  h.gateway->fillState(s);
  EXPECT_EQ(s.utime, 0);
  EXPECT_EQ(s.actuator_mode, cable_state_t::ACT_DISABLED);
  for (int w = 0; w < 6; ++w) {
    EXPECT_EQ(s.drive_state[static_cast<std::size_t>(w)], cable_state_t::DRIVE_SWITCH_ON_DISABLED);
    EXPECT_TRUE(s.fault[static_cast<std::size_t>(w)] & cable_state_t::FAULT_BRAKED);
    EXPECT_EQ(s.setpoint_tension_n[static_cast<std::size_t>(w)], 0.0);   // no torque sent yet
    // Encoder round trip: within half a count (0.5 * 2 pi 0.02 / 16384 = 3.8 um).
    EXPECT_NEAR(s.length_m[static_cast<std::size_t>(w)], 0.4 + 0.01 * w, 4e-6);
  }
  EXPECT_NEAR(s.speed_mps[2], -0.05, 1e-5);
  ASSERT_TRUE(h.gateway->offerCommand(h.command(cable_cmd_t::MODE_HOLD, 40.0), h.now));
  int cycles = 0;
  while (h.drives[0].state() != cia402::State::kOperationEnabled && cycles < 10) {
    h.cycle();
    ++cycles;
    ASSERT_TRUE(h.gateway->offerCommand(h.command(cable_cmd_t::MODE_HOLD, 40.0), h.now));
  }
  // Synchronous RPDO: each transition takes two cycles, the RPDO of cycle k is actuated at SYNC
  // k after the TPDO was sampled, so the master sees the new state in the TPDO of SYNC k+1
  // (0x06 0x06 0x07 0x07 0x0F). Event-driven: actuated on reception, one cycle each.
  EXPECT_EQ(cycles, GetParam() == 1 ? 5 : 3);
  h.cycle();
  h.gateway->fillState(s);
  EXPECT_EQ(s.actuator_mode, cable_state_t::ACT_HOLD);
  for (int w = 0; w < 6; ++w) {
    const auto i = static_cast<std::size_t>(w);
    EXPECT_EQ(s.drive_state[i], cable_state_t::DRIVE_OPERATION_ENABLED);
    EXPECT_EQ(s.fault[i], 0) << w;
    // 40 N * 0.02 m = 0.8 N m = 320 per mille; the tension estimate reads it back.
    EXPECT_EQ(h.drives[i].torqueActualPermille(), 320);
    EXPECT_NEAR(s.tension_n[i], 40.0 + (w == 2 ? 0.01 * -0.05 / 0.02 / 0.02 : 0.0), 1e-3);
    // The setpoint the period ran with, as the torque quantum left it (320 per mille: 40 N).
    EXPECT_NEAR(s.setpoint_tension_n[i], 40.0, 1e-9);
  }
  EXPECT_EQ(h.gateway->counters().nonzero_torque_while_stopped, 0);
}

INSTANTIATE_TEST_SUITE_P(TransmissionType, DriveGatewayRpdo, ::testing::Values(1, 255));

// Runs a harness to operation enabled with HOLD at 40 N.
void enable(Harness& h) {
  h.startup();
  h.cycle();   // sample 0: a command can only answer a sample taken
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(h.gateway->offerCommand(h.command(cable_cmd_t::MODE_HOLD, 40.0), h.now));
    h.cycle();
  }
  for (const auto& d : h.drives) {
    ASSERT_EQ(d.state(), cia402::State::kOperationEnabled) << toString(h.gateway->latch()) << ": " << h.gateway->latchReason();
  }
}

TEST(DriveGateway, DriveFaultQuickStopsAllDrivesUntilDisabledThenFaultReset) {
  Harness h(loadDefault());
  enable(h);
  h.drives[1].fault(0x2310, h.out);   // EMCY from node 2
  h.flush();
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(h.gateway->offerCommand(h.command(cable_cmd_t::MODE_TRACK, 40.0), h.now));
    h.cycle();
  }
  EXPECT_EQ(h.gateway->latch(), Latch::kDriveFault);
  EXPECT_NE(h.gateway->latchReason().find("node 2"), std::string::npos) << h.gateway->latchReason();
  cable_state_t s{};
  h.gateway->fillState(s);
  EXPECT_EQ(s.actuator_mode, cable_state_t::ACT_BRAKED);
  EXPECT_EQ(s.drive_state[1], cable_state_t::DRIVE_FAULT);
  EXPECT_TRUE(s.fault[1] & cable_state_t::FAULT_DRIVE);
  for (std::size_t w = 0; w < 6; ++w) {
    if (w != 1) {
      EXPECT_EQ(s.drive_state[w], cable_state_t::DRIVE_QUICK_STOP_ACTIVE) << w;
    }
    EXPECT_EQ(h.drives[w].torqueActualPermille(), 0) << w;   // no further torque
    EXPECT_EQ(s.tension_n[w], 0.0);
  }
  // HOLD/TRACK do not release the latch; the gateway keeps the drives stopped.
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(h.gateway->offerCommand(h.command(cable_cmd_t::MODE_HOLD, 40.0), h.now));
    h.cycle();
    for (const auto& d : h.drives) EXPECT_FALSE(d.torqueEnabled());
  }
  EXPECT_EQ(h.gateway->counters().nonzero_torque_while_stopped, 0);
  // DISABLED acknowledges: fault reset on node 2, everything to switch on disabled.
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(h.gateway->offerCommand(h.command(cable_cmd_t::MODE_DISABLED, 40.0), h.now));
    h.cycle();
  }
  EXPECT_EQ(h.gateway->latch(), Latch::kNone);
  for (const auto& d : h.drives) EXPECT_EQ(d.state(), cia402::State::kSwitchOnDisabled);
  h.gateway->fillState(s);
  EXPECT_EQ(s.fault[1] & cable_state_t::FAULT_DRIVE, 0);   // EMCY 0x0000 cleared it
  // And HOLD enables again.
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(h.gateway->offerCommand(h.command(cable_cmd_t::MODE_HOLD, 40.0), h.now));
    h.cycle();
  }
  for (const auto& d : h.drives) EXPECT_EQ(d.state(), cia402::State::kOperationEnabled);
}

TEST(DriveGateway, PersistentFaultIsNeverEnabled) {
  Harness h(loadDefault());
  h.startup();
  h.cycle();
  h.drives[4].fault(0x5530, h.out);
  h.flush();
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(h.gateway->offerCommand(h.command(cable_cmd_t::MODE_HOLD, 40.0), h.now));
    h.cycle();
    EXPECT_NE(h.drives[4].state(), cia402::State::kOperationEnabled);
    for (const auto& d : h.drives) EXPECT_EQ(d.torqueActualPermille(), 0);
  }
  EXPECT_EQ(h.gateway->latch(), Latch::kDriveFault);
}

TEST(DriveGateway, WatchdogBrakesTensionControlledThenLatchesTheStop) {
  Harness h(loadDefault());
  enable(h);
  // Lengths and speeds of the platform at rest at (0, 0, -0.4): the stop's FK needs real ones.
  const model::RobotModel model(h.config.robot);
  const model::InverseKinematics ik = model.inverseKinematics(Eigen::Vector3d(0, 0, -0.4));
  for (std::size_t w = 0; w < 6; ++w) h.lengths[w] = ik.winch_lengths_m[static_cast<Eigen::Index>(w)];
  ASSERT_TRUE(h.gateway->offerCommand(h.command(cable_cmd_t::MODE_HOLD, 50.0), h.now));
  const std::int64_t last = h.now;
  const double watchdog_ms = h.config.actuator.watchdog_ms, stop_ms = watchdog_ms + h.config.actuator.hold_grace_ms;
  bool saw_hold = false, saw_stop = false;
  for (int i = 0; i < 80; ++i) {
    h.cycle();
    const double age_ms = (h.now - last) * 1e-3;
    cable_state_t s{};
    h.gateway->fillState(s);
    EXPECT_EQ(h.gateway->latch(), Latch::kNone) << age_ms;   // never a quick stop
    if (age_ms <= watchdog_ms) {
      EXPECT_FALSE(h.gateway->holding());
    } else if (age_ms > watchdog_ms + 2.0 && age_ms < stop_ms) {
      EXPECT_TRUE(h.gateway->holding()) << age_ms;
      EXPECT_FALSE(h.gateway->safeStop()) << age_ms;   // not latched yet: a command resumes
      EXPECT_EQ(s.actuator_mode, cable_state_t::ACT_HOLD);
      EXPECT_TRUE(s.fault[0] & cable_state_t::FAULT_WATCHDOG);
      // Braking at once: at rest that is the static balance (20 N * 0.02 m / 2.5 N m = 160 per
      // mille per cable at least), no longer the 50 N (400 per mille) last commanded.
      EXPECT_NE(h.drives[0].torqueActualPermille(), 400) << age_ms;
      for (std::size_t w = 0; w < 6; ++w) EXPECT_GE(h.drives[w].torqueActualPermille(), (w < 3 ? 2 : 1) * 160 - 1) << w;
      saw_hold = true;
    } else if (age_ms > stop_ms + 3.0) {
      EXPECT_TRUE(h.gateway->safeStop()) << age_ms;
      EXPECT_EQ(s.actuator_mode, cable_state_t::ACT_BRAKED);
      EXPECT_TRUE(s.fault[0] & cable_state_t::FAULT_WATCHDOG);
      for (std::size_t w = 0; w < 6; ++w) {
        // Enabled and taut: at least n_k t_min of tension (20 N * 0.02 m / 2.5 N m = 160 per mille per cable).
        EXPECT_EQ(h.drives[w].state(), cia402::State::kOperationEnabled) << w;
        const int n_k = w < 3 ? 2 : 1;
        EXPECT_GE(h.drives[w].torqueActualPermille(), n_k * 160 - 1) << w;
      }
      saw_stop = true;
    }
  }
  EXPECT_TRUE(saw_hold);
  EXPECT_TRUE(saw_stop);
  EXPECT_EQ(h.gateway->contract().safeStops(), 1);
  EXPECT_EQ(h.gateway->counters().quick_stops, 0);
}

TEST(DriveGateway, RejectedSetpointsNeverReachADrive) {
  Harness h(loadDefault());
  enable(h);
  cable_cmd_t c = h.command(cable_cmd_t::MODE_TRACK, 40.0);
  c.winch_tension_n[3] = 10.0;   // below t_min = 20 N on a one-cable winch
  EXPECT_FALSE(h.gateway->offerCommand(c, h.now));
  EXPECT_NE(h.gateway->lastError().find("winch_tension_n[3]"), std::string::npos) << h.gateway->lastError();
  c = h.command(cable_cmd_t::MODE_TRACK, 40.0);
  c.winch_tension_n[0] = 4000.1;   // above 2 t_max on an upper drum
  EXPECT_FALSE(h.gateway->offerCommand(c, h.now));
  c = h.command(cable_cmd_t::MODE_TRACK, 40.0);
  c.winch_speed_ff_mps[1] = std::nan("");
  EXPECT_FALSE(h.gateway->offerCommand(c, h.now));
  h.cycle();
  h.cycle();
  for (const auto& d : h.drives) EXPECT_EQ(d.torqueActualPermille(), 320);   // still the 40 N
  EXPECT_EQ(h.gateway->counters().rejected_cmds, 3);
}

TEST(DriveGateway, SilentDriveQuickStopsAll) {
  Harness h(loadDefault());
  enable(h);
  h.silent[5] = true;   // no TPDO, no heartbeat
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(h.gateway->offerCommand(h.command(cable_cmd_t::MODE_HOLD, 40.0), h.now));
    EXPECT_FALSE(h.cycle());
  }
  EXPECT_EQ(h.gateway->latch(), Latch::kTpdoLost);
  cable_state_t s{};
  h.gateway->fillState(s);
  EXPECT_TRUE(s.fault[5] & cable_state_t::FAULT_COMMS);
  for (std::size_t w = 0; w < 5; ++w) EXPECT_EQ(h.drives[w].state(), cia402::State::kQuickStopActive);
  EXPECT_GE(h.gateway->counters().incomplete_cycles, 9);   // counted at the next cycle
}

TEST(DriveGateway, MissingHeartbeatQuickStopsAll) {
  Harness h(loadDefault());
  enable(h);
  // Node 3 keeps answering PDOs but its heartbeat producer stops (0x1017 = 0 by SDO).
  {
    std::atomic<bool> stop{false};
    std::thread t([&] { while (!stop) h.pumpDrives(2000); });
    canopen::SdoClient sdo(*h.master, 200);
    sdo.download(3, 0x1017, 0, 0, 2);
    stop = true;
    t.join();
  }
  for (int i = 0; i < 150 && h.gateway->latch() == Latch::kNone; ++i) {
    ASSERT_TRUE(h.gateway->offerCommand(h.command(cable_cmd_t::MODE_HOLD, 40.0), h.now));
    h.cycle();
  }
  EXPECT_EQ(h.gateway->latch(), Latch::kHeartbeat);
  EXPECT_NE(h.gateway->latchReason().find("node 3"), std::string::npos) << h.gateway->latchReason();
}

TEST(DriveGateway, StartupFailsNamingDriveAndObject) {
  const config::LcdrConfig c = loadDefault();
  // The drives say 2.5 N m in 0x6076; a config that claims 3 N m is refused.
  {
    config::LcdrConfig claims = c;
    claims.drives.rated_torque_nm = 3.0;
    Harness h(c);
    h.gateway = std::make_unique<DriveGateway>(claims, *h.master);
    try {
      h.startup();
      ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("node 1: rated torque 0x6076 = 2500"), std::string::npos) << e.what();
    }
  }
  // A drive that booted (its boot-up message is queued) but answers no SDO: timeout, and the
  // message carries the SDO abort code 0x05040000.
  {
    Harness h(c);
    h.silent[2] = true;
    try {
      h.startup();
      ADD_FAILURE() << "no error";
    } catch (const canopen::SdoError& e) {
      EXPECT_EQ(e.node, 3);
      EXPECT_EQ(e.abort_code, 0x05040000u);
      EXPECT_NE(std::string(e.what()).find("node 3 object 0x1000:00"), std::string::npos) << e.what();
    }
  }
  // A drive that refuses mode 10 aborts with 0x06090030 (value range), named in the message.
  {
    Harness h(c);
    h.startup();
    canopen::SdoClient sdo(*h.master, 100);
    std::atomic<bool> stop{false};
    std::thread t([&] { while (!stop) h.pumpDrives(2000); });
    try {
      sdo.download(4, 0x6060, 0, 8, 1);   // cyclic synchronous position: not supported
      ADD_FAILURE() << "no abort";
    } catch (const canopen::SdoError& e) {
      EXPECT_EQ(e.abort_code, 0x06090030u);
    }
    try {
      sdo.download(4, 0x1600, 1, 0x60410010, 4);   // remap while the RPDO is valid
      ADD_FAILURE() << "no abort";
    } catch (const canopen::SdoError& e) {
      EXPECT_EQ(e.abort_code, 0x08000022u);
    }
    stop = true;
    t.join();
  }
}

}  // namespace
}  // namespace lcdr::drive_gateway
