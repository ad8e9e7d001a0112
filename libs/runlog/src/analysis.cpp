#include "lcdr/runlog/analysis.h"

#include <algorithm>
#include <filesystem>
#include <map>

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

namespace lcdr::runlog {
namespace {

Eigen::Vector3d vec3(const double* v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

// Decodes `event` as Msg, accounts for it, and hands it to `fn` if it decoded.
template <class Msg, class Fn>
void take(const lcm::LogEvent& event, ChannelAccounting& accounting, Msg& msg, Fn&& fn) {
  const bool ok = decodeEvent(event, msg);
  accounting.add(event, ok, ok ? msg.seq : 0);
  if (ok) fn(msg);
}

}  // namespace

std::vector<scenario::StepRecord> Analysis::stepRecords() const {
  std::vector<scenario::StepRecord> out;
  out.reserve(steps.size());
  for (const Step& s : steps) {
    scenario::StepRecord r;
    r.utime = s.utime;
    r.p_true = s.p_true;
    r.p_desired = s.p_desired;
    r.p_estimated = s.p_controller;
    r.has_truth = s.has_truth;
    r.has_status = s.has_status;
    if (s.has_truth) {
      r.min_tension_n = *std::min_element(s.tension_true_n.begin(), s.tension_true_n.end());
      r.max_tension_n = *std::max_element(s.tension_true_n.begin(), s.tension_true_n.end());
    }
    out.push_back(r);
  }
  return out;
}

Analysis analyzeLog(const std::string& path) {
  Analysis a;
  a.log_path = path;
  a.scenario = std::filesystem::path(path).stem().string();
  ChannelAccounting accounting;
  std::map<std::int64_t, Step> steps;
  std::optional<run_marker_t> marker;          // the last WINDOW or END marker
  std::optional<std::int64_t> accepted_trajectory;
  std::map<std::int64_t, trajectory_t> trajectories;
  std::optional<std::int64_t> last_disturbance;
  std::int64_t first_state_utime = -1, last_state_utime = -1, first_state_ts = 0, last_state_ts = 0;
  std::int64_t missed = 0;
  std::int64_t cmd_before_state = 0;   // a CABLE_CMD recorded before the CABLE_STATE it answers

  cable_state_t state;
  cable_cmd_t cmd;
  sim_truth_t truth;
  pose_estimate_t estimate;
  controller_status_t status;
  planner_status_t planner;
  trajectory_t traj;
  sim_disturbance_t disturbance;
  heartbeat_t heartbeat;
  run_marker_t run_marker;
  mission_request_t mission;
  control_mode_t mode;

  a.events = forEachEvent(path, [&](const lcm::LogEvent& e) {
    const std::string& ch = e.channel;
    if (ch == channels::CABLE_STATE) {
      take(e, accounting, state, [&](const cable_state_t& m) {
        Step& s = steps[m.utime];
        s.utime = m.utime;
        s.has_state = true;
        s.state_log_us = e.timestamp;
        if (first_state_utime < 0) {
          first_state_utime = m.utime;
          first_state_ts = e.timestamp;
        }
        last_state_utime = std::max(last_state_utime, m.utime);
        last_state_ts = e.timestamp;
        missed = m.missed_deadlines;
      });
    } else if (ch == channels::CABLE_CMD) {
      take(e, accounting, cmd, [&](const cable_cmd_t& m) {
        Step& s = steps[m.sensor_utime];
        s.utime = m.sensor_utime;
        if (!s.has_cmd) {   // the first answer to a sample is the loop's
          s.cmd_log_us = e.timestamp;
          if (s.has_state) {
            a.latencies_us.push_back(static_cast<double>(e.timestamp - s.state_log_us));
          } else {
            ++cmd_before_state;
          }
        }
        s.has_cmd = true;
        for (int i = 0; i < 9 && i < m.num_cables; ++i) s.tension_cmd_n[i] = m.cable_tension_n[i];
      });
    } else if (ch == channels::SIM_TRUTH) {
      take(e, accounting, truth, [&](const sim_truth_t& m) {
        Step& s = steps[m.utime];
        s.utime = m.utime;
        s.has_truth = true;
        s.p_true = vec3(m.position_m);
        for (int i = 0; i < 9 && i < m.num_cables; ++i) s.tension_true_n[i] = m.tension_n[i];
        s.external_force_n = vec3(m.external_force_n);
      });
    } else if (ch == channels::POSE_ESTIMATE) {
      take(e, accounting, estimate, [&](const pose_estimate_t& m) {
        Step& s = steps[m.sensor_utime];
        s.utime = m.sensor_utime;
        s.has_estimate = true;
        s.p_estimate = vec3(m.position_m);
        s.estimate_health = m.health;
      });
    } else if (ch == channels::CONTROLLER_STATUS) {
      take(e, accounting, status, [&](const controller_status_t& m) {
        Step& s = steps[m.sensor_utime];
        s.utime = m.sensor_utime;
        s.has_status = true;
        s.p_desired = vec3(m.desired_position_m);
        s.p_controller = vec3(m.estimated_position_m);
        s.mode = m.mode;
      });
    } else if (ch == channels::PLANNER_STATUS) {
      take(e, accounting, planner, [&](const planner_status_t& m) {
        if (!accepted_trajectory && m.status == planner_status_t::STATUS_ACCEPTED && m.active_trajectory_id > 0)
          accepted_trajectory = m.active_trajectory_id;
      });
    } else if (ch == channels::TRAJECTORY) {
      take(e, accounting, traj, [&](const trajectory_t& m) { trajectories.emplace(m.trajectory_id, m); });
    } else if (ch == channels::SIM_DISTURBANCE) {
      take(e, accounting, disturbance, [&](const sim_disturbance_t& m) {
        if (m.clear) {
          last_disturbance.reset();
        } else {
          last_disturbance = m.start_utime;
        }
      });
    } else if (ch == channels::RUN_MARKER) {
      take(e, accounting, run_marker, [&](const run_marker_t& m) {
        if (m.event != run_marker_t::EVENT_START) marker = m;
        if (!m.scenario.empty()) a.scenario = m.scenario;
      });
    } else if (ch == channels::HEARTBEAT) {
      const bool ok = decodeEvent(e, heartbeat);
      accounting.add(e, ok, ok ? heartbeat.seq : 0, ok ? heartbeat.name + "/" + std::to_string(heartbeat.pid) : "");
    } else if (ch == channels::MISSION_REQUEST) {
      take(e, accounting, mission, [](const mission_request_t&) {});
    } else if (ch == channels::CONTROL_MODE) {
      take(e, accounting, mode, [](const control_mode_t&) {});
    } else {
      accounting.addOther(e);   // not a project channel (e.g. LCM_SELF_TEST): counted only
    }
  });

  a.channels = accounting.stats();
  a.steps.reserve(steps.size());
  for (auto& kv : steps) a.steps.push_back(kv.second);

  if (marker) {
    a.has_marker = true;
    a.window_start_utime = marker->window_start_utime;
    a.window_end_utime = marker->window_end_utime;
    if (marker->has_disturbance) a.disturbance_utime = marker->disturbance_utime;
    a.notes.push_back("metrics window from the run's RUN_MARKER");
  } else if (accepted_trajectory && trajectories.count(*accepted_trajectory)) {
    const trajectory_t& t = trajectories.at(*accepted_trajectory);
    double duration = 0.0;
    for (const auto& seg : t.segments) duration += seg.duration_s;
    a.window_start_utime = t.start_utime;
    a.window_end_utime = t.start_utime + static_cast<std::int64_t>(duration * 1e6);
    if (last_disturbance) {
      a.disturbance_utime = last_disturbance;
      if (!a.steps.empty()) a.window_end_utime = a.steps.back().utime;
    }
    a.notes.push_back("no RUN_MARKER: metrics window = the first accepted trajectory (" +
                      std::to_string(*accepted_trajectory) + ")" +
                      (last_disturbance ? " to the end of the log (disturbance run)" : ""));
  } else if (!a.steps.empty()) {
    a.window_start_utime = a.steps.front().utime;
    a.window_end_utime = a.steps.back().utime;
    if (last_disturbance) a.disturbance_utime = last_disturbance;
    a.notes.push_back("no RUN_MARKER and no accepted mission: metrics over the whole log");
  }

  if (a.window_start_utime) {
    a.metrics = scenario::computeMetrics(a.stepRecords(), *a.window_start_utime, *a.window_end_utime,
                                         a.disturbance_utime);
  }
  a.metrics.loop_latency_us_p50 = scenario::percentile(a.latencies_us, 50);
  a.metrics.loop_latency_us_p99 = scenario::percentile(a.latencies_us, 99);
  a.metrics.latency_samples = static_cast<int>(a.latencies_us.size());
  a.metrics.missed_deadlines = missed;
  const double wall = (last_state_ts - first_state_ts) * 1e-6;
  a.metrics.sim_realtime_factor = wall > 0 ? (last_state_utime - first_state_utime) * 1e-6 / wall : 0.0;
  if (cmd_before_state > 0)
    a.notes.push_back(std::to_string(cmd_before_state) +
                      " CABLE_CMD were recorded before the CABLE_STATE they answer: the recorder (or the kernel's "
                      "packet delivery) was starved, e.g. by processes at a real-time priority above it; the latency "
                      "figures are not reliable");
  const std::int64_t lost = accounting.totalLost();
  a.metrics.lost_messages = lost;
  if (lost > 0) a.notes.push_back(std::to_string(lost) + " messages were sent but not recorded (seq gaps)");
  return a;
}

}  // namespace lcdr::runlog
