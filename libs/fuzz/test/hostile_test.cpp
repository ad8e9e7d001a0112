// The hostile traffic is what it says: every datagram either fails to decode as its channel's
// type, or decodes to a message the contract rejects. (If it ever produced a valid message, a
// flood test could not tell a robust stack from a lucky one.)
#include "lcdr/fuzz/hostile.h"

#include <gtest/gtest.h>

#include "lcdr/channels.h"
#include "lcdr/contract/messages.h"
#include "lcdr/control_mode_t.hpp"

namespace lcdr::fuzz {
namespace {

template <class Msg>
bool decodes(const std::vector<std::uint8_t>& b, Msg& m) {
  try {
    return m.decode(b.data(), 0, static_cast<int>(b.size())) >= 0;
  } catch (const std::exception&) {
    return false;
  }
}

TEST(HostileTraffic, NothingItSendsIsUsable) {
  const auto config = config::loadConfig(LCDR_DEFAULT_CONFIG);
  const contract::Bounds bounds = contract::boundsFor(config);
  HostileTraffic traffic(3);
  int decoded = 0, total = 0;
  for (int round = 0; round < 2000; ++round) {
    for (const std::string& channel : HostileTraffic::channels()) {
      const std::vector<std::uint8_t> b = traffic.next(channel);
      ++total;
      bool usable = false;
      if (channel == channels::CABLE_STATE) {
        cable_state_t m;
        if (decodes(b, m)) {
          ++decoded;
          const contract::CableStateCheck c = contract::checkCableState(m, bounds);
          usable = c.ok() && c.bad_winches != (1u << bounds.num_winches) - 1u;
        }
      } else if (channel == channels::POSE_ESTIMATE) {
        pose_estimate_t m;
        if (decodes(b, m)) {
          ++decoded;
          usable = contract::validatePoseEstimate(m, bounds).empty();
        }
      } else if (channel == channels::HEARTBEAT) {
        heartbeat_t m;
        if (decodes(b, m)) {
          ++decoded;
          usable = contract::validateHeartbeat(m).empty();
        }
      } else if (channel == channels::CONTROLLER_STATUS) {
        controller_status_t m;
        if (decodes(b, m)) {
          ++decoded;
          usable = contract::validateControllerStatus(m, bounds).empty();
        }
      } else if (channel == channels::PLANNER_STATUS) {
        planner_status_t m;
        if (decodes(b, m)) {
          ++decoded;
          usable = contract::validatePlannerStatus(m).empty();
        }
      } else if (channel == channels::TRAJECTORY) {
        trajectory_t m;
        trajectory::PiecewisePolynomial path;
        if (decodes(b, m)) {
          ++decoded;
          usable = contract::trajectoryFromMessage(m, bounds, path).empty();
        }
      } else if (channel == channels::CONTROL_MODE) {
        control_mode_t m;
        if (decodes(b, m)) {
          ++decoded;
          usable = m.mode >= control_mode_t::MODE_DISABLED && m.mode <= control_mode_t::MODE_TRACK;
        }
      }
      ASSERT_FALSE(usable) << channel << " round " << round;
    }
  }
  // All four kinds occur, and a fair share decodes (so the absurd-value path is exercised).
  for (std::int64_t c : traffic.counts()) EXPECT_GT(c, total / 8);
  EXPECT_GT(decoded, total / 10);
}

}  // namespace
}  // namespace lcdr::fuzz
