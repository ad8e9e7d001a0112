#include "lcdr/scenario/runner.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <thread>
#include <vector>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/controller_status_t.hpp"
#include "lcdr/lcmio/node.h"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/sim_disturbance_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/trajectory_t.hpp"

extern char** environ;

namespace lcdr::scenario {
namespace {

// The deployment, started as one child (lcdr-launch) and always stopped.
class Deployment {
 public:
  Deployment(const std::vector<std::string>& argv, const std::string& log_path) {
    std::vector<std::string> args = argv;
    std::vector<char*> c_args;
    for (auto& a : args) c_args.push_back(a.data());
    c_args.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    const int rc = posix_spawn(&pid_, c_args[0], &actions, nullptr, c_args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) throw std::runtime_error("cannot start " + argv[0]);
  }
  ~Deployment() { stop(); }

  bool running() {
    if (done_) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      done_ = true;
      code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    return !done_;
  }
  int stop() {
    if (running()) {
      ::kill(pid_, SIGTERM);
      for (int i = 0; i < 500 && running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (running()) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, nullptr, 0);
        done_ = true;
      }
    }
    return code_;
  }
  int code() const { return code_; }

 private:
  pid_t pid_ = -1;
  bool done_ = false;
  int code_ = -1;
};

std::string defaultUrl() {
  // A port of this run's own (7800..7999), ttl=0: nothing leaves the host, and runs in
  // parallel do not hear each other.
  return "udpm://239.255.76.67:" + std::to_string(7800 + ::getpid() % 200) + "?ttl=0";
}

std::string vec(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g", v.x(), v.y(), v.z());
  return buf;
}

mission_request_t missionMessage(const Mission& m, std::int64_t request_id) {
  mission_request_t r{};
  r.request_id = request_id;
  r.max_speed_mps = m.max_speed_mps;
  switch (m.kind) {
    case Mission::Kind::kCircle:
      r.kind = mission_request_t::KIND_CIRCLE;
      for (int i = 0; i < 3; ++i) r.center_m[i] = m.center_m[i];
      r.radius_m = m.radius_m;
      r.duration_s = m.duration_s;
      break;
    case Mission::Kind::kMoveTo:
      r.kind = mission_request_t::KIND_MOVE_TO;
      for (int i = 0; i < 3; ++i) r.target_m[i] = m.target_m[i];
      break;
    case Mission::Kind::kWaypoints:
      r.kind = mission_request_t::KIND_WAYPOINTS;
      r.num_waypoints = static_cast<std::int16_t>(m.waypoints_m.size());
      for (const auto& w : m.waypoints_m) r.waypoints_m.push_back({w.x(), w.y(), w.z()});
      break;
  }
  return r;
}

}  // namespace

