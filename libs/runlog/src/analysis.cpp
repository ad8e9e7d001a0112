#include "lcdr/runlog/analysis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/control_mode_t.hpp"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/contract/messages.h"
#include "lcdr/pose_estimate_t.hpp"
#include "lcdr/run_marker_t.hpp"
#include "lcdr/sim_disturbance_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/trajectory/piecewise_polynomial.h"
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

// A string from the bus, cut to kMaxBusString bytes, control characters (a newline, a
// terminal escape) as '?': safe to print on stderr. Files escape it further.
std::string cut(const std::string& s) {
  std::string out = s.size() > kMaxBusString ? s.substr(0, kMaxBusString) + "..." : s;
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) c = '?';
  return out;
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string secs(std::int64_t utime) { return fmt("%.3f s", utime * 1e-6); }

const char* modeName(int mode) {
  switch (mode) {
    case controller_status_t::MODE_DISABLED: return "DISABLED";
    case controller_status_t::MODE_HOLD: return "HOLD";
    case controller_status_t::MODE_TRACK: return "TRACK";
    default: return "?";
  }
}

const char* healthName(int health) {
  switch (health) {
    case pose_estimate_t::HEALTH_OK: return "OK";
    case pose_estimate_t::HEALTH_DEGRADED: return "DEGRADED";
    case pose_estimate_t::HEALTH_LOST: return "LOST";
    default: return "?";
  }
}


bool plausibleMarker(const run_marker_t& m) {
  if (m.event != run_marker_t::EVENT_START && m.event != run_marker_t::EVENT_WINDOW &&
      m.event != run_marker_t::EVENT_END)
    return false;
  if (!validScenarioName(m.scenario) || m.request_id < 0) return false;
  if (m.event == run_marker_t::EVENT_START) return true;
  constexpr std::int64_t kDay = 86'400'000'000;
  return m.window_start_utime >= 0 && m.window_end_utime >= m.window_start_utime &&
         m.window_end_utime - m.window_start_utime <= kDay &&
         (!m.has_disturbance || (m.disturbance_utime >= 0 && m.disturbance_utime <= m.window_end_utime + kDay));
}

class Faults {
 public:
  void add(std::int64_t utime, const std::string& process, const std::string& reason) {
    ++total_;
    if (list_.size() < scenario::kMaxFaults) list_.push_back({utime, cut(process), cut(reason)});
  }
  std::vector<scenario::FaultEvent> list() const {
    std::vector<scenario::FaultEvent> out = list_;
    std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.utime < b.utime; });
    return out;
  }
  std::int64_t total() const { return total_; }

 private:
  std::vector<scenario::FaultEvent> list_;
  std::int64_t total_ = 0;
};

}  // namespace

bool validScenarioName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
           c == '-';
  });
}

std::vector<scenario::StepRecord> Analysis::stepRecords() const {
  std::vector<scenario::StepRecord> out;
  out.reserve(steps.size());
  for (const Step& s : steps) {
    scenario::StepRecord r;
    r.utime = s.utime;
    r.p_true = s.p_true;
    r.p_desired = s.p_path;
    r.p_estimated = s.p_controller;
    r.has_truth = s.has_truth;
    r.has_path = s.has_path;
    r.has_estimated = s.has_status;
    if (s.has_truth) {
      r.min_tension_n = *std::min_element(s.tension_true_n.begin(), s.tension_true_n.end());
      r.max_tension_n = *std::max_element(s.tension_true_n.begin(), s.tension_true_n.end());
    }
    out.push_back(r);
  }
  return out;
}

