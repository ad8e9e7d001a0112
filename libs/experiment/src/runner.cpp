#include "lcdr/experiment/runner.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <thread>
#include <vector>

#include "lcdr/cable_cmd_t.hpp"
#include "lcdr/cable_state_t.hpp"
#include "lcdr/channels.h"
#include "lcdr/config/config.h"
#include "lcdr/experiment/sim_clock.h"
#include "lcdr/contract/messages.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/launch/recorder.h"
#include "lcdr/launch/spawn.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/mission_request_t.hpp"
#include "lcdr/planner_status_t.hpp"
#include "lcdr/report/report.h"
#include "lcdr/run_marker_t.hpp"
#include "lcdr/runlog/analysis.h"
#include "lcdr/sim_disturbance_t.hpp"
#include "lcdr/sim_truth_t.hpp"
#include "lcdr/trajectory_t.hpp"
#include "verdict.h"


namespace lcdr::experiment {
using namespace lcdr::scenario;
namespace {

// The deployment, started as one child (lcdr-launch) and always stopped.
class Deployment {
 public:
  Deployment(const std::vector<std::string>& argv, const std::string& log_path)
      : pid_(launch::spawnLogged(argv, log_path)) {}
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

}  // namespace

RunResult runScenario(const RunOptions& options) {
  if (options.manifest == "inprocess") return runInProcess(options);
  RunResult result;
  if (options.sim_mode != "lockstep" && options.sim_mode != "realtime")
    throw config::ConfigError("--mode must be one of: lockstep, realtime, got '" + options.sim_mode + "'");
  if (!(options.path_bound_m > 0.0) || !std::isfinite(options.path_bound_m))
    throw config::ConfigError("--path-bound-mm must be a finite number > 0, got " + std::to_string(options.path_bound_m * 1e3));
  const Scenario scenario = loadScenario(options.scenario_path);
  std::filesystem::create_directories(options.out_dir);
  const std::string url = !options.lcm_url.empty() ? options.lcm_url : defaultUrl();
  const std::string config_path = !scenario.config_path.empty() ? scenario.config_path : LCDR_DEFAULT_CONFIG;
  std::string sim_config_path = options.sim_config_path;
  if (scenario.encoder_fault) {
    // The scenario's faulty encoder is the simulator's alone: it gets the robot it would have
    // had (--sim-config, else the chain's config) with sim.encoder_fault, in DIR/sim-config.yaml.
    const std::string base = sim_config_path.empty() ? config_path : sim_config_path;
    std::ifstream in(base);
    if (!in) throw config::ConfigError(base + ": cannot open config file");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    sim_config_path = options.out_dir + "/sim-config.yaml";
    std::ofstream(sim_config_path) << config::simConfigWithEncoderFault(text, *scenario.encoder_fault, base);
  }
  const auto log = [](const char* fmt, auto... args) {
    std::fprintf(stderr, fmt, args...);
    std::fflush(stderr);
  };

  lcmio::Node node("run", url);
  // The sim time: SIM_TRUTH only, checked (sim_clock.h); never any CABLE_STATE's utime.
  SimClock clock;
  std::int64_t latest_utime = -1;
  const auto clock_origin = std::chrono::steady_clock::now();
  std::optional<planner_status_t> answer;
  std::optional<trajectory_t> traj;
  node.subscribe<sim_truth_t>(channels::SIM_TRUTH, [&](const sim_truth_t& t) {
    clock.offer(t, std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_origin).count());
    latest_utime = clock.now();
  });
  std::set<std::string> alive;   // processes heard on HEARTBEAT (a valid one: pid > 0, known state)
  std::map<std::string, int> local_pids;   // ... their pids on this host, for process faults
  const std::string own_host = lcmio::hostName();
  node.subscribe<heartbeat_t>(channels::HEARTBEAT, [&](const heartbeat_t& h) {
    if (!contract::validateHeartbeat(h).empty()) return;
    alive.insert(h.name);
    if (h.host == own_host) local_pids[h.name] = h.pid;
  });
  // Process faults of the scenario: when each is due, and (stop) when it ends.
  std::vector<int> fault_state(scenario.process_faults.size(), 0);   // 0 due, 1 stopped, 2 done
  std::vector<double> fault_wall(scenario.process_faults.size(), 0.0);
  std::vector<int> fault_pid(scenario.process_faults.size(), 0);
  double sent_wall = 0.0;
  run_marker_t marker{};
  marker.scenario = scenario.name;
  marker.cable_model = config::toString(scenario.cable_model);
  const auto mark = [&](std::int8_t event) {
    marker.event = event;
    marker.utime = latest_utime;
    node.publish(channels::RUN_MARKER, marker);
  };
  node.subscribe<planner_status_t>(channels::PLANNER_STATUS, [&](const planner_status_t& p) {
    if (p.request_id != 1) return;
    if (p.status == planner_status_t::STATUS_ACCEPTED || p.status == planner_status_t::STATUS_REJECTED) {
      answer = p;
    } else if (!answer && (p.status == planner_status_t::STATUS_ACTIVE || p.status == planner_status_t::STATUS_COMPLETED)) {
      // The ACCEPTED datagram was lost (this process hears every loop message; on a loaded
      // host its socket overflows): the mission's later statuses say it was accepted. Asking
      // again would be refused as busy.
      answer = p;
      answer->status = planner_status_t::STATUS_ACCEPTED;
    }
  });
  node.subscribe<trajectory_t>(channels::TRAJECTORY, [&](const trajectory_t& t) {
    if (!traj || traj->trajectory_id != t.trajectory_id) traj = t;
  });

