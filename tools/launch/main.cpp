// lcdr-launch: starts the processes of a deployment manifest (deploy/*.yaml), prefixes
// their output with their names, and stops them all (SIGTERM, grace, SIGKILL) on
// SIGINT/SIGTERM/SIGHUP or when a required process exits. The logic is in libs/launch;
// this file parses the command line. Exit codes: 0 (stopped on request, or a required
// process finished with 0), 1 (a process could not be started or a required one
// failed), 2 (bad arguments or manifest).
//
// It listens to HEARTBEAT on the deployment's URL: a process that stops heart-beating has
// failed, and is restarted if its manifest entry says `restart: on-failure` (with
// back-off, up to restart_limit), otherwise reported (and, if required, the deployment is
// stopped). State changes are printed; --status-interval S prints a status line every S
// seconds. `lcdr-launch --status [--lcm-url URL]` shows the health of whatever runs on a
// bus (state, heartbeat age and rate, message rates of each process) and exits.
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <functional>
#include <filesystem>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <lcm/lcm-cpp.hpp>

#include "lcdr/channels.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/launch/health.h"
#include "lcdr/launch/manifest.h"
#include "lcdr/launch/recorder.h"
#include "lcdr/launch/supervisor.h"

namespace {

// The directory of this executable: where the other lcdr-* are built.
std::string ownDirectory() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : self.parent_path().string();
}

