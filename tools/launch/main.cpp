// lcdr-launch: starts the processes of a deployment manifest (deploy/*.yaml), prefixes
// their output with their names, and stops them all (SIGTERM, grace, SIGKILL) on
// SIGINT/SIGTERM/SIGHUP or when a required process exits. The logic is in libs/launch;
// this file parses the command line. Exit codes: 0 (stopped on request, or a required
// process finished with 0), 1 (a process could not be started or a required one
// failed), 2 (bad arguments or manifest).
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lcdr/launch/manifest.h"
#include "lcdr/launch/supervisor.h"

namespace {

// The directory of this executable: where the other lcdr-* are built.
std::string ownDirectory() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : self.parent_path().string();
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
  app.add_option("manifest", manifest_path, "deployment manifest (YAML), e.g. deploy/sim.yaml")->required();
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

  Deployment deployment;
  try {
    settings.sets = parseSetArguments(sets);
    settings.environment = currentEnvironment();
    deployment = resolveDeployment(loadManifest(manifest_path), settings);
    if (!record.empty()) addRecorder(deployment, record, LCDR_LCM_LOGGER);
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
  try {
    supervisor.start();
  } catch (const LaunchError& e) {
    std::cerr << "lcdr-launch: " << e.what() << "\n";
    return supervisor.exitCode();
  }
  const std::size_t n = deployment.processes.size();
  supervisor.print("lcdr-launch: started " + std::to_string(n) + (n == 1 ? " process" : " processes") + " of " +
                   deployment.source + " on " + deployment.lcm_url + ": " + supervisor.startedLine());
  for (;;) {
    if (const int signal = pendingStopSignal(); signal != 0) {
      supervisor.stop("received " + signalName(signal));
      break;
    }
    if (!supervisor.poll(std::chrono::milliseconds(100))) break;
  }
  supervisor.stop();
  return supervisor.exitCode();
}
