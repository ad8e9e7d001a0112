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
#include <optional>
#include <filesystem>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <lcm/lcm-cpp.hpp>

#include "lcdr/channels.h"
#include "lcdr/contract/messages.h"
#include "lcdr/heartbeat_t.hpp"
#include "lcdr/launch/health.h"
#include "lcdr/launch/hosts.h"
#include "lcdr/launch/manifest.h"
#include "lcdr/launch/recorder.h"
#include "lcdr/launch/supervisor.h"
#include "lcdr/lcmio/node.h"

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

// Decodes HEARTBEAT safely (lcm-gen's decode may throw on a bad count) and validates it
// (lcdr::contract::validateHeartbeat): a bad one is counted, never used.
struct HeartbeatSink {
  std::function<void(const lcdr::heartbeat_t&)> fn;
  std::int64_t bad = 0;
  std::string last_problem{};
  void handle(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    lcdr::heartbeat_t h;
    try {
      if (h.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) {
        reject("it does not decode as heartbeat_t");
        return;
      }
    } catch (const std::exception&) {
      reject("it does not decode as heartbeat_t");
      return;
    }
    const std::string problem = lcdr::contract::validateHeartbeat(h);
    if (!problem.empty()) {
      reject(problem);
      return;
    }
    fn(h);
  }
  void reject(const std::string& problem) {
    ++bad;
    last_problem = problem;
  }
};

// Prints the URL checks' findings; true if there is no error.
bool reportUrlCheck(const lcdr::launch::UrlCheck& check, const std::string& url) {
  for (const auto& e : check.errors) std::cerr << "lcdr-launch: " << url << ": " << e << "\n";
  for (const auto& w : check.warnings) std::cerr << "lcdr-launch: warning: " << url << ": " << w << "\n";
  return check.ok();
}