std::int64_t monotonicUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Decodes HEARTBEAT safely (lcm-gen's decode may throw on a bad count).
struct HeartbeatSink {
  std::function<void(const lcdr::heartbeat_t&)> fn;
  std::int64_t bad = 0;
  void handle(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    lcdr::heartbeat_t h;
    try {
      if (h.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) {
        ++bad;
        return;
      }
    } catch (const std::exception&) {
      ++bad;
      return;
    }
    fn(h);
  }
};

// lcdr-launch --status: listen for `seconds`, print the health table.
int printStatus(const std::string& url, double seconds) {
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    std::cerr << "lcdr-launch: cannot use LCM on " << url << "\n";
    return 1;
  }
  lcdr::launch::HealthMonitor monitor;
  HeartbeatSink sink{[&](const lcdr::heartbeat_t& h) { monitor.add(h, monotonicUs()); }};
  lcm.subscribe(lcdr::channels::HEARTBEAT, &HeartbeatSink::handle, &sink);
  const std::int64_t end = monotonicUs() + static_cast<std::int64_t>(seconds * 1e6);
  while (monotonicUs() < end) lcm.handleTimeout(50);
  std::cout << "HEARTBEATs on " << url << " over " << seconds << " s:\n"
            << lcdr::launch::HealthMonitor::table(monitor.snapshot(monotonicUs()));
  return monitor.snapshot(monotonicUs()).empty() ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace lcdr::launch;
  CLI::App app{"lcdr-launch: starts and supervises the processes of a deployment manifest (see deploy/README.md)"};
  std::string manifest_path;
  LaunchSettings settings;
  settings.config_path = LCDR_DEFAULT_CONFIG;
  settings.bin_dir = ownDirectory();
  std::vector<std::string> sets;
  bool dry_run = false;
  app.add_option("manifest", manifest_path, "deployment manifest (YAML), e.g. deploy/sim.yaml");
  bool status = false;
  double status_seconds = 1.5, status_interval = 0.0;
  app.add_flag("--status", status,
               "print the health of the processes heard on the LCM URL (HEARTBEAT) and exit; no manifest");
  app.add_option("--listen", status_seconds, "with --status: how long to listen [s]")
      ->check(CLI::Range(0.2, 60.0))
      ->capture_default_str();
  app.add_option("--status-interval", status_interval, "print a status line every S seconds (0: on changes only)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--config", settings.config_path, "robot configuration, ${LCDR_CONFIG} in the manifest")
      ->capture_default_str();
  app.add_option("--set", sets, "define the manifest variable NAME (repeatable; overrides environment and defaults)")
      ->type_name("NAME=VALUE")
      ->allow_extra_args(false);
  app.add_option("--lcm-url", settings.lcm_url, "LCM URL for every process (default: $LCM_DEFAULT_URL, else the manifest's lcm_url)");
  app.add_option("--bin-dir", settings.bin_dir, "where bare lcdr-* commands are found, ${LCDR_BIN}")
      ->capture_default_str();
  app.add_flag("--dry-run", dry_run, "print the resolved commands and exit");
  std::string record;
  app.add_option("--record", record, "record every channel with lcm-logger into this log file");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  if (status) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    return printStatus(!settings.lcm_url.empty() ? settings.lcm_url
                                                 : (env != nullptr && *env != 0 ? std::string(env)
                                                                                : std::string(lcdr::kDefaultLcmUrl)),
                       status_seconds);
  }
  if (manifest_path.empty()) {
    std::cerr << "lcdr-launch: a manifest is required (or --status)\n" << app.help();
    return 2;
  }

  Deployment deployment;
  try {
    settings.sets = parseSetArguments(sets);
    settings.environment = currentEnvironment();
    deployment = resolveDeployment(loadManifest(manifest_path), settings);
    // lcdr-record, built and installed beside lcdr-launch (launch/record.h: why not lcm-logger).
    if (!record.empty()) addRecorder(deployment, record, ownDirectory() + "/lcdr-record");
  } catch (const ManifestError& e) {
    std::cerr << "lcdr-launch: " << e.what() << "\n";
    return 2;
  }
  if (dry_run) {
    std::cout << describeDeployment(deployment) << std::flush;
    return 0;
  }

  installSignalHandlers();
  becomeChildSubreaper();
  Supervisor supervisor(deployment.processes, SupervisorOptions{deployment.stop_grace, STDOUT_FILENO});
  // Heartbeats of the deployment, before any process starts: heard reliably beside a
  // real-time loop (launch/recorder.h, raiseSupervisorPriority), with a large socket buffer.
  {
    std::vector<RealtimeRequest> chain;
    for (const auto& p : deployment.processes) chain.push_back(p.realtime);
    const std::string note = raiseSupervisorPriority(lowestRealtimePriority(chain));
    if (!note.empty()) supervisor.print("lcdr-launch: " + note);
  }
  lcm::LCM lcm(withReceiveBuffer(deployment.lcm_url));
  if (!lcm.good()) {
    std::cerr << "lcdr-launch: cannot use LCM on " << deployment.lcm_url << "\n";
    return 1;
  }
  // A process's own real-time warning (what it asked for and did not get), printed once.
  std::set<std::string> rt_warned;
  HeartbeatSink sink{[&](const lcdr::heartbeat_t& h) {
    supervisor.heartbeat(h.pid, h.name, h.state);
    if (!h.rt_warning.empty() && rt_warned.insert(h.name + "\n" + h.rt_warning).second)
      supervisor.print("lcdr-launch: '" + h.name + "' (pid " + std::to_string(h.pid) +
                       ") real-time warning: " + h.rt_warning);
  }};
  lcm.subscribe(lcdr::channels::HEARTBEAT, &HeartbeatSink::handle, &sink);
  try {
    supervisor.start();
  } catch (const LaunchError& e) {
    std::cerr << "lcdr-launch: " << e.what() << "\n";
    return supervisor.exitCode();
  }
  const std::size_t n = deployment.processes.size();
  supervisor.print("lcdr-launch: started " + std::to_string(n) + (n == 1 ? " process" : " processes") + " of " +
                   deployment.source + " on " + deployment.lcm_url + ": " + supervisor.startedLine());
  std::int64_t next_status = monotonicUs() + static_cast<std::int64_t>(status_interval * 1e6);
  for (;;) {
    if (const int signal = pendingStopSignal(); signal != 0) {
      supervisor.stop("received " + signalName(signal));
      break;
    }
    while (lcm.handleTimeout(0) > 0) {
    }
    if (!supervisor.poll(std::chrono::milliseconds(20))) break;
    if (status_interval > 0 && monotonicUs() >= next_status) {
      supervisor.print("lcdr-launch: status: " + supervisor.statusLine());
      next_status += static_cast<std::int64_t>(status_interval * 1e6);
    }
  }
  supervisor.stop();
  return supervisor.exitCode();
}
