#include "lcdr/fuzz/hostile.h"

#include <limits>
#include <stdexcept>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/run_marker_t.hpp"
#include "lcdr/sim_disturbance_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/trajectory_t.hpp"

namespace lcdr::fuzz {
namespace {

template <class Msg>
std::vector<std::uint8_t> encode(const Msg& msg) {
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  if (msg.encode(buf.data(), 0, static_cast<int>(buf.size())) < 0) throw std::logic_error("encode failed");
  return buf;
}

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

}  // namespace

const char* toString(Kind kind) {
  switch (kind) {
    case Kind::kRandomBytes: return "random bytes";
    case Kind::kTruncated: return "truncated";
    case Kind::kOtherType: return "other type";
    case Kind::kAbsurd: return "absurd values";
  }
  return "unknown";
}

HostileTraffic::HostileTraffic(std::uint64_t seed) : rng_(seed) {}

const std::vector<std::string>& HostileTraffic::channels() {
  static const std::vector<std::string> all = {
      channels::CABLE_STATE,    channels::CABLE_CMD,       channels::POSE_ESTIMATE, channels::TRAJECTORY,
      channels::MISSION_REQUEST, channels::PLANNER_STATUS, channels::CONTROL_MODE,  channels::CONTROLLER_STATUS,
      channels::SIM_TRUTH,      channels::SIM_DISTURBANCE, channels::HEARTBEAT,     channels::RUN_MARKER};
  return all;
}

double HostileTraffic::absurdNumber() {
  static constexpr double kValues[] = {kNan, kInf, -kInf, 1e300, -1e300, 1e9, -1e9, 0.0, -1.0};
  return kValues[rng_() % (sizeof kValues / sizeof kValues[0])];
}

std::int64_t HostileTraffic::absurdTime() {
  static constexpr std::int64_t kValues[] = {1'500'000'000'000'000'000, std::numeric_limits<std::int64_t>::max(),
                                             -1, std::numeric_limits<std::int64_t>::min(), 9'000'000'000'000};
  return kValues[rng_() % (sizeof kValues / sizeof kValues[0])];
}

std::string HostileTraffic::absurdText() {
  static const char* const kValues[] = {
      "ok\"\n set output '/tmp/pwned'\n plot 1 #", "</script><b>", "| table | break |", "$(reboot)`id`",
      "\x01\x02\x7f\xff\xfe", "controller\nsim", ""};
  std::string s = kValues[rng_() % (sizeof kValues / sizeof kValues[0])];
  if (rng_() % 4 == 0) s += std::string(5000, 'x');
  return s;
}

std::vector<std::uint8_t> HostileTraffic::absurd(const std::string& channel) {
  const int variant = static_cast<int>(rng_() % 4);
  if (channel == channels::CABLE_STATE) {
    cable_state_t m{};
    m.utime = variant == 0 ? absurdTime() : 1000 * static_cast<std::int64_t>(rng_() % 100000);
    m.source = variant == 1 ? 42 : cable_state_t::SOURCE_SIMULATOR;
    m.actuator_mode = cable_state_t::ACT_TRACK;
    m.num_winches = static_cast<std::int16_t>(variant == 2 ? 100 : 6);
    const std::size_t n = static_cast<std::size_t>(m.num_winches);
    m.length_m.assign(n, absurdNumber());
    m.speed_mps.assign(n, absurdNumber());
    m.tension_n.assign(n, absurdNumber());
    m.setpoint_tension_n.assign(n, absurdNumber());
    m.fault.assign(n, variant == 3 ? 1 << 20 : 0);
    m.drive_state.assign(n, static_cast<std::int8_t>(variant == 3 ? 99 : 0));
    // Make sure it is never a plausible sample: every reading absurd.
    for (std::size_t w = 0; w < n; ++w) m.length_m[w] = (w % 2 == 0) ? kNan : -5.0;
    return encode(m);
  }
  if (channel == channels::CABLE_CMD) {
    cable_cmd_t m{};
    m.utime = m.sensor_utime = absurdTime();
    m.mode = static_cast<std::int8_t>(variant == 0 ? 7 : cable_cmd_t::MODE_TRACK);
    m.num_cables = static_cast<std::int16_t>(variant == 1 ? 3 : 9);
    m.cable_tension_n.assign(static_cast<std::size_t>(m.num_cables), variant == 2 ? -50.0 : kNan);
    m.num_winches = 6;
    m.winch_tension_n.assign(6, kInf);
    m.winch_speed_ff_mps.assign(6, 1e9);
    m.winch_accel_ff_mps2.assign(6, kNan);
    m.solve_status = static_cast<std::int8_t>(variant == 3 ? 9 : 0);
    return encode(m);
  }
  if (channel == channels::POSE_ESTIMATE) {
    pose_estimate_t m{};
    m.utime = m.sensor_utime = variant == 0 ? absurdTime() : 1000 * static_cast<std::int64_t>(rng_() % 100000);
    m.position_m[0] = variant == 1 ? 1e9 : absurdNumber();
    m.position_m[1] = 0.0;
    m.position_m[2] = variant == 2 ? -1e300 : -0.4;
    if (variant == 3) m.position_m[0] = kNan;
    m.velocity_mps[0] = variant == 0 ? kInf : absurdNumber();   // never a plausible estimate
    m.health = static_cast<std::int8_t>(variant == 2 ? 9 : 0);
    m.excluded_winch = static_cast<std::int8_t>(variant == 3 ? 99 : -1);
    m.num_winches = static_cast<std::int16_t>(variant == 1 ? 7 : 6);
    m.residual_m.assign(static_cast<std::size_t>(m.num_winches), absurdNumber());
    return encode(m);
  }
  if (channel == channels::TRAJECTORY) {
    trajectory_t m{};
    m.utime = absurdTime();
    m.trajectory_id = variant == 0 ? -3 : 1'000'000'000 + static_cast<std::int64_t>(rng_() % 1000);
    m.start_utime = absurdTime();
    m.num_segments = static_cast<std::int16_t>(variant == 1 ? 0 : 1 + rng_() % 3);
    m.segments.resize(static_cast<std::size_t>(m.num_segments));
    for (auto& seg : m.segments) {
      seg.duration_s = variant == 2 ? -1.0 : 1.0;
      for (auto& axis : seg.coeffs) {
        for (double& c : axis) c = absurdNumber();
      }
      seg.coeffs[0][0] = variant == 3 ? 50.0 : kNan;   // far outside the box, or not a number
    }
    return encode(m);
  }
  if (channel == channels::MISSION_REQUEST) {
    mission_request_t m{};
    m.utime = absurdTime();
    m.request_id = static_cast<std::int64_t>(rng_());
    m.kind = static_cast<std::int8_t>(variant == 0 ? 0 : (variant == 1 ? 99 : mission_request_t::KIND_MOVE_TO));
    for (int i = 0; i < 3; ++i) m.target_m[i] = m.center_m[i] = kNan;
    m.radius_m = absurdNumber();
    m.duration_s = kNan;
    m.max_speed_mps = kNan;
    m.num_waypoints = 0;
    return encode(m);
  }
  if (channel == channels::PLANNER_STATUS) {
    planner_status_t m{};
    m.utime = absurdTime();
    m.request_id = variant == 0 ? -1 : 5;
    m.status = static_cast<std::int8_t>(variant == 1 ? 17 : planner_status_t::STATUS_ACTIVE);
    m.reason = absurdText();
    m.progress = variant == 2 ? 7.0 : kNan;
    return encode(m);
  }
  if (channel == channels::CONTROL_MODE) {
    control_mode_t m{};
    m.utime = absurdTime();
    m.mode = static_cast<std::int8_t>(3 + rng_() % 100);   // never a real mode
    m.reason = absurdText();
    return encode(m);
  }
  if (channel == channels::CONTROLLER_STATUS) {
    controller_status_t m{};
    m.utime = m.sensor_utime = absurdTime();
    m.mode = static_cast<std::int8_t>(variant == 0 ? 5 : 2);
    m.mode_reason = absurdText();
    m.solve_status = static_cast<std::int8_t>(variant == 1 ? 9 : 0);
    m.desired_position_m[0] = absurdNumber();
    m.estimated_position_m[0] = variant == 2 ? 1e9 : kNan;
    m.min_tension_n = absurdNumber();
    m.max_tension_n = variant == 3 ? 1e12 : kNan;
    return encode(m);
  }
  if (channel == channels::SIM_TRUTH) {
    sim_truth_t m{};
    m.utime = absurdTime();
    m.position_m[0] = absurdNumber();
    m.num_cables = static_cast<std::int16_t>(variant == 0 ? 200 : 9);
    m.tension_n.assign(static_cast<std::size_t>(m.num_cables), absurdNumber());
    m.external_force_n[0] = kNan;
    return encode(m);
  }
  if (channel == channels::SIM_DISTURBANCE) {
    sim_disturbance_t m{};
    m.utime = absurdTime();
    m.start_utime = absurdTime();
    m.duration_s = variant == 0 ? kInf : 1.0;
    for (int i = 0; i < 3; ++i) m.force_n[i] = variant == 1 ? 1e12 : kNan;   // never a usable force
    m.torque_nm[0] = kNan;
    m.clear = false;
    return encode(m);
  }
  if (channel == channels::HEARTBEAT) {
    heartbeat_t m{};
    m.utime = absurdTime();
    m.name = variant == 0 ? std::string("controller") : absurdText();
    m.pid = variant == 0 ? -static_cast<std::int32_t>(rng_() % 1000) : 0;
    m.state = static_cast<std::int8_t>(variant == 1 ? 1 : 40 + rng_() % 50);
    m.num_counters = 0;
    m.last_error = absurdText();
    m.host = absurdText();
    return encode(m);
  }
  if (channel == channels::RUN_MARKER) {
    run_marker_t m{};
    m.utime = absurdTime();
    m.event = static_cast<std::int8_t>(variant == 0 ? 9 : run_marker_t::EVENT_WINDOW);
    m.scenario = absurdText() + "\"injected";
    m.cable_model = absurdText();
    m.request_id = -7;
    m.window_start_utime = absurdTime();
    m.window_end_utime = -absurdTime();
    m.has_disturbance = true;
    m.disturbance_utime = absurdTime();
    return encode(m);
  }
  throw std::invalid_argument("unknown channel " + channel);
}

std::vector<std::uint8_t> HostileTraffic::next(const std::string& channel, Kind* kind_out) {
  const Kind kind = static_cast<Kind>(rng_() % kNumKinds);
  ++counts_[static_cast<std::size_t>(kind)];
  if (kind_out != nullptr) *kind_out = kind;
  switch (kind) {
    case Kind::kRandomBytes: {
      std::vector<std::uint8_t> b(rng_() % 600);
      for (auto& x : b) x = static_cast<std::uint8_t>(rng_());
      return b;
    }
    case Kind::kTruncated: {
      std::vector<std::uint8_t> b = absurd(channel);
      if (b.size() > 9) b.resize(8 + rng_() % (b.size() - 9));
      return b;
    }
    case Kind::kOtherType: {
      const auto& all = channels();
      std::size_t i = rng_() % all.size();
      if (all[i] == channel) i = (i + 1) % all.size();
      return absurd(all[i]);
    }
    case Kind::kAbsurd:
      return absurd(channel);
  }
  return {};
}

}  // namespace lcdr::fuzz