  const std::string bin = options.bin_dir;
  std::vector<std::string> argv = {bin + "/lcdr-launch", options.manifest, "--lcm-url", url, "--config", config_path,
                                   "--set", std::string("CABLE_MODEL=") + config::toString(scenario.cable_model),
                                   "--set", "START_POS=" + vec(scenario.start_pos_m), "--set", "SIM_MODE=" + options.sim_mode,
                                   // Real time runs the loop under SCHED_FIFO (deploy/README.md, "Real-time
                                   // settings"); lockstep at normal priority, where FIFO only starves the host.
                                   "--set", std::string("LOOP_POLICY=") + (options.sim_mode == "realtime" ? "fifo" : "other"),
                                   "--set", "DURATION=0", "--set",
                                   "DDS_DOMAIN=" + std::to_string(options.dds_domain >= 0 ? options.dds_domain
                                                                                          : ddsDomainFor(url))};
  if (!sim_config_path.empty()) argv.insert(argv.end(), {"--set", "SIM_CONFIG=" + sim_config_path});
  // Record everything on the bus with lcdr-record (lcm-logger's format), started before the deployment
  // so no message is missed, set up to keep up with a lockstep run (launch/recorder.h).
  const std::string log_path = options.out_dir + "/run.lcmlog";
  const launch::RecorderCommand recorder_command =
      launch::recorderCommand(bin + "/lcdr-record", url, log_path, launch::defaultChrt());
  log("lcdr-run: %s\n", recorder_command.note.c_str());
  Deployment recorder(recorder_command.argv, options.out_dir + "/logger.log");
  // Wait until it records: announce the run on RUN_MARKER until the log file has data.
  {
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    std::error_code ec;
    while (!(std::filesystem::exists(log_path, ec) && std::filesystem::file_size(log_path, ec) > 0)) {
      if (!recorder.running() || std::chrono::steady_clock::now() > give_up) {
        result.exit_code = 2;
        result.message = "lcm-logger did not start recording, see " + options.out_dir + "/logger.log";
        return result;
      }
      mark(run_marker_t::EVENT_START);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  log("lcdr-run: %s: launching %s (SIM_MODE=%s) on %s (log: %s/launch.log, recording %s)\n", scenario.name.c_str(),
      options.manifest.c_str(), options.sim_mode.c_str(), url.c_str(), options.out_dir.c_str(), log_path.c_str());
  Deployment deployment(argv, options.out_dir + "/launch.log");

  const auto wall_start = std::chrono::steady_clock::now();
  const auto elapsed = [&]() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  };
  enum class Phase { kWaitChain, kWaitAnswer, kRunning, kDone } phase = Phase::kWaitChain;
  std::optional<std::int64_t> disturbance_utime;
  std::optional<sim_disturbance_t> disturbance_msg;
  int disturbance_sends = 0;
  double disturbance_sent_wall = 0.0;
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
        // The mission goes out once the settle time has passed and the planner and the
        // controller are up (their first HEARTBEAT): on a loaded machine the last process
        // of the deployment may subscribe later than the simulator's settle time.
        if (t_sim >= scenario.settle_s && alive.count("planner") && alive.count("controller")) {
          mission_request_t req = missionMessage(scenario.mission, 1);
          req.utime = latest_utime;
          node.publish(channels::MISSION_REQUEST, req);
          sent_wall = elapsed();
          log("lcdr-run: mission sent at sim t = %.3f s\n", t_sim);
          phase = Phase::kWaitAnswer;
        }
        break;
      case Phase::kWaitAnswer:
        // No answer at all: the request was not heard (a datagram lost); ask again with
        // the same request id. (Once answered, it is never sent again.)
        if (!answer && elapsed() - sent_wall > 2.0) {
          mission_request_t req = missionMessage(scenario.mission, 1);
          req.utime = latest_utime;
          node.publish(channels::MISSION_REQUEST, req);
          sent_wall = elapsed();
          log("lcdr-run: no answer from the planner; mission sent again at sim t = %.3f s\n", t_sim);
        }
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
            disturbance_msg = dist;
            disturbance_sends = 1;
            disturbance_sent_wall = elapsed();
            marker.has_disturbance = true;
            marker.disturbance_utime = *disturbance_utime;
            const double lead = (*disturbance_utime - latest_utime) * 1e-6;
            log("lcdr-run: disturbance (%g, %g, %g) N scheduled at sim t = %.4f s, sent at %.4f s (%.3f s ahead)\n",
                d.force_n.x(), d.force_n.y(), d.force_n.z(), *disturbance_utime * 1e-6, t_sim, lead);
            if (lead < 0.2)
              log("lcdr-run: warning: the disturbance was sent only %.3f s before it is due; the settling time is "
                  "measured from its onset in SIM_TRUTH\n", lead);
          }
          marker.request_id = 1;
          marker.window_start_utime = traj_start;
          marker.window_end_utime = scenario.disturbance ? run_end : traj_end;
          mark(run_marker_t::EVENT_WINDOW);
          phase = Phase::kRunning;
        }
        break;
      case Phase::kRunning:
        // The disturbance again, twice, while its start is still ahead (a lost datagram
        // would lose the experiment; a repeat of a future start changes nothing).
        if (disturbance_msg && disturbance_sends < 3 && elapsed() - disturbance_sent_wall > 0.05 &&
            latest_utime + 50'000 < disturbance_msg->start_utime) {
          disturbance_msg->utime = latest_utime;
          node.publish(channels::SIM_DISTURBANCE, *disturbance_msg);
          ++disturbance_sends;
          disturbance_sent_wall = elapsed();
        }
        for (std::size_t i = 0; i < scenario.process_faults.size(); ++i) {
          const ProcessFault& f = scenario.process_faults[i];
          if (fault_state[i] == 0 && latest_utime >= traj_start + static_cast<std::int64_t>(f.at_s * 1e6)) {
            const auto pid = local_pids.find(f.process);
            if (pid == local_pids.end()) {
              log("lcdr-run: process fault: no '%s' heard on this host\n", f.process.c_str());
              fault_state[i] = 2;
              continue;
            }
            fault_pid[i] = pid->second;
            const bool stop = f.action == ProcessFault::Action::kStop;
            ::kill(fault_pid[i], stop ? SIGSTOP : SIGKILL);
            log("lcdr-run: process fault: %s '%s' (pid %d) at sim t = %.3f s\n", stop ? "SIGSTOP" : "SIGKILL",
                f.process.c_str(), fault_pid[i], t_sim);
            fault_state[i] = stop ? 1 : 2;
            fault_wall[i] = elapsed();
          } else if (fault_state[i] == 1 && elapsed() - fault_wall[i] >= f.duration_s) {
            ::kill(fault_pid[i], SIGCONT);
            log("lcdr-run: process fault: SIGCONT '%s' (pid %d) after %.3f s, at sim t = %.3f s\n", f.process.c_str(),
                fault_pid[i], elapsed() - fault_wall[i], t_sim);
            fault_state[i] = 2;
          }
        }
        if (latest_utime >= run_end) phase = Phase::kDone;
        break;
      case Phase::kDone:
        break;
    }
  }
  // Let the last answers arrive, then stop the deployment and the recorder.
  for (int i = 0; i < 10; ++i) node.handle(5);
  mark(run_marker_t::EVENT_END);
  deployment.stop();
  for (int i = 0; i < 20; ++i) node.handle(5);   // the deployment's last heartbeats reach the log
  recorder.stop();

  // The metrics and the report come from the recording, through the same code as
  // lcdr-report: what the log holds is what the run measured.
  log("lcdr-run: analysing %s\n", log_path.c_str());
  runlog::AnalysisOptions analysis_options;
  analysis_options.path_bound_m = options.path_bound_m;
  analysis_options.latency_floor_us = options.latency_floor_us;
  runlog::Analysis analysis = runlog::analyzeLog(log_path, analysis_options);
  if (clock.rejected() > 0)
    analysis.notes.push_back("lcdr-run rejected " + std::to_string(clock.rejected()) +
                             " SIM_TRUTH as its sim clock (implausible, going back, or a far jump)");
  if (analysis.metrics.lost_messages > 0)
    log("lcdr-run: warning: the recorder lost %lld messages (see the report's channel table)\n",
        static_cast<long long>(analysis.metrics.lost_messages));
  return detail::reportAndJudge(analysis, config::loadConfig(config_path), options, result);
}