RunResult runScenario(const RunOptions& options) {
  RunResult result;
  const Scenario scenario = loadScenario(options.scenario_path);
  std::filesystem::create_directories(options.out_dir);
  const std::string url = !options.lcm_url.empty() ? options.lcm_url : defaultUrl();
  const std::string config_path = !scenario.config_path.empty() ? scenario.config_path : LCDR_DEFAULT_CONFIG;
  const auto log = [](const char* fmt, auto... args) {
    std::fprintf(stderr, fmt, args...);
    std::fflush(stderr);
  };

  lcmio::Node node("run", url);
  std::map<std::int64_t, std::int64_t> state_recv_us;   // sensor utime -> wall receive time
  std::vector<double> latencies_us;
  std::map<std::int64_t, StepRecord> steps;
  std::int64_t latest_utime = -1, first_utime = -1, missed = 0;
  std::int64_t first_wall = 0, last_wall = 0;
  std::optional<planner_status_t> answer;
  std::optional<trajectory_t> traj;
  node.subscribe<cable_state_t>(channels::CABLE_STATE, [&](const cable_state_t& s) {
    const std::int64_t now = lcmio::monotonicUtime();
    state_recv_us[s.utime] = now;
    if (first_utime < 0) {
      first_utime = s.utime;
      first_wall = now;
    }
    latest_utime = std::max(latest_utime, s.utime);
    last_wall = now;
    missed = s.missed_deadlines;
  });
  node.subscribe<cable_cmd_t>(channels::CABLE_CMD, [&](const cable_cmd_t& c) {
    const auto it = state_recv_us.find(c.sensor_utime);
    if (it != state_recv_us.end()) {
      latencies_us.push_back(static_cast<double>(lcmio::monotonicUtime() - it->second));
      state_recv_us.erase(state_recv_us.begin(), std::next(it));
    }
  });
  node.subscribe<sim_truth_t>(channels::SIM_TRUTH, [&](const sim_truth_t& t) {
    StepRecord& s = steps[t.utime];
    s.utime = t.utime;
    s.p_true = Eigen::Vector3d(t.position_m[0], t.position_m[1], t.position_m[2]);
    s.min_tension_n = *std::min_element(t.tension_n.begin(), t.tension_n.end());
    s.max_tension_n = *std::max_element(t.tension_n.begin(), t.tension_n.end());
    s.has_truth = true;
  });
  node.subscribe<controller_status_t>(channels::CONTROLLER_STATUS, [&](const controller_status_t& c) {
    StepRecord& s = steps[c.sensor_utime];
    s.utime = c.sensor_utime;
    s.p_desired = Eigen::Vector3d(c.desired_position_m[0], c.desired_position_m[1], c.desired_position_m[2]);
    s.p_estimated = Eigen::Vector3d(c.estimated_position_m[0], c.estimated_position_m[1], c.estimated_position_m[2]);
    s.has_status = true;
  });
  node.subscribe<planner_status_t>(channels::PLANNER_STATUS, [&](const planner_status_t& p) {
    if (p.request_id != 1) return;
    if (p.status == planner_status_t::STATUS_ACCEPTED || p.status == planner_status_t::STATUS_REJECTED) answer = p;
  });
  node.subscribe<trajectory_t>(channels::TRAJECTORY, [&](const trajectory_t& t) {
    if (!traj || traj->trajectory_id != t.trajectory_id) traj = t;
  });

  const std::string bin = options.bin_dir;
  std::vector<std::string> argv = {bin + "/lcdr-launch", options.manifest, "--lcm-url", url, "--config", config_path,
                                   "--set", std::string("CABLE_MODEL=") + config::toString(scenario.cable_model),
                                   "--set", "START_POS=" + vec(scenario.start_pos_m), "--set", "SIM_MODE=lockstep",
                                   "--set", "DURATION=0"};
  // Record everything on the bus with the real lcm-logger (--lcm-url=: the short -l is
  // broken in LCM 1.3.1), started before the deployment so no message is missed.
  const std::string log_path = options.out_dir + "/run.lcmlog";
  Deployment recorder({LCDR_LCM_LOGGER, "--lcm-url=" + url, "--force", "--quiet", "--flush-interval=20", log_path},
                      options.out_dir + "/logger.log");
  // Wait until it records: announce the run on LCDR_RUN until the log file has data.
  {
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    const std::string hello = "lcdr-run " + scenario.name;
    std::error_code ec;
    while (!(std::filesystem::exists(log_path, ec) && std::filesystem::file_size(log_path, ec) > 0)) {
      if (!recorder.running() || std::chrono::steady_clock::now() > give_up) {
        result.exit_code = 2;
        result.message = "lcm-logger did not start recording, see " + options.out_dir + "/logger.log";
        return result;
      }
      node.lcm().publish("LCDR_RUN", hello.data(), static_cast<unsigned>(hello.size()));
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  log("lcdr-run: %s: launching %s on %s (log: %s/launch.log, recording %s)\n", scenario.name.c_str(),
      options.manifest.c_str(), url.c_str(), options.out_dir.c_str(), log_path.c_str());
  Deployment deployment(argv, options.out_dir + "/launch.log");

  const auto wall_start = std::chrono::steady_clock::now();
  const auto elapsed = [&]() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  };
  enum class Phase { kWaitChain, kWaitAnswer, kRunning, kDone } phase = Phase::kWaitChain;
  std::optional<std::int64_t> disturbance_utime;
  std::int64_t traj_start = 0, traj_end = 0, run_end = 0;
  double next_progress = 0.0;

  while (phase != Phase::kDone) {
    node.handle(10);
    if (!deployment.running()) {
      result.exit_code = 1;
      result.message = "the deployment stopped early (exit " + std::to_string(deployment.code()) + "), see " +
                       options.out_dir + "/launch.log";
      return result;
    }
    if (elapsed() > options.timeout_s) {
      result.exit_code = 2;
      result.message = "timed out after " + std::to_string(options.timeout_s) + " s of wall time";
      return result;
    }
    const double t_sim = latest_utime < 0 ? 0.0 : latest_utime * 1e-6;
    if (t_sim >= next_progress && latest_utime >= 0) {
      log("lcdr-run: sim t = %6.2f s, wall %6.1f s\n", t_sim, elapsed());
      next_progress += 0.5;
    }
    switch (phase) {
      case Phase::kWaitChain:
        if (t_sim >= scenario.settle_s) {
          mission_request_t req = missionMessage(scenario.mission, 1);
          req.utime = latest_utime;
          node.publish(channels::MISSION_REQUEST, req);
          log("lcdr-run: mission sent at sim t = %.3f s\n", t_sim);
          phase = Phase::kWaitAnswer;
        }
        break;
      case Phase::kWaitAnswer:
        if (answer && answer->status == planner_status_t::STATUS_REJECTED) {
          result.exit_code = 1;
          result.message = "mission rejected: " + answer->reason;
          return result;
        }
        if (answer && traj && traj->trajectory_id == answer->active_trajectory_id) {
          double duration = 0.0;
          for (const auto& s : traj->segments) duration += s.duration_s;
          traj_start = traj->start_utime;
          traj_end = traj_start + static_cast<std::int64_t>(duration * 1e6);
          run_end = traj_end + static_cast<std::int64_t>(scenario.after_s * 1e6);
          log("lcdr-run: accepted, trajectory %lld from %.3f s for %.3f s\n",
              static_cast<long long>(traj->trajectory_id), traj_start * 1e-6, duration);
          if (scenario.disturbance) {
            const Disturbance& d = *scenario.disturbance;
            const double at = d.at_beta_rad ? circleTimeAtBeta(*d.at_beta_rad, scenario.mission.duration_s) : *d.at_s;
            // A circle mission may begin with a move to the circle's start: the circle
            // itself is the last part of the trajectory.
            const double circle_start = scenario.mission.kind == Mission::Kind::kCircle
                                            ? duration - scenario.mission.duration_s
                                            : 0.0;
            disturbance_utime = traj_start + static_cast<std::int64_t>((circle_start + at) * 1e6);
            sim_disturbance_t dist{};
            dist.utime = latest_utime;
            dist.start_utime = *disturbance_utime;
            dist.duration_s = d.duration_s;
            for (int i = 0; i < 3; ++i) dist.force_n[i] = d.force_n[i];
            node.publish(channels::SIM_DISTURBANCE, dist);
            log("lcdr-run: disturbance (%g, %g, %g) N scheduled at sim t = %.4f s\n", d.force_n.x(), d.force_n.y(),
                d.force_n.z(), *disturbance_utime * 1e-6);
          }
          phase = Phase::kRunning;
        }
        break;
      case Phase::kRunning:
        if (latest_utime >= run_end) phase = Phase::kDone;
        break;
      case Phase::kDone:
        break;
    }
  }
  // Let the last answers arrive, then stop the deployment and the recorder.
  for (int i = 0; i < 10; ++i) node.handle(5);
  deployment.stop();
  for (int i = 0; i < 20; ++i) node.handle(5);   // the deployment's last heartbeats reach the log
  recorder.stop();

  std::vector<StepRecord> records;
  records.reserve(steps.size());
  for (const auto& kv : steps) records.push_back(kv.second);
  const std::int64_t window_end = scenario.disturbance ? run_end : traj_end;
  result.metrics = computeMetrics(records, traj_start, window_end, disturbance_utime);
  result.metrics.loop_latency_us_p50 = percentile(latencies_us, 50);
  result.metrics.loop_latency_us_p99 = percentile(latencies_us, 99);
  result.metrics.latency_samples = static_cast<int>(latencies_us.size());
  result.metrics.missed_deadlines = missed;
  const double wall = (last_wall - first_wall) * 1e-6;
  result.metrics.sim_realtime_factor = wall > 0 ? (latest_utime - first_utime) * 1e-6 / wall : 0.0;
  writeJson(result.metrics, scenario.name, options.out_dir + "/metrics.json");
  writeStepsCsv(records, options.out_dir + "/steps.csv");
  result.message = "metrics written to " + options.out_dir + "/metrics.json";
  return result;
}

}  // namespace lcdr::scenario
