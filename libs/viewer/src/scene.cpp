#include "lcdr/viewer/scene.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "lcdr/contract/messages.h"
#include "lcdr/planning/messages.h"

namespace lcdr::viewer {

namespace {

using nlohmann::json;

constexpr std::size_t kMaxText = 512;      // reasons and errors shown [characters]
constexpr std::size_t kStateRxMemory = 256;   // CABLE_STATE receive times kept for matching

bool finite(const double* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

template <class V>
bool finite(const V& v) {
  return finite(v.data(), v.size());
}

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
json vec(const double* v) { return json::array({v[0], v[1], v[2]}); }

std::string clip(const std::string& s) { return s.size() > kMaxText ? s.substr(0, kMaxText) + "..." : s; }

const char* modeName(int mode) {
  switch (mode) {
    case controller_status_t::MODE_DISABLED: return "DISABLED";
    case controller_status_t::MODE_HOLD: return "HOLD";
    case controller_status_t::MODE_TRACK: return "TRACK";
  }
  return "?";
}


const char* healthName(int health) {
  switch (health) {
    case pose_estimate_t::HEALTH_OK: return "OK";
    case pose_estimate_t::HEALTH_DEGRADED: return "DEGRADED";
    case pose_estimate_t::HEALTH_LOST: return "LOST";
  }
  return "?";
}

const char* solveName(int s) {
  switch (s) {
    case cable_cmd_t::SOLVE_OK: return "OK";
    case cable_cmd_t::SOLVE_SATURATED: return "SATURATED";
    case cable_cmd_t::SOLVE_INFEASIBLE: return "INFEASIBLE";
  }
  return "?";
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(std::floor(q * static_cast<double>(v.size()))));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

SceneState::SceneState(const config::LcdrConfig& config, SceneOptions options)
    : options_(options),
      cables_(config.robot.cables),
      t_min_n_(config.limits.t_min_n),
      t_max_n_(config.limits.t_max_n),
      box_min_(config.limits.workspace_min_m),
      box_max_(config.limits.workspace_max_m),
      num_winches_(config.robot.winches.size()),
      bounds_(contract::boundsFor(config)) {
  if (!(options_.history_rate_hz > 0.0) || !(options_.history_window_s > 0.0) || !(options_.path_sample_s > 0.0) ||
      options_.max_events == 0 || options_.max_path_points < 2 || options_.latency_window == 0) {
    throw std::invalid_argument("viewer scene options: rates, windows and sizes must be > 0");
  }
  if (cables_.empty() || cables_.size() > 9) {
    throw std::invalid_argument("viewer scene: the config must have 1..9 cables, got " + std::to_string(cables_.size()));
  }
  json g;
  g["t_min_n"] = t_min_n_;
  g["t_max_n"] = t_max_n_;
  g["slack_below_n"] = options_.slack_fraction * t_min_n_;
  g["workspace_min_m"] = vec(box_min_);
  g["workspace_max_m"] = vec(box_max_);
  json cables = json::array();
  for (const config::CableConfig& c : cables_) {
    cables.push_back({{"name", c.name}, {"p_OA", vec(c.p_OA)}, {"p_MB", vec(c.p_MB)}, {"winch", c.winch}});
  }
  g["cables"] = std::move(cables);
  geometry_json_ = g.dump();
}

void SceneState::reset() {
  ++epoch_;
  scene_utime_ = 0;
  truth_.reset();
  pose_.reset();
  status_.reset();
  cmd_.reset();
  cable_state_.reset();
  processes_.clear();
  ++path_version_;
  trajectory_id_ = 0;
  path_points_.clear();
  path_start_s_ = path_duration_s_ = 0.0;
  history_base_ += history_.size();
  history_.clear();
  last_sample_utime_ = -1;
  event_base_ += events_.size();
  events_.clear();
  state_rx_.clear();
  latencies_us_.clear();
  last_latency_us_ = NAN;
}

void SceneState::advanceSceneTime(std::int64_t sensor_utime) {
  // A restarted simulator starts its clock again: the history is of the old run.
  if (sensor_utime + 1000000 < scene_utime_) {
    history_base_ += history_.size();
    history_.clear();
    last_sample_utime_ = -1;
    scene_utime_ = sensor_utime;
    addEvent("RESTART", "the sensor clock went back (a new run)");
    return;
  }
  scene_utime_ = std::max(scene_utime_, sensor_utime);
}

void SceneState::addEvent(const std::string& kind, const std::string& text) {
  events_.push_back(Event{sceneTime_s(), kind, clip(text)});
  while (events_.size() > options_.max_events) {
    events_.pop_front();
    ++event_base_;
  }
}

std::string SceneState::onSimTruth(const sim_truth_t& msg, std::int64_t rx_us) {
  if (std::string why = contract::validateSimTruth(msg); !why.empty()) return why;
  if (msg.num_cables != static_cast<int>(cables_.size()) || msg.tension_n.size() != cables_.size()) {
    return "num_cables " + std::to_string(msg.num_cables) + ", the robot has " + std::to_string(cables_.size());
  }
  // What the view needs beyond the contract: a rotation to draw.
  const double qn = std::sqrt(msg.orientation_wxyz[0] * msg.orientation_wxyz[0] + msg.orientation_wxyz[1] * msg.orientation_wxyz[1] +
                              msg.orientation_wxyz[2] * msg.orientation_wxyz[2] + msg.orientation_wxyz[3] * msg.orientation_wxyz[3]);
  if (std::abs(qn - 1.0) > 1e-3) return "orientation is not a unit quaternion (|q| = " + std::to_string(qn) + ")";
  for (double t : msg.tension_n) {
    if (t < 0.0) return "negative tension";
  }
  advanceSceneTime(msg.utime);
  truth_ = msg;
  truth_rx_us_ = rx_us;
  return {};
}

std::string SceneState::onPoseEstimate(const pose_estimate_t& msg, std::int64_t rx_us) {
  if (std::string why = contract::validatePoseEstimate(msg, bounds_); !why.empty()) return why;
  const int previous_health = pose_ ? pose_->health : pose_estimate_t::HEALTH_OK;
  advanceSceneTime(msg.sensor_utime);
  pose_ = msg;
  pose_rx_us_ = rx_us;
  if (msg.health != previous_health) {
    std::string text = std::string("estimate ") + healthName(msg.health);
    if (msg.health == pose_estimate_t::HEALTH_DEGRADED && msg.excluded_winch >= 0) {
      text += ": winch " + std::to_string(msg.excluded_winch + 1) + " excluded";
    }
    addEvent(healthName(msg.health), text);
  }
  maybeSample(msg.sensor_utime);
  return {};
}

void SceneState::maybeSample(std::int64_t sensor_utime) {
  const auto period_us = static_cast<std::int64_t>(1e6 / options_.history_rate_hz);
  if (last_sample_utime_ >= 0 && sensor_utime < last_sample_utime_ + period_us) return;
  last_sample_utime_ = sensor_utime;
  HistorySample s;
  s.t_s = static_cast<double>(sensor_utime) * 1e-6;
  s.p_OM_est = Eigen::Vector3d(pose_->position_m[0], pose_->position_m[1], pose_->position_m[2]);
  if (status_) {
    s.error_norm_m = Eigen::Vector3d(status_->tracking_error_m[0], status_->tracking_error_m[1], status_->tracking_error_m[2]).norm();
  }
  s.tension_n = shownTensions();
  s.latency_us = last_latency_us_;
  history_.push_back(s);
  const auto window_us = static_cast<std::int64_t>(options_.history_window_s * 1e6);
  while (!history_.empty() && history_.front().t_s * 1e6 < static_cast<double>(sensor_utime - window_us)) {
    history_.pop_front();
    ++history_base_;
  }
}

std::string SceneState::onTrajectory(const trajectory_t& msg, std::int64_t /*rx_us*/) {
  if (msg.start_utime < 0) return "start_utime < 0";
  trajectory::PiecewisePolynomial path;
  if (std::string e = contract::trajectoryFromMessage(msg, path); !e.empty()) return e;
  const double duration = path.duration_s();
  const std::size_t n = std::min(options_.max_path_points,
                                 static_cast<std::size_t>(std::ceil(duration / options_.path_sample_s)) + 1);
  std::vector<Eigen::Vector3d> points;
  points.reserve(std::max<std::size_t>(n, 2));
  const std::size_t count = std::max<std::size_t>(n, 2);
  for (std::size_t i = 0; i < count; ++i) {
    const double t = duration * static_cast<double>(i) / static_cast<double>(count - 1);
    const Eigen::Vector3d p = path.evaluate(t).p_OM;
    if (!finite(p)) return "the path is not finite at t = " + std::to_string(t) + " s";
    points.push_back(p);
  }
  path_points_ = std::move(points);
  trajectory_id_ = msg.trajectory_id;
  path_start_s_ = static_cast<double>(msg.start_utime) * 1e-6;
  path_duration_s_ = duration;
  ++path_version_;
  return {};
}

std::string SceneState::onControllerStatus(const controller_status_t& msg, std::int64_t rx_us) {
  if (std::string why = contract::validateControllerStatus(msg, bounds_); !why.empty()) return why;
  const std::optional<controller_status_t> previous = status_;
  advanceSceneTime(msg.sensor_utime);
  status_ = msg;
  status_rx_us_ = rx_us;
  if ((!previous && msg.mode != controller_status_t::MODE_TRACK) || (previous && previous->mode != msg.mode)) {
    addEvent(modeName(msg.mode), std::string("controller ") + modeName(msg.mode) + ": " + msg.mode_reason);
  }
  const int previous_solve = previous ? previous->solve_status : controller_status_t::SOLVE_OK;
  if (msg.solve_status == controller_status_t::SOLVE_INFEASIBLE && previous_solve != msg.solve_status) {
    addEvent("INFEASIBLE", "tension solve infeasible");
  }
  return {};
}

std::string SceneState::onCableState(const cable_state_t& msg, std::int64_t rx_us) {
  // A sample with some bad readings is still taken (its fault bits are the news, and only its
  // time and faults are used); a structurally bad one is not.
  const contract::CableStateCheck check = contract::checkCableState(msg, bounds_);
  if (!check.ok()) return check.error;
  const std::size_t n = num_winches_;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t before = cable_state_ ? cable_state_->fault[i] : 0;
    const std::int32_t added = msg.fault[i] & ~before;
    if (added != 0) {
      advanceSceneTime(msg.utime);
      addEvent("FAULT", "winch " + std::to_string(i + 1) + " fault bits 0x" + [&] {
        char buf[16];
        std::snprintf(buf, sizeof buf, "%x", static_cast<unsigned>(added));
        return std::string(buf);
      }());
    }
  }
  advanceSceneTime(msg.utime);
  cable_state_ = msg;
  state_rx_.emplace_back(msg.utime, rx_us);
  while (state_rx_.size() > kStateRxMemory) state_rx_.pop_front();
  return {};
}

std::string SceneState::onCableCmd(const cable_cmd_t& msg, std::int64_t rx_us) {
  if (msg.mode < cable_cmd_t::MODE_DISABLED || msg.mode > cable_cmd_t::MODE_TRACK) return "unknown mode " + std::to_string(msg.mode);
  if (msg.num_cables != static_cast<int>(cables_.size()) || msg.cable_tension_n.size() != cables_.size()) {
    return "num_cables " + std::to_string(msg.num_cables) + ", the robot has " + std::to_string(cables_.size());
  }
  if (!finite(msg.cable_tension_n)) return "non-finite tension";
  cmd_ = msg;
  cmd_rx_us_ = rx_us;
  // Newest first: the command answers one of the last samples.
  for (auto it = state_rx_.rbegin(); it != state_rx_.rend(); ++it) {
    if (it->first == msg.sensor_utime) {
      last_latency_us_ = static_cast<double>(rx_us - it->second);
      latencies_us_.push_back(last_latency_us_);
      while (latencies_us_.size() > options_.latency_window) latencies_us_.pop_front();
      break;
    }
  }
  return {};
}

std::string SceneState::onHeartbeat(const heartbeat_t& msg, std::int64_t rx_us) {
  if (std::string why = contract::validateHeartbeat(msg); !why.empty()) return why;
  auto it = processes_.find(msg.name);
  const int previous = it == processes_.end() ? heartbeat_t::STATE_RUNNING : it->second.last.state;
  if ((msg.state == heartbeat_t::STATE_FAULT || msg.state == heartbeat_t::STATE_DEGRADED) && previous != msg.state) {
    addEvent(msg.state == heartbeat_t::STATE_FAULT ? "FAULT" : "DEGRADED",
             msg.name + " " + contract::heartbeatStateName(msg.state) + (msg.last_error.empty() ? "" : ": " + msg.last_error));
  }
  // Only what is shown is kept (not the counters).
  Process& p = processes_[msg.name];
  p.last.name = msg.name;
  p.last.pid = msg.pid;
  p.last.state = msg.state;
  p.last.last_error = clip(msg.last_error);
  p.rx_us = rx_us;
  if (processes_.size() > 64) processes_.erase(processes_.begin());   // bounded: a flood of names
  return {};
}

LatencyFigures SceneState::latency() const {
  LatencyFigures f;
  f.samples = latencies_us_.size();
  f.last_us = last_latency_us_;
  if (latencies_us_.empty()) return f;
  std::vector<double> v(latencies_us_.begin(), latencies_us_.end());
  f.max_us = *std::max_element(v.begin(), v.end());
  f.p50_us = percentile(v, 0.5);
  f.p99_us = percentile(v, 0.99);
  return f;
}

std::vector<Eigen::Vector3d> SceneState::cableEnds_O() const {
  std::vector<Eigen::Vector3d> ends;
  ends.reserve(cables_.size());
  Eigen::Vector3d p_OM = Eigen::Vector3d::Zero();
  Eigen::Quaterniond R_OM = Eigen::Quaterniond::Identity();
  if (truth_) {
    p_OM = Eigen::Vector3d(truth_->position_m[0], truth_->position_m[1], truth_->position_m[2]);
    R_OM = Eigen::Quaterniond(truth_->orientation_wxyz[0], truth_->orientation_wxyz[1], truth_->orientation_wxyz[2],
                              truth_->orientation_wxyz[3]).normalized();
  } else if (pose_) {
    p_OM = Eigen::Vector3d(pose_->position_m[0], pose_->position_m[1], pose_->position_m[2]);
  }
  for (const config::CableConfig& c : cables_) ends.push_back(p_OM + R_OM * c.p_MB);   // p_OB = p_OM + R_OM p_MB
  return ends;
}

std::array<double, 9> SceneState::shownTensions() const {
  std::array<double, 9> t;
  t.fill(NAN);
  for (std::size_t i = 0; i < cables_.size(); ++i) {
    if (truth_) {
      t[i] = truth_->tension_n[i];
    } else if (cmd_) {
      t[i] = cmd_->cable_tension_n[i];
    }
  }
  return t;
}

std::array<bool, 9> SceneState::slack() const {
  std::array<bool, 9> s{};
  const std::array<double, 9> t = shownTensions();
  for (std::size_t i = 0; i < cables_.size(); ++i) s[i] = std::isfinite(t[i]) && t[i] < options_.slack_fraction * t_min_n_;
  return s;
}

std::string SceneState::frameJson(Cursor& cursor, std::int64_t now_us, const std::string& extra) const {
  json f;
  const bool full = cursor.epoch != epoch_;
  f["type"] = "frame";
  f["full"] = full;
  f["epoch"] = epoch_;
  f["t_s"] = sceneTime_s();
  if (full) {
    f["geometry"] = json::parse(geometry_json_);
    cursor = Cursor{};
    cursor.epoch = epoch_;
  }
  const auto age = [now_us](std::int64_t rx_us) { return static_cast<double>(now_us - rx_us) * 1e-6; };
  if (truth_) {
    f["truth"] = {{"p_OM", vec(truth_->position_m)},
                  {"q_wxyz", json::array({truth_->orientation_wxyz[0], truth_->orientation_wxyz[1],
                                          truth_->orientation_wxyz[2], truth_->orientation_wxyz[3]})},
                  {"utime", truth_->utime},
                  {"stale", age(truth_rx_us_) > options_.stale_s}};
  }
  if (pose_) {
    f["estimate"] = {{"p_OM", vec(pose_->position_m)},       {"v_OM", vec(pose_->velocity_mps)},
                     {"health", healthName(pose_->health)},  {"sensor_utime", pose_->sensor_utime},
                     {"seq", pose_->seq},                    {"stale", age(pose_rx_us_) > options_.stale_s}};
  }
  if (status_) {
    const Eigen::Vector3d e(status_->tracking_error_m[0], status_->tracking_error_m[1], status_->tracking_error_m[2]);
    f["controller"] = {{"mode", modeName(status_->mode)},
                       {"reason", clip(status_->mode_reason)},
                       {"trajectory_id", status_->trajectory_id},
                       {"p_OD", vec(status_->desired_position_m)},
                       {"p_OM", vec(status_->estimated_position_m)},
                       {"error_m", vec(e)},
                       {"error_norm_m", e.norm()},
                       {"solve", solveName(status_->solve_status)},
                       {"min_tension_n", status_->min_tension_n},
                       {"max_tension_n", status_->max_tension_n},
                       {"stale", age(status_rx_us_) > options_.stale_s}};
  }
  if (cmd_) {
    f["command"] = {{"mode", modeName(cmd_->mode)}, {"solve", solveName(cmd_->solve_status)},
                    {"tension_n", cmd_->cable_tension_n}, {"stale", age(cmd_rx_us_) > options_.stale_s}};
  }
  if (truth_ || pose_) {
    const std::vector<Eigen::Vector3d> ends = cableEnds_O();
    const std::array<double, 9> t = shownTensions();
    const std::array<bool, 9> s = slack();
    json cables = json::array();
    for (std::size_t i = 0; i < cables_.size(); ++i) {
      const double level = std::isfinite(t[i]) ? std::clamp((t[i] - t_min_n_) / (t_max_n_ - t_min_n_), 0.0, 1.0) : NAN;
      cables.push_back({{"p_OB", vec(ends[i])}, {"tension_n", t[i]}, {"level", level}, {"slack", s[i]}});
    }
    f["cables"] = std::move(cables);
    f["tension_source"] = truth_ ? "SIM_TRUTH" : (cmd_ ? "CABLE_CMD" : "none");
  }
  const LatencyFigures l = latency();
  f["latency"] = {{"last_us", l.last_us}, {"p50_us", l.p50_us}, {"p99_us", l.p99_us}, {"max_us", l.max_us},
                  {"samples", l.samples}, {"clock", "CABLE_STATE -> CABLE_CMD on the viewer's receive clock"}};
  json procs = json::array();
  for (const auto& [name, p] : processes_) {
    const double a = age(p.rx_us);
    procs.push_back({{"name", name},
                     {"pid", p.last.pid},
                     {"state", a > options_.heartbeat_timeout_s ? "SILENT" : contract::heartbeatStateName(p.last.state)},
                     {"age_s", a},
                     {"last_error", p.last.last_error}});
  }
  f["processes"] = std::move(procs);

  if (cursor.path_version != path_version_) {
    json pts = json::array();
    for (const Eigen::Vector3d& p : path_points_) pts.push_back(vec(p));
    f["path"] = {{"trajectory_id", trajectory_id_}, {"start_s", path_start_s_}, {"duration_s", path_duration_s_},
                 {"points", std::move(pts)}};
    cursor.path_version = path_version_;
  }
  // History rows: [t_s, x, y, z, |e|, T1..T9, latency_us].
  json rows = json::array();
  const std::uint64_t first = std::max(cursor.next_history, history_base_);
  for (std::uint64_t i = first; i < history_base_ + history_.size(); ++i) {
    const HistorySample& s = history_[static_cast<std::size_t>(i - history_base_)];
    json row = json::array({s.t_s, s.p_OM_est.x(), s.p_OM_est.y(), s.p_OM_est.z(), s.error_norm_m});
    for (std::size_t k = 0; k < cables_.size(); ++k) row.push_back(s.tension_n[k]);
    row.push_back(s.latency_us);
    rows.push_back(std::move(row));
  }
  f["history"] = std::move(rows);
  cursor.next_history = history_base_ + history_.size();
  json evs = json::array();
  for (std::uint64_t i = std::max(cursor.next_event, event_base_); i < event_base_ + events_.size(); ++i) {
    const Event& e = events_[static_cast<std::size_t>(i - event_base_)];
    evs.push_back({{"t_s", e.t_s}, {"kind", e.kind}, {"text", e.text}});
  }
  f["events"] = std::move(evs);
  cursor.next_event = event_base_ + events_.size();
  if (!extra.empty()) f["app"] = json::parse(extra, nullptr, false);
  return f.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace lcdr::viewer