namespace detail {

RunResult& reportAndJudge(const runlog::Analysis& analysis, const config::LcdrConfig& config, const RunOptions& options,
                          RunResult& result) {
  report::ReportOptions report_options;
  report_options.out_dir = options.out_dir;
  report_options.t_min_n = config.limits.t_min_n;
  report_options.t_max_n = config.limits.t_max_n;
  const report::ReportResult written = report::writeReport(analysis, report_options);
  result.metrics = analysis.metrics;
  result.report_md = written.report_md;
  result.mission_completed = analysis.metrics.mission_completed;
  result.failures = analysis.metrics.failures;
  if (!result.mission_completed) {
    result.exit_code = 1;
    result.message = report::verdictLine(analysis.metrics) + "; report: " + written.report_md;
    return result;
  }
  result.message = "report written to " + written.report_md + " (metrics: " + written.metrics_json + ")";
  return result;
}

}  // namespace detail

int ddsDomainFor(const std::string& lcm_url) {
  if (lcm_url.rfind("udpm://", 0) != 0) return 0;
  const std::size_t colon = lcm_url.find(':', 7);
  if (colon == std::string::npos) return 0;
  int port = 0;
  for (std::size_t i = colon + 1; i < lcm_url.size() && std::isdigit(static_cast<unsigned char>(lcm_url[i])); ++i)
    port = port * 10 + (lcm_url[i] - '0');
  return 100 + ((port - 7700) % 60 + 60) % 60;
}

}  // namespace lcdr::experiment
