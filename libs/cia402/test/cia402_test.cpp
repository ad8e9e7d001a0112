// The CiA 402 state machine: every transition of Figure 25 on the drive side, statusword
// decoding with the 0x4F/0x6F masks, and the master driving a drive (enable sequence, quick
// stop, never enabling a faulted drive, fault reset on a rising edge of bit 7).
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "lcdr/cia402/cia402.h"

namespace lcdr::cia402 {
namespace {

// Puts a fresh drive into `s` along the standard paths.
DriveStateMachine driveIn(State s) {
  DriveStateMachine d;
  if (s == State::kNotReadyToSwitchOn) return d;
  d.initialise();
  const auto go = [&](std::uint16_t c) { d.applyControlword(c); };
  switch (s) {
    case State::kSwitchOnDisabled: break;
    case State::kReadyToSwitchOn: go(cw::kShutdown); break;
    case State::kSwitchedOn: go(cw::kShutdown); go(cw::kSwitchOn); break;
    case State::kOperationEnabled: go(cw::kShutdown); go(cw::kSwitchOn); go(cw::kEnableOperation); break;
    case State::kQuickStopActive:
      go(cw::kShutdown); go(cw::kSwitchOn); go(cw::kEnableOperation); go(cw::kQuickStop); break;
    case State::kFaultReactionActive: d.raiseFault(0x2310); break;
    case State::kFault: d.raiseFault(0x2310); d.complete(); break;
    default: break;
  }
  EXPECT_EQ(d.state(), s) << toString(s);
  return d;
}

struct Transition {
  State from;
  std::uint16_t controlword;
  State to;
  int number;
};

TEST(Cia402Drive, EveryControlwordTransitionOfFigure25) {
  const std::vector<Transition> table = {
      {State::kSwitchOnDisabled, cw::kShutdown, State::kReadyToSwitchOn, 2},
      {State::kReadyToSwitchOn, cw::kSwitchOn, State::kSwitchedOn, 3},
      {State::kReadyToSwitchOn, cw::kEnableOperation, State::kOperationEnabled, 4},   // 3 + 4
      {State::kSwitchedOn, cw::kEnableOperation, State::kOperationEnabled, 4},
      {State::kOperationEnabled, cw::kDisableOperation, State::kSwitchedOn, 5},
      {State::kSwitchedOn, cw::kShutdown, State::kReadyToSwitchOn, 6},
      {State::kReadyToSwitchOn, cw::kDisableVoltage, State::kSwitchOnDisabled, 7},
      {State::kReadyToSwitchOn, cw::kQuickStop, State::kSwitchOnDisabled, 7},
      {State::kOperationEnabled, cw::kShutdown, State::kReadyToSwitchOn, 8},
      {State::kOperationEnabled, cw::kDisableVoltage, State::kSwitchOnDisabled, 9},
      {State::kSwitchedOn, cw::kDisableVoltage, State::kSwitchOnDisabled, 10},
      {State::kSwitchedOn, cw::kQuickStop, State::kSwitchOnDisabled, 10},
      {State::kOperationEnabled, cw::kQuickStop, State::kQuickStopActive, 11},
      {State::kQuickStopActive, cw::kDisableVoltage, State::kSwitchOnDisabled, 12},
      {State::kQuickStopActive, cw::kEnableOperation, State::kOperationEnabled, 16},
      // Commands that do not apply leave the state alone.
      {State::kSwitchOnDisabled, cw::kSwitchOn, State::kSwitchOnDisabled, 0},
      {State::kSwitchOnDisabled, cw::kEnableOperation, State::kSwitchOnDisabled, 0},   // no skipping ahead
      {State::kReadyToSwitchOn, cw::kShutdown, State::kReadyToSwitchOn, 0},
      {State::kQuickStopActive, cw::kQuickStop, State::kQuickStopActive, 0},
      {State::kQuickStopActive, cw::kShutdown, State::kQuickStopActive, 0},
      {State::kFault, cw::kEnableOperation, State::kFault, 0},
      {State::kFault, cw::kShutdown, State::kFault, 0},
      {State::kFaultReactionActive, cw::kFaultReset, State::kFaultReactionActive, 0},
      {State::kNotReadyToSwitchOn, cw::kShutdown, State::kNotReadyToSwitchOn, 0},
  };
  for (const Transition& t : table) {
    DriveStateMachine d = driveIn(t.from);
    EXPECT_EQ(d.applyControlword(t.controlword), t.number)
        << toString(t.from) << " + 0x" << std::hex << t.controlword;
    EXPECT_EQ(d.state(), t.to) << toString(t.from) << " + 0x" << std::hex << t.controlword;
  }
}

TEST(Cia402Drive, AutomaticTransitionsFaultsAndFaultReset) {
  DriveStateMachine d;
  EXPECT_EQ(d.state(), State::kNotReadyToSwitchOn);   // 0
  d.initialise();                                     // 1
  EXPECT_EQ(d.state(), State::kSwitchOnDisabled);
  // 13 from every state that is not already a fault state, then 14.
  for (State s : {State::kSwitchOnDisabled, State::kReadyToSwitchOn, State::kSwitchedOn, State::kOperationEnabled,
                  State::kQuickStopActive}) {
    DriveStateMachine x = driveIn(s);
    x.raiseFault(0x5530);
    EXPECT_EQ(x.state(), State::kFaultReactionActive) << toString(s);
    EXPECT_FALSE(x.torqueEnabled());
    EXPECT_EQ(x.complete(), 14);
    EXPECT_EQ(x.state(), State::kFault);
    EXPECT_EQ(x.errorCode(), 0x5530);
  }
  // 15 needs a rising edge of bit 7: holding 0x80 does not repeat it.
  DriveStateMachine f = driveIn(State::kFault);
  f.applyControlword(cw::kFaultReset);   // edge from 0 (initial)
  EXPECT_EQ(f.state(), State::kSwitchOnDisabled);
  EXPECT_EQ(f.errorCode(), 0);
  DriveStateMachine g = driveIn(State::kFault);
  g.raiseFault(0x2310, true);   // the cause is still there
  EXPECT_EQ(g.applyControlword(cw::kFaultReset), 0);
  EXPECT_EQ(g.state(), State::kFault);
  g.clearFaultCause();
  EXPECT_EQ(g.applyControlword(cw::kFaultReset), 0);   // bit 7 still 1: no edge
  EXPECT_EQ(g.applyControlword(cw::kDisableVoltage), 0);
  EXPECT_EQ(g.applyControlword(cw::kFaultReset), 15);
  EXPECT_EQ(g.state(), State::kSwitchOnDisabled);
}

TEST(Cia402Statusword, DecodesTheMaskPatternsAndRoundTrips) {
  State s;
  const std::vector<std::pair<std::uint16_t, State>> cases = {
      {0x0000, State::kNotReadyToSwitchOn}, {0x0040, State::kSwitchOnDisabled}, {0x0250, State::kSwitchOnDisabled},
      {0x0021, State::kReadyToSwitchOn},    {0x0231, State::kReadyToSwitchOn},  {0x0023, State::kSwitchedOn},
      {0x0027, State::kOperationEnabled},   {0x0637, State::kOperationEnabled}, {0x0007, State::kQuickStopActive},
      {0x0217, State::kQuickStopActive},    {0x000F, State::kFaultReactionActive}, {0x0008, State::kFault},
      {0x0228, State::kFault},              {0x00A8, State::kFault}};
  for (const auto& [word, state] : cases) {
    ASSERT_TRUE(decodeStatusword(word, s)) << std::hex << word;
    EXPECT_EQ(s, state) << std::hex << word;
  }
  EXPECT_FALSE(decodeStatusword(0x0001, s));
  EXPECT_FALSE(decodeStatusword(0x0061, s));   // ready + switch on disabled: no state
  for (State st : {State::kNotReadyToSwitchOn, State::kSwitchOnDisabled, State::kReadyToSwitchOn, State::kSwitchedOn,
                   State::kOperationEnabled, State::kQuickStopActive, State::kFaultReactionActive, State::kFault}) {
    DriveStateMachine d = driveIn(st);
    d.setTargetReached(true);
    ASSERT_TRUE(decodeStatusword(d.statusword(), s));
    EXPECT_EQ(s, st) << toString(st);
    EXPECT_TRUE(d.statusword() & sw::kBitRemote);
  }
}

TEST(Cia402Master, EnableSequenceTakesThreeCyclesAndQuickStopHolds) {
  DriveStateMachine d = driveIn(State::kSwitchOnDisabled);
  DriveMaster m;
  std::vector<std::uint16_t> sent;
  for (int i = 0; i < 5 && d.state() != State::kOperationEnabled; ++i) {
    sent.push_back(m.next(d.state(), Target::kEnabled, false));
    d.applyControlword(sent.back());
  }
  EXPECT_EQ(sent, (std::vector<std::uint16_t>{0x06, 0x07, 0x0F}));
  EXPECT_TRUE(d.torqueEnabled());
  EXPECT_EQ(m.next(d.state(), Target::kEnabled, false), 0x0F);   // stays
  d.applyControlword(m.next(d.state(), Target::kQuickStop, false));
  EXPECT_EQ(d.state(), State::kQuickStopActive);
  // Quick stop is latched by the master: asked to enable again it goes through switch on
  // disabled and the whole sequence, not transition 16.
  d.applyControlword(m.next(d.state(), Target::kQuickStop, false));
  EXPECT_EQ(d.state(), State::kQuickStopActive);
  d.applyControlword(m.next(d.state(), Target::kEnabled, false));
  EXPECT_EQ(d.state(), State::kSwitchOnDisabled);
  // Quick stop from switched on ends in switch on disabled (transition 10).
  DriveStateMachine e = driveIn(State::kSwitchedOn);
  e.applyControlword(m.next(e.state(), Target::kQuickStop, false));
  EXPECT_EQ(e.state(), State::kSwitchOnDisabled);
}

TEST(Cia402Master, NeverEnablesAFaultedDriveAndResetsOnlyWhenAllowed) {
  DriveStateMachine d = driveIn(State::kFault);
  DriveMaster m;
  for (int i = 0; i < 10; ++i) {
    const std::uint16_t c = m.next(d.state(), Target::kEnabled, true);
    EXPECT_EQ(c & 0x0F, 0) << "enable bits sent to a faulted drive";
    EXPECT_EQ(c & cw::kBitFaultReset, 0) << "reset without the disabled target";
    d.applyControlword(c);
    EXPECT_EQ(d.state(), State::kFault);
  }
  for (int i = 0; i < 10; ++i) d.applyControlword(m.next(d.state(), Target::kDisabled, false));
  EXPECT_EQ(d.state(), State::kFault);
  // Allowed: 0x80 (edge), drive in switch on disabled, then the enable sequence.
  d.applyControlword(m.next(d.state(), Target::kDisabled, true));
  EXPECT_EQ(d.state(), State::kSwitchOnDisabled);
  for (int i = 0; i < 3; ++i) d.applyControlword(m.next(d.state(), Target::kEnabled, true));
  EXPECT_EQ(d.state(), State::kOperationEnabled);
}

TEST(Cia402Master, RandomCommandsNeverReachOperationEnabledFromFaultWithoutReset) {
  // Random targets against a drive that faults at random: the drive is never enabled
  // between a fault and a fault reset sent by the master.
  std::mt19937 rng(7);
  DriveStateMachine d = driveIn(State::kSwitchOnDisabled);
  DriveMaster m;
  bool faulted = false;
  for (int i = 0; i < 20000; ++i) {
    if (rng() % 50 == 0) {
      d.raiseFault(0x2310);
      faulted = true;
    }
    d.complete();
    const Target t = static_cast<Target>(rng() % 3);
    const bool allow = rng() % 4 == 0;
    const std::uint16_t c = m.next(d.state(), t, allow);
    if (c & cw::kBitFaultReset) faulted = false;
    d.applyControlword(c);
    if (faulted) {
      ASSERT_NE(d.state(), State::kOperationEnabled) << "step " << i;
    }
  }
}

}  // namespace
}  // namespace lcdr::cia402