Analysis analyzeLog(const std::string& log_path, const AnalysisOptions& options) {
  const std::string& path_of_log = log_path;
  Analysis a;
  a.log_path = path_of_log;
  a.scenario = std::filesystem::path(path_of_log).stem().string();
  ChannelAccounting accounting;
  std::map<std::int64_t, Step> steps;
  std::vector<run_marker_t> markers;          // the plausible ones, in log order
  std::optional<run_marker_t> marker;         // the run's last WINDOW or END marker
  std::optional<std::int64_t> end_marker_utime;
  std::int64_t rejected_markers = 0, rejected_status = 0, rejected_heartbeats = 0, rejected_truth = 0;
  std::map<std::int64_t, std::int64_t> accepted_for_request;   // request id -> trajectory id (first ACCEPTED)
  std::optional<std::int64_t> first_accepted_request;
  std::map<std::int64_t, trajectory_t> trajectories;
  std::optional<std::int64_t> last_disturbance;
  std::int64_t first_state_utime = -1, last_state_utime = -1, first_state_ts = 0, last_state_ts = 0;
  std::int64_t missed = 0;
  std::int64_t cmd_before_state = 0;   // a CABLE_CMD recorded before the CABLE_STATE it answers
  std::optional<std::int64_t> first_cmd_utime, last_cmd_utime;
  std::int64_t rejected_states = 0, rejected_cmds = 0;   // what no simulator or controller sends
  Faults faults;
  // Fault tracking state.
  int last_mode = -2;
  std::string last_reason;
  std::vector<std::pair<std::int64_t, std::string>> mode_changes;   // sensor time, "MODE: reason"
  bool seen_track = false;
  std::int64_t last_stale = -1;
  bool stale_rising = false;
  int last_feedback = controller_status_t::FEEDBACK_ESTIMATOR;
  int last_health = -2;
  int last_excluded = -1;   // 0-based winch of the last DEGRADED estimate, -1: none
  std::map<std::string, int> last_state;   // HEARTBEAT name/pid -> state
  std::optional<scenario::ActuatorLatency> actuator;
  std::optional<scenario::IdentifiedModel> identified;   // the last POSE_ESTIMATE's
  // The sim time when an event was recorded: the newest sample recorded before it. A
  // HEARTBEAT's utime is its publisher's clock, which is not the sim time for every process
  // (the DDS bridge's is the wall clock).
  std::int64_t sim_now = 0;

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

  a.events = forEachEvent(path_of_log, [&](const lcm::LogEvent& e) {
    const std::string& ch = e.channel;
    if (ch == channels::CABLE_STATE) {
      take(e, accounting, state, [&](const cable_state_t& m) {
        // Only what a simulator or gateway could have sent (no bounds here: a log has no config).
        bool usable = m.utime >= 0 && static_cast<int>(m.length_m.size()) == m.num_winches;
        for (double l : m.length_m) usable = usable && std::isfinite(l) && l > 0.0 && l < 100.0;
        if (!usable) {
          ++rejected_states;
          return;
        }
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
        sim_now = std::max(sim_now, m.utime);
        missed = m.missed_deadlines;
      });
    } else if (ch == channels::CABLE_CMD) {
      take(e, accounting, cmd, [&](const cable_cmd_t& m) {
        // A command counts only with tensions a controller sends (a starved recorder may log it
        // before the sample it answers, so the sample need not be known yet).
        bool usable = m.sensor_utime >= 0 && static_cast<int>(m.cable_tension_n.size()) == m.num_cables;
        for (double t : m.cable_tension_n) usable = usable && std::isfinite(t) && t >= 0.0;
        if (!usable) {
          ++rejected_cmds;
          return;
        }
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
        if (!first_cmd_utime) first_cmd_utime = m.sensor_utime;
        last_cmd_utime = std::max(last_cmd_utime.value_or(m.sensor_utime), m.sensor_utime);
        for (int i = 0; i < 9 && i < m.num_cables; ++i) s.tension_cmd_n[i] = m.cable_tension_n[i];
      });
    } else if (ch == channels::SIM_TRUTH) {
      take(e, accounting, truth, [&](const sim_truth_t& m) {
        // One truth per step: a second one for the same time is not the simulator's.
        if (m.num_cables != 9 || !contract::validateSimTruth(m).empty() || steps[m.utime].has_truth) {
          ++rejected_truth;
          return;
        }
        Step& s = steps[m.utime];
        s.utime = m.utime;
        s.has_truth = true;
        sim_now = std::max(sim_now, m.utime);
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
        if (m.compliance_scale > 0.0 && std::isfinite(m.compliance_scale) && std::isfinite(m.com_offset_m[0]) &&
            std::isfinite(m.com_offset_m[1])) {
          identified = scenario::IdentifiedModel{m.compliance_scale, m.com_offset_m[0], m.com_offset_m[1]};
        }
        // A change of health, or of the winch a DEGRADED estimate excludes (which winch is
        // the news of a DEGRADED estimate).
        const int excluded = m.health == pose_estimate_t::HEALTH_DEGRADED ? m.excluded_winch : -1;
        if ((m.health != last_health || excluded != last_excluded) && m.health >= pose_estimate_t::HEALTH_OK &&
            m.health <= pose_estimate_t::HEALTH_LOST) {
          const auto describe = [](int health, int winch) {
            return std::string(healthName(health)) +
                   (winch >= 0 ? ", winch " + std::to_string(winch + 1) + " excluded" : std::string());
          };
          if (m.health != pose_estimate_t::HEALTH_OK || last_health >= 0)
            faults.add(m.sensor_utime, "estimator",
                       "POSE_ESTIMATE health " + describe(m.health, excluded) +
                           (last_health >= 0 ? " (was " + describe(last_health, last_excluded) + ")" : ""));
          last_health = m.health;
          last_excluded = excluded;
        }
      });
    } else if (ch == channels::CONTROLLER_STATUS) {
      take(e, accounting, status, [&](const controller_status_t& m) {
        if (m.mode < controller_status_t::MODE_DISABLED || m.mode > controller_status_t::MODE_TRACK) {
          ++rejected_status;
          return;
        }
        Step& s = steps[m.sensor_utime];
        s.utime = m.sensor_utime;
        s.has_status = true;
        s.p_desired = vec3(m.desired_position_m);
        s.p_controller = vec3(m.estimated_position_m);
        s.mode = m.mode;
        s.trajectory_id = m.trajectory_id;
        // Start-up (DISABLED while waiting for an estimate, HOLD until the first trajectory)
        // is not a fault; everything after the first TRACK that leaves it is.
        if (m.mode != last_mode || m.mode_reason != last_reason) {
          if (m.mode == controller_status_t::MODE_TRACK) {
            if (seen_track && last_mode != controller_status_t::MODE_TRACK)
              faults.add(m.sensor_utime, "controller", "mode TRACK (was " + std::string(modeName(last_mode)) +
                                                           "): " + cut(m.mode_reason));
            seen_track = true;
          } else if (seen_track) {
            faults.add(m.sensor_utime, "controller", std::string("mode ") + modeName(m.mode) + ": " + cut(m.mode_reason));
          }
          last_mode = m.mode;
          last_reason = m.mode_reason;
          if (mode_changes.size() < 10 * scenario::kMaxFaults)
            mode_changes.emplace_back(m.sensor_utime, std::string(modeName(m.mode)) + ": " + cut(m.mode_reason));
        }
        // Where the feedback came from, every step: a ride-through shorter than a HEARTBEAT
        // period shows here even when no HEARTBEAT saw the controller DEGRADED.
        if (m.feedback != last_feedback) {
          faults.add(m.sensor_utime, "controller",
                     std::string("feedback from ") + contract::feedbackName(m.feedback) + " (was " +
                         contract::feedbackName(last_feedback) + ")");
          last_feedback = m.feedback;
        }
        // Stale estimates the controller counted: one event per run of them.
        if (last_stale >= 0 && m.stale_estimates > last_stale) {
          if (!stale_rising)
            faults.add(m.sensor_utime, "controller",
                       "stale or LOST POSE_ESTIMATE (controller's count " + std::to_string(m.stale_estimates) + ")");
          stale_rising = true;
        } else {
          stale_rising = false;
        }
        last_stale = m.stale_estimates;
      });
    } else if (ch == channels::PLANNER_STATUS) {
      take(e, accounting, planner, [&](const planner_status_t& m) {
        if (m.status == planner_status_t::STATUS_ACCEPTED && m.active_trajectory_id > 0 &&
            !accepted_for_request.count(m.request_id)) {
          accepted_for_request[m.request_id] = m.active_trajectory_id;
          if (!first_accepted_request) first_accepted_request = m.request_id;
        }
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
        if (!plausibleMarker(m)) {
          ++rejected_markers;
          return;
        }
        markers.push_back(m);
      });
    } else if (ch == channels::HEARTBEAT) {
      // A fresh message each time: lcm-gen's decode leaves an array alone when its count is
      // 0, so a reused one would keep the previous message's counters.
      heartbeat = heartbeat_t{};
      const bool ok = decodeEvent(e, heartbeat);
      accounting.add(e, ok, ok ? heartbeat.seq : 0, ok ? heartbeat.name + "/" + std::to_string(heartbeat.pid) : "");
      if (!ok) return;
      if (!contract::validateHeartbeat(heartbeat).empty()) {
        ++rejected_heartbeats;
        return;
      }
      const std::string key = heartbeat.name + " (pid " + std::to_string(heartbeat.pid) + ")";
      const auto it = last_state.find(key);
      const int before = it == last_state.end() ? -1 : it->second;
      if (heartbeat.state != before && (heartbeat.state == heartbeat_t::STATE_DEGRADED ||
                                        heartbeat.state == heartbeat_t::STATE_FAULT)) {
        faults.add(sim_now, cut(heartbeat.name),
                   std::string("HEARTBEAT ") + contract::heartbeatStateName(heartbeat.state) +
                       (before >= 0 ? std::string(" (was ") + contract::heartbeatStateName(before) + ")" : std::string()) +
                       (heartbeat.last_error.empty() ? "" : ": " + cut(heartbeat.last_error)));
      }
      last_state[key] = heartbeat.state;
      // The actuator side's own latency counters (the simulator, or the drive gateway,
      // which is preferred: with it in the loop it is the actuator).
      scenario::ActuatorLatency lat;
      bool any = false;
      for (std::size_t i = 0; i < heartbeat.counter_names.size(); ++i) {
        const std::string& n = heartbeat.counter_names[i];
        const double v = static_cast<double>(heartbeat.counter_values[i]);
        if (n == "latency_p50_us") lat.p50_us = v, any = true;
        else if (n == "latency_p99_us") lat.p99_us = v, any = true;
        else if (n == "latency_max_us") lat.max_us = v, any = true;
        else if (n == "late_commands") lat.late_commands = heartbeat.counter_values[i], any = true;
      }
      if (any && lat.p50_us) {
        lat.process = cut(heartbeat.name);
        const bool gateway = lat.process.find("gateway") != std::string::npos;
        if (!actuator || gateway || actuator->process.find("gateway") == std::string::npos) actuator = lat;
      }
    } else if (ch == channels::MISSION_REQUEST) {
      take(e, accounting, mission, [](const mission_request_t&) {});
    } else if (ch == channels::CONTROL_MODE) {
      take(e, accounting, mode, [](const control_mode_t&) {});
    } else {
      accounting.addOther(e);   // not a project channel (e.g. LCM_SELF_TEST): counted only
    }
  });

  a.channels = accounting.stats();

  // The run's markers: a WINDOW or END marker counts only if its window starts where the
  // trajectory the planner accepted for its request id starts (lcdr-run's window does; a
  // marker made up by someone else on the bus rarely does). If several such markers name
  // different scenarios, the first one's are the run's; the others are rejected. START
  // markers only give the name when no window marker is usable.
  {
    std::optional<std::string> run_scenario, run_cable_model;
    for (const run_marker_t& m : markers) {
      if (m.event == run_marker_t::EVENT_START) continue;
      const auto acc = accepted_for_request.find(m.request_id);
      const auto tr = acc == accepted_for_request.end() ? trajectories.end() : trajectories.find(acc->second);
      const bool consistent = tr != trajectories.end() && tr->second.start_utime == m.window_start_utime &&
                              (!run_scenario || (*run_scenario == m.scenario && *run_cable_model == m.cable_model));
      if (!consistent) {
        ++rejected_markers;
        continue;
      }
      run_scenario = m.scenario;
      run_cable_model = m.cable_model;
      marker = m;
      if (m.event == run_marker_t::EVENT_END && m.utime >= 0) end_marker_utime = m.utime;
    }
    if (run_scenario) {
      a.scenario = *run_scenario;
    } else {
      for (const run_marker_t& m : markers) {
        if (m.event == run_marker_t::EVENT_START) {
          a.scenario = m.scenario;
          break;
        }
      }
    }
  }

  // The mission: the trajectory the planner accepted for the run's request id.
  std::optional<std::int64_t> request;
  if (marker && marker->request_id > 0) {
    request = marker->request_id;
  } else if (first_accepted_request) {
    request = first_accepted_request;
  }
  std::optional<trajectory::PiecewisePolynomial> path;
  std::int64_t path_start = 0;
  std::vector<std::string> failures;
  if (!request || !accepted_for_request.count(*request)) {
    failures.push_back(request ? "the planner never accepted mission request " + std::to_string(*request)
                               : "no accepted mission in the log");
  } else {
    const std::int64_t id = accepted_for_request.at(*request);
    a.metrics.mission_trajectory_id = id;
    const auto it = trajectories.find(id);
    if (it == trajectories.end()) {
      failures.push_back("the mission's TRAJECTORY " + std::to_string(id) + " is not in the log");
    } else {
      trajectory::PiecewisePolynomial p;
      const std::string why = contract::trajectoryFromMessage(it->second, p);
      if (!why.empty()) {
        failures.push_back("the mission's TRAJECTORY " + std::to_string(id) + " is invalid: " + cut(why));
      } else {
        path = std::move(p);
        path_start = it->second.start_utime;
        a.trajectory_end_utime = path_start + static_cast<std::int64_t>(std::llround(path->duration_s() * 1e6));
      }
    }
  }

  a.steps.reserve(steps.size());
  for (auto& kv : steps) {
    Step& s = kv.second;
    if (path) {
      s.p_path = path->evaluate((s.utime - path_start) * 1e-6).p_OM;
      s.has_path = true;
    }
    a.steps.push_back(s);
  }

  std::optional<std::int64_t> planned_disturbance;
  if (marker) {
    a.has_marker = true;
    a.window_start_utime = marker->window_start_utime;
    a.window_end_utime = marker->window_end_utime;
    if (marker->has_disturbance) planned_disturbance = marker->disturbance_utime;
    a.notes.push_back("metrics window from the run's RUN_MARKER");
  } else if (path) {
    a.window_start_utime = path_start;
    a.window_end_utime = *a.trajectory_end_utime;
    if (last_disturbance) {
      planned_disturbance = last_disturbance;
      if (!a.steps.empty()) a.window_end_utime = std::max(*a.window_end_utime, a.steps.back().utime);
    }
    a.notes.push_back("no RUN_MARKER: metrics window = the first accepted mission's trajectory (" +
                      std::to_string(a.metrics.mission_trajectory_id) + ")" +
                      (last_disturbance ? " to the end of the log (disturbance run)" : ""));
  } else if (!a.steps.empty()) {
    a.window_start_utime = a.steps.front().utime;
    a.window_end_utime = a.steps.back().utime;
    planned_disturbance = last_disturbance;
    a.notes.push_back("no RUN_MARKER and no accepted mission: metrics over the whole log");
  }
  if (!path) {
    // Nothing to measure against but the controller's setpoint: shown, never judged.
    for (Step& s : a.steps) {
      s.p_path = s.p_desired;
      s.has_path = s.has_status;
    }
    a.notes.push_back("no mission path: the error shown is against the controller's setpoint (not a tracking figure)");
  }

  // The onset: the first step of the truth with an external force.
  std::optional<std::int64_t> onset;
  for (const Step& s : a.steps) {
    if (s.has_truth && s.external_force_n.allFinite() && s.external_force_n.norm() > 0.0) {
      onset = s.utime;
      break;
    }
  }
  a.disturbance_utime = onset;

  if (a.window_start_utime) {
    a.metrics = [&] {
      scenario::Metrics m = scenario::computeMetrics(a.stepRecords(), *a.window_start_utime, *a.window_end_utime, onset);
      m.mission_trajectory_id = a.metrics.mission_trajectory_id;
      return m;
    }();
  }
  a.metrics.disturbance_planned_utime = planned_disturbance;
  if (planned_disturbance && onset)
    a.notes.push_back("disturbance planned for " + secs(*planned_disturbance) + ", acted (SIM_TRUTH) from " +
                      secs(*onset) + ": the settling time is measured from the onset");

  // Tensions over the whole run: from the first command to the end of the run.
  {
    const std::int64_t from = first_cmd_utime.value_or(std::numeric_limits<std::int64_t>::min());
    const std::int64_t to = end_marker_utime ? *end_marker_utime
                                             : last_cmd_utime.value_or(std::numeric_limits<std::int64_t>::max());
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    std::int64_t lo_utime = 0;
    int lo_cable = 0;
    for (const Step& s : a.steps) {
      if (!s.has_truth || s.utime < from || s.utime > to) continue;
      for (int i = 0; i < 9; ++i) {
        if (s.tension_true_n[i] < lo) {
          lo = s.tension_true_n[i];
          lo_utime = s.utime;
          lo_cable = i + 1;
        }
        hi = std::max(hi, s.tension_true_n[i]);
      }
    }
    if (std::isfinite(lo)) {
      a.metrics.min_tension_n = lo;
      a.metrics.max_tension_n = hi;
      if (lo < scenario::kSlackTensionN)
        failures.push_back("cable " + std::to_string(lo_cable) + " went slack: true tension " + fmt("%.2f N", lo) +
                           " at t = " + secs(lo_utime) + " (slack below " + fmt("%g N", scenario::kSlackTensionN) +
                           ")");
    } else {
      failures.push_back("no SIM_TRUTH in the run");
    }
  }

  // The verdict on the path.
  if (path && a.window_start_utime) {
    const std::int64_t w0 = *a.window_start_utime, w1 = *a.window_end_utime;
    const std::int64_t path_end = *a.trajectory_end_utime;
    std::int64_t last_truth = std::numeric_limits<std::int64_t>::min();
    for (const Step& s : a.steps)
      if (s.has_truth) last_truth = std::max(last_truth, s.utime);
    if (last_truth < std::min(path_end, w1))
      failures.push_back("the run ended at t = " + secs(last_truth) + ", before the path's end at " +
                         secs(std::min(path_end, w1)));
    const int window_steps = a.metrics.steps + a.metrics.incomplete_steps;
    if (window_steps > 0 && a.metrics.incomplete_steps > 0.01 * window_steps)
      failures.push_back(std::to_string(a.metrics.incomplete_steps) + " of " + std::to_string(window_steps) +
                         " steps in the window have no SIM_TRUTH: the path was not observed to its end");
    // The exempt transient of a disturbance.
    std::optional<std::int64_t> exempt_end;
    if (onset && a.metrics.settling_time_s) {
      exempt_end = *onset + static_cast<std::int64_t>(std::llround(*a.metrics.settling_time_s * 1e6));
      if (*exempt_end > w1 - static_cast<std::int64_t>(kSettleMarginS * 1e6))
        failures.push_back("the disturbance's transient had not settled " + fmt("%.1f s", kSettleMarginS) +
                           " before the window's end (" + secs(w1) + ")");
    }
    if (planned_disturbance && !onset)
      failures.push_back("the disturbance planned for " + secs(*planned_disturbance) +
                         " never acted (no SIM_TRUTH step with an external force)");
    // The controller takes the trajectory up when it arrives, which may be a few steps after
    // its start (the planner dates it "now"); from then on it must track it.
    std::optional<std::int64_t> track_start;
    for (const Step& s : a.steps) {
      if (s.utime < w0 || s.utime > w1 || !s.has_status) continue;
      if (s.mode == controller_status_t::MODE_TRACK && s.trajectory_id == a.metrics.mission_trajectory_id) {
        track_start = s.utime;
        break;
      }
    }
    const std::int64_t grace_us = static_cast<std::int64_t>(kTrackStartGraceS * 1e6);
    bool mode_failed = false, id_failed = false, bound_failed = false;
    if (!track_start) {
      mode_failed = true;
      std::string reason;
      for (const auto& c : mode_changes)
        if (c.first <= w1) reason = c.second;
      failures.push_back("the controller never tracked the mission's trajectory" +
                         (reason.empty() ? std::string() : " (" + reason + ")"));
    } else if (*track_start > w0 + grace_us) {
      failures.push_back("the controller took the mission's trajectory up only at t = " + secs(*track_start) +
                         ", " + fmt("%.3f s", (*track_start - w0) * 1e-6) + " after its start");
    }
    for (const Step& s : a.steps) {
      if (s.utime < w0 || s.utime > w1) continue;
      if (s.has_status && !mode_failed && s.utime >= *track_start && s.mode != controller_status_t::MODE_TRACK) {
        mode_failed = true;
        std::string reason;   // the controller's own, from its last mode change
        for (const auto& c : mode_changes)
          if (c.first <= s.utime) reason = c.second;
        failures.push_back("the controller was in " + std::string(modeName(s.mode)) + " at t = " + secs(s.utime) +
                           (reason.empty() ? "" : " (" + reason + ")"));
      }
      if (s.has_status && !id_failed && track_start && s.utime >= *track_start && s.mode == controller_status_t::MODE_TRACK &&
          s.trajectory_id != a.metrics.mission_trajectory_id) {
        id_failed = true;
        failures.push_back("the controller tracked trajectory " + std::to_string(s.trajectory_id) +
                           " instead of the mission's " + std::to_string(a.metrics.mission_trajectory_id) +
                           " at t = " + secs(s.utime));
      }
      const bool exempt = onset && exempt_end && s.utime >= *onset && s.utime <= *exempt_end;
      if (s.has_truth && !exempt && !bound_failed) {
        const double err = (s.p_path - s.p_true).norm();
        if (!(err <= options.path_bound_m)) {
          bound_failed = true;
          failures.push_back("the truth was " + fmt("%.3f mm", err * 1e3) + " from the path at t = " + secs(s.utime) +
                             " (bound " + fmt("%.3f mm", options.path_bound_m * 1e3) + ")");
        }
      }
    }
  }
  a.metrics.path_bound_m = options.path_bound_m;
  a.metrics.slack_threshold_n = scenario::kSlackTensionN;
  a.metrics.failures = failures;
  a.metrics.mission_completed = failures.empty();
  a.metrics.faults = faults.list();
  a.metrics.faults_total = faults.total();
  a.metrics.actuator_latency = actuator;
  a.metrics.identified = identified;
  a.metrics.latency_floor_us = options.latency_floor_us;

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
  if (rejected_markers > 0)
    a.notes.push_back(std::to_string(rejected_markers) +
                      " RUN_MARKER rejected (a scenario name not [A-Za-z0-9_.-]{1,64}, an impossible window, a "
                      "window that is not the accepted trajectory's, or another scenario than the run's)");
  if (rejected_status > 0)
    a.notes.push_back(std::to_string(rejected_status) + " CONTROLLER_STATUS rejected (unknown mode)");
  if (rejected_heartbeats > 0)
    a.notes.push_back(std::to_string(rejected_heartbeats) +
                      " HEARTBEAT rejected (contract::validateHeartbeat: a bad state, pid, name, host, instance id or counters)");
  if (rejected_truth > 0)
    a.notes.push_back(std::to_string(rejected_truth) +
                      " SIM_TRUTH rejected (implausible, or a second one for a step already seen)");
  if (rejected_states + rejected_cmds > 0)
    a.notes.push_back(std::to_string(rejected_states) + " CABLE_STATE and " + std::to_string(rejected_cmds) +
                      " CABLE_CMD rejected (implausible, or a command for a sample never seen)");
  a.rejected_messages = rejected_markers + rejected_status + rejected_heartbeats + rejected_truth + rejected_states +
                        rejected_cmds;
  if (faults.total() > static_cast<std::int64_t>(scenario::kMaxFaults))
    a.notes.push_back(std::to_string(faults.total()) + " fault events; the first " +
                      std::to_string(scenario::kMaxFaults) + " are listed");
  const std::int64_t lost = accounting.totalLost();
  a.metrics.lost_messages = lost;
  if (lost > 0) a.notes.push_back(std::to_string(lost) + " messages were sent but not recorded (seq gaps)");
  return a;
}

}  // namespace lcdr::runlog