// lcdr-launch --status: listen for `seconds`, print the health table, name conflicts and the
// silent hosts of `hosts` (the deployment file, if given).
int printStatus(const std::string& url, double seconds, const std::optional<lcdr::launch::HostsFile>& hosts) {
  using lcdr::launch::HealthMonitor;
  const int host_count = hosts ? hosts->lcmHostCount() : 1;
  try {
    lcdr::launch::UrlCheck check = lcdr::launch::checkUrlForHosts(url, host_count);
    if (!reportUrlCheck(check, url)) return 2;
    reportUrlCheck(lcdr::launch::checkMulticastRoute(url, host_count, ""), url);
  } catch (const lcdr::launch::ManifestError& e) {
    std::cerr << "lcdr-launch: " << e.what() << "\n";
    return 2;
  }
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    std::cerr << "lcdr-launch: cannot use LCM on " << url << "\n";
    return 1;
  }
  HealthMonitor monitor;
  HeartbeatSink sink{[&](const lcdr::heartbeat_t& h) { monitor.add(h, monotonicUs()); }};
  lcm.subscribe(lcdr::channels::HEARTBEAT, &HeartbeatSink::handle, &sink);
  const std::int64_t end = monotonicUs() + static_cast<std::int64_t>(seconds * 1e6);
  while (monotonicUs() < end) lcm.handleTimeout(50);
  const auto processes = monitor.snapshot(monotonicUs());
  std::cout << "HEARTBEATs on " << url << " over " << seconds << " s:\n" << HealthMonitor::table(processes);
  for (const auto& c : HealthMonitor::conflicts(processes)) {
    std::string where;
    for (const auto& w : c.where) where += (where.empty() ? "" : ", ") + w;
    std::cout << "conflict: process '" << c.name << "' runs " << c.where.size() << " times: " << where
              << " (one per deployment: stop the extra one, or give the deployments different LCM URLs)\n";
  }
  if (hosts) {
    std::vector<std::string> names;
    for (const auto& h : hosts->hosts)
      if (h.lcm) names.push_back(h.hostname);
    for (const auto& silent : HealthMonitor::silentHosts(processes, names)) {
      const lcdr::launch::HostEntry* h = nullptr;
      for (const auto& e : hosts->hosts)
        if (e.hostname == silent) h = &e;
      std::cout << "warning: host '" << silent << "' (" << h->role << ", " << h->address
                << ") named in " << hosts->source << " is silent: no HEARTBEAT from it (is its launcher running? "
                << "does its multicast route leave on " << h->interface << "? see docs/multihost.md)\n";
    }
  }
  if (sink.bad > 0)
    std::cout << "rejected " << sink.bad << " malformed HEARTBEAT(s); last: " << sink.last_problem << "\n";
  return processes.empty() ? 1 : 0;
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
  std::string status_deployment;
  app.add_option("--deployment", status_deployment,
                 "with --status: the deployment file (deploy/deployment.yaml): its URL, and a warning for each "
                 "of its hosts that is silent");
  bool no_network_check = false;
  app.add_flag("--no-network-check", no_network_check,
               "start even if the start-up check of the LCM URL (ttl, multicast route, interface) fails");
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
    std::optional<HostsFile> hosts;
    try {
      if (!status_deployment.empty()) hosts = loadHostsFile(status_deployment);
    } catch (const ManifestError& e) {
      std::cerr << "lcdr-launch: " << e.what() << "\n";
      return 2;
    }
    const char* env = std::getenv("LCM_DEFAULT_URL");
    return printStatus(!settings.lcm_url.empty() ? settings.lcm_url
                       : env != nullptr && *env != 0 ? std::string(env)
                       : hosts ? hosts->lcm_url
                               : std::string(lcdr::kDefaultLcmUrl),
                       status_seconds, hosts);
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
  // The LCM URL against the deployment's hosts and this host's network, before anything starts
  // (not on a DDS-only host: it is not on the LCM bus).
  try {
    UrlCheck check;
    if (deployment.on_lcm) {
      check = checkUrlForHosts(deployment.lcm_url, deployment.host_count);
      const UrlCheck route = checkMulticastRoute(deployment.lcm_url, deployment.host_count, deployment.host_interface);
      check.errors.insert(check.errors.end(), route.errors.begin(), route.errors.end());
      check.warnings.insert(check.warnings.end(), route.warnings.begin(), route.warnings.end());
    }
    if (!deployment.host_name.empty()) {
      char own[256] = {};
      ::gethostname(own, sizeof own - 1);
      if (deployment.host_name != own)
        check.warnings.push_back("this host is '" + std::string(own) + "' but the deployment file names the " +
                                 deployment.host_role + " host '" + deployment.host_name +
                                 "': HEARTBEATs carry '" + own + "', so --status reports that host as silent");
    }
    if (!reportUrlCheck(check, deployment.lcm_url) && !no_network_check) {
      std::cerr << "lcdr-launch: nothing was started (--no-network-check starts anyway)\n";
      return 2;
    }
    // The cable model is no network matter: a mismatch is always refused.
    const auto cable = cableModelProblems(deployment, deployment.cable_model, settings.config_path);
    for (const auto& problem : cable) std::cerr << "lcdr-launch: " << deployment.source << ": " << problem << "\n";
    if (!cable.empty()) {
      std::cerr << "lcdr-launch: nothing was started\n";
      return 2;
    }
  } catch (const ManifestError& e) {
    std::cerr << "lcdr-launch: " << e.what() << "\n";
    return 2;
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
  // A DDS-only host hears no HEARTBEAT: an in-process bus keeps the loop the same.
  const std::string listen_url = deployment.on_lcm
                                     ? lcdr::lcmio::withReceiveBuffer(deployment.lcm_url, kRecorderReceiveBufferBytes)
                                     : std::string("memq://");
  lcm::LCM lcm(listen_url);
  if (!lcm.good()) {
    std::cerr << "lcdr-launch: cannot use LCM on " << listen_url << "\n";
    return 1;
  }
  // A process's own real-time warning (what it asked for and did not get), printed once.
  std::set<std::string> rt_warned;
  HeartbeatSink sink{[&](const lcdr::heartbeat_t& h) {
    supervisor.heartbeat(HeartbeatSource{h.host, h.pid, h.instance_id, h.name}, h.state);
    if (!h.rt_warning.empty() && rt_warned.insert(h.name + "\n" + h.rt_warning).second)
      supervisor.print("lcdr-launch: '" + h.name + "' (pid " + std::to_string(h.pid) +
                       ") real-time warning: " + h.rt_warning);
  }};
  std::int64_t bad_reported = 0;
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
    if (sink.bad > bad_reported) {   // the first, then at most one line per status interval or 10 s
      const std::int64_t now = monotonicUs();
      static std::int64_t next_bad_report = 0;
      if (now >= next_bad_report) {
        supervisor.print("lcdr-launch: rejected " + std::to_string(sink.bad) + " malformed HEARTBEAT(s) so far; last: " +
                         sink.last_problem);
        bad_reported = sink.bad;
        next_bad_report = now + 10'000'000;
      }
    }
    if (!supervisor.poll(std::chrono::milliseconds(20))) break;
    if (status_interval > 0 && monotonicUs() >= next_status) {
      supervisor.print("lcdr-launch: status: " + supervisor.statusLine() +
                       (sink.bad > 0 ? " | rejected HEARTBEATs " + std::to_string(sink.bad) : std::string()));
      next_status += static_cast<std::int64_t>(status_interval * 1e6);
    }
  }
  supervisor.stop();
  return supervisor.exitCode();
}
