// Deployment manifests (deploy/*.yaml): which processes to start, with which arguments,
// on which LCM URL. The schema is documented in deploy/README.md.
//
// Three steps, each its own function so that tests and tools call them separately:
//   1. parseManifest / loadManifest: YAML -> Manifest, validating every key. Values are
//      kept as written ("${SIM_MODE}" is not expanded yet).
//   2. Variables: the manifest's `defaults`, then the launcher's environment, then
//      `--set NAME=VALUE`, then the launcher's own LCDR_CONFIG and LCDR_BIN (highest).
//   3. resolveDeployment: expands ${NAME} in lcm_url, commands and env, resolves the
//      executables and chooses the LCM URL (manifest < $LCM_DEFAULT_URL < --lcm-url).
// Every problem is a ManifestError whose message names the file, the key and the value.
#pragma once

#include <chrono>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "lcdr/launch/hosts.h"
#include "lcdr/launch/realtime.h"
#include "lcdr/launch/supervisor.h"

namespace lcdr::launch {

/// A bad manifest, variable or launcher argument: lcdr-launch exits with code 2.
class ManifestError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What to do when a process fails: `never` restart it, or restart it `on-failure`
/// (a non-zero exit, a signal, or no HEARTBEAT in time) after a back-off, up to a limit.
enum class RestartPolicy { kNever, kOnFailure };

/// One entry of `processes:`, as written (unexpanded).
struct ProcessEntry {
  std::string name;                                         // unique, [A-Za-z0-9][A-Za-z0-9_.-]*
  std::vector<std::string> command;                         // argv, command[0] the program
  bool required = true;                                     // its exit ends the deployment
  RestartPolicy restart = RestartPolicy::kNever;
  int restart_limit = 3;                                    // restart_limit
  double restart_backoff_s = 0.5;                           // restart_backoff_s, doubled per restart (max 10 s)
  bool heartbeat = true;                                    // it publishes HEARTBEAT: watch it
  double heartbeat_timeout_s = 1.0;                         // silent longer than this: failed
  double startup_timeout_s = 10.0;                          // no first HEARTBEAT within this: failed
  std::vector<std::pair<std::string, std::string>> env;     // extra environment, in order
  RealtimeRequest realtime;                                 // realtime: (realtime.h)
};

struct Manifest {
  std::string source;                                       // file name, for messages
  std::string description;
  std::string lcm_url;                                      // as written (may hold ${...})
  std::map<std::string, std::string> defaults;              // lowest-priority variables
  std::vector<ProcessEntry> processes;
  std::chrono::milliseconds stop_grace{3000};               // SIGTERM -> SIGKILL
  // Several hosts (hosts.h): the deployment file (may hold ${...}; relative to the manifest's
  // directory) and this host's role in it; both empty for a one-host manifest.
  std::string deployment;
  std::string host;
};

/// Parses and validates manifest text. `source` names it in messages.
Manifest parseManifest(const std::string& yaml_text, const std::string& source = "<manifest>");
/// Reads and parses a manifest file.
Manifest loadManifest(const std::string& path);

/// The names the launcher defines itself; `defaults:` and --set may not define them.
inline constexpr const char* kConfigVariable = "LCDR_CONFIG";   // --config
inline constexpr const char* kBinVariable = "LCDR_BIN";         // --bin-dir

/// True for a valid variable name: [A-Za-z_][A-Za-z0-9_]*.
bool isVariableName(const std::string& name);

/// Parses --set arguments "NAME=VALUE" (VALUE may be empty or contain '='); a later
/// --set of the same NAME wins. Throws ManifestError naming the bad argument.
std::map<std::string, std::string> parseSetArguments(const std::vector<std::string>& sets);

/// The current process environment as a map.
std::map<std::string, std::string> currentEnvironment();

/// Expands ${NAME} in `text` from `variables`. "$${" gives a literal "${"; any other '$'
/// is kept as is (so "sh -c 'echo $$'" needs no escaping). Single pass: a value is
/// inserted literally, never expanded again. `where` names the key in messages
/// ("deploy/sim.yaml: processes[0] (sim).command[2]"). Throws ManifestError for an
/// undefined variable, a missing '}' or a bad name.
std::string expandVariables(const std::string& text, const std::map<std::string, std::string>& variables,
                            const std::string& where);

/// How the launcher was asked to run the manifest.
struct LaunchSettings {
  std::string config_path;                          // ${LCDR_CONFIG}
  std::string bin_dir;                              // ${LCDR_BIN}; where lcdr-* are found
  std::map<std::string, std::string> sets;          // --set NAME=VALUE
  std::string lcm_url;                              // --lcm-url ("" = not given)
  std::map<std::string, std::string> environment;   // the launcher's environment
};

/// The variables for expansion, lowest to highest priority: manifest defaults, the
/// deployment file's host variables (hostVariables(), multi-host manifests), the environment, --set, LCDR_CONFIG and LCDR_BIN. Throws if --set names LCDR_CONFIG or
/// LCDR_BIN (use --config / --bin-dir).
std::map<std::string, std::string> deploymentVariables(const Manifest& manifest, const LaunchSettings& settings);

/// The LCM URL: `flag_url` (--lcm-url) if not empty, else `env_url` ($LCM_DEFAULT_URL)
/// if not empty, else the manifest's (expanded) lcm_url.
std::string chooseLcmUrl(const std::string& manifest_url, const std::string& env_url, const std::string& flag_url);

/// Finds the program of a command: a name with a '/' is used as is; a bare "lcdr-*" is
/// `bin_dir`/lcdr-*; another bare name is looked up in `path` (':'-separated, like
/// $PATH) and kept bare if not found (the launcher then refuses to start it).
std::string resolveProgram(const std::string& program, const std::string& bin_dir, const std::string& path);

/// A manifest ready to run.
struct Deployment {
  std::string source;
  std::string lcm_url;                     // chosen URL; every child gets it as LCM_DEFAULT_URL
  std::vector<ProcessSpec> processes;      // argv[0] resolved; env holds LCM_DEFAULT_URL first
  std::chrono::milliseconds stop_grace{3000};
  // From the deployment file (hosts.h); one host and no names without one.
  int host_count = 1;
  std::string host_role;                   // this host's role
  std::string host_interface;              // this host's LAN interface for LCM multicast
  std::string host_name;                   // the host name the file gives this host
  std::vector<std::string> host_names;     // every LCM host's name (for --status)
  std::string cable_model;                 // the deployment file's cable_model ("" = not set)
  bool on_lcm = true;                      // false: this host is DDS only (lcm: false), no LCM checks
};

/// The deployment file a manifest names, its path resolved (relative to the manifest's
/// directory) and loaded; nullopt for a one-host manifest. Throws ManifestError.
std::optional<HostsFile> manifestHosts(const Manifest& manifest, const std::map<std::string, std::string>& variables);

/// Expands and resolves `manifest` with `settings`. Throws ManifestError.
Deployment resolveDeployment(const Manifest& manifest, const LaunchSettings& settings);

/// Adds `logger` (lcm-logger) recording every channel of the deployment's URL into
/// `log_path` as the first process, not required: `lcdr-launch --record FILE`. Its priority
/// is below every real-time process of the deployment (recorderPriority, recorder.h).
void addRecorder(Deployment& deployment, const std::string& log_path, const std::string& logger);

/// The resolved commands, one line per process, shell-quoted so they can be pasted
/// (what `lcdr-launch --dry-run` prints):
///   lcm_url: udpm://239.255.76.67:7667?ttl=0
///   sim (required): /…/bin/lcdr-sim --mode lockstep …
std::string describeDeployment(const Deployment& deployment);

/// `word` quoted for a POSIX shell if it needs quoting.
std::string shellQuote(const std::string& word);

}  // namespace lcdr::launch
