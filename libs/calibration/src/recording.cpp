#include <cmath>
#include <stdexcept>
#include <unordered_map>

#include "lcdr/cable_state_t.hpp"
#include "lcdr/calibration/calibration.h"
#include "lcdr/channels.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/runlog/log_reader.h"

namespace lcdr::calibration {

Recording readRecording(const std::string& log_path, const config::LcdrConfig& nominal) {
  const model::RobotModel model(nominal.robot);
  const int n_w = model.numWinches();
  Recording rec;
  std::unordered_map<std::int64_t, Eigen::Vector3d> estimates;   // by sensor_utime
  std::vector<cable_state_t> states;
  try {
    runlog::forEachEvent(log_path, [&](const lcm::LogEvent& event) {
      if (event.channel == channels::CABLE_STATE) {
        cable_state_t m;
        if (!runlog::decodeEvent(event, m)) return;
        ++rec.cable_states;
        states.push_back(std::move(m));
      } else if (event.channel == channels::POSE_ESTIMATE) {
        pose_estimate_t e;
        if (!runlog::decodeEvent(event, e) || e.health == pose_estimate_t::HEALTH_LOST) return;
        const Eigen::Vector3d p(e.position_m[0], e.position_m[1], e.position_m[2]);
        if (p.allFinite()) estimates[e.sensor_utime] = p;
      }
    });
  } catch (const runlog::LogError& e) {
    throw std::runtime_error(e.what());
  }

  Eigen::VectorXd offset_free(n_w);
  for (const cable_state_t& m : states) {
    if (m.actuator_mode != cable_state_t::ACT_HOLD && m.actuator_mode != cable_state_t::ACT_TRACK) {
      ++rec.not_tension_control;
      continue;
    }
    bool ok = m.num_winches == n_w;
    for (int w = 0; ok && w < n_w; ++w) {
      ok = m.fault[w] == 0 && std::isfinite(m.length_m[w]) && m.length_m[w] > 0.0 &&
           std::isfinite(m.tension_n[w]) && m.tension_n[w] >= 0.0;
    }
    if (!ok) {
      ++rec.faulty;
      continue;
    }
    Sample s;
    s.utime = m.utime;
    s.length_m = Eigen::Map<const Eigen::VectorXd>(m.length_m.data(), n_w);
    s.tension_n = Eigen::Map<const Eigen::VectorXd>(m.tension_n.data(), n_w);
    const auto it = estimates.find(m.utime);
    if (it != estimates.end()) {
      s.p_OM_guess = it->second;
      ++rec.estimates_used;
    } else {
      for (int w = 0; w < n_w; ++w) {
        offset_free[w] = s.length_m[w] - nominal.robot.winches[static_cast<std::size_t>(w)].length_offset_m;
      }
      const model::ForwardKinematics fk = model.forwardKinematics(offset_free);
      if (fk.status != model::FkStatus::kOk) {
        ++rec.no_pose;
        continue;
      }
      s.p_OM_guess = fk.p_OM;
    }
    rec.samples.push_back(std::move(s));
  }
  fillAccelerations(rec);
  return rec;
}

void fillAccelerations(Recording& rec) {
  // Accelerations: central differences of the initial poses over +- kAccelHalfWindowS
  // (zero where the window leaves the recording or spans a gap).
  const std::size_t n = rec.samples.size();
  const auto half_us = static_cast<std::int64_t>(kAccelHalfWindowS * 1e6);
  std::size_t lo = 0, hi = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t t = rec.samples[i].utime;
    while (lo < i && rec.samples[lo].utime < t - half_us) ++lo;
    while (hi + 1 < n && rec.samples[hi + 1].utime <= t + half_us) ++hi;
    const double h1 = 1e-6 * static_cast<double>(t - rec.samples[lo].utime);
    const double h2 = 1e-6 * static_cast<double>(rec.samples[hi].utime - t);
    if (h1 < 0.9 * kAccelHalfWindowS || h2 < 0.9 * kAccelHalfWindowS) continue;
    const Eigen::Vector3d& p0 = rec.samples[lo].p_OM_guess;
    const Eigen::Vector3d& p1 = rec.samples[i].p_OM_guess;
    const Eigen::Vector3d& p2 = rec.samples[hi].p_OM_guess;
    rec.samples[i].a_OM = 2.0 * ((p2 - p1) / h2 - (p1 - p0) / h1) / (h1 + h2);
  }
  if (n > 1) rec.duration_s = 1e-6 * static_cast<double>(rec.samples.back().utime - rec.samples.front().utime);
}

}  // namespace lcdr::calibration
