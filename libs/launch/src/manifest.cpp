#include "lcdr/launch/manifest.h"

#include "lcdr/launch/hosts.h"
#include "lcdr/launch/recorder.h"
#include "realtime_yaml.h"

#include <sched.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

extern char** environ;

namespace lcdr::launch {
namespace {

constexpr const char* kLcmUrlVariable = "LCM_DEFAULT_URL";
constexpr long long kMaxStopGraceMs = 600000;

const std::set<std::string> kTopLevelKeys = {"description", "lcm_url",       "defaults", "processes",
                                             "stop_grace_ms", "deployment", "host"};
const std::set<std::string> kProcessKeys = {"name",      "command",          "required",
                                            "restart",   "restart_limit",    "restart_backoff_s",
                                            "heartbeat", "heartbeat_timeout_s", "startup_timeout_s",
                                            "env",       "realtime"};

std::string listOf(const std::set<std::string>& keys) {
  std::string out;
  for (const auto& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out;
}

// What a node is, for "got ..." in messages.
std::string shown(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing (null)";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  return "a map";
}

bool isProcessName(const std::string& name) {
  if (name.empty()) return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool alnum = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    if (!alnum && (i == 0 || (c != '_' && c != '-' && c != '.'))) return false;
  }
  return true;
}

// Validation of one manifest: every message starts with "<source>:<line>: <key>".
class Parser {
 public:
  explicit Parser(std::string source) : source_(std::move(source)) {}

  Manifest parse(const std::string& text) {
    YAML::Node loaded;
    try {
      loaded = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      throw ManifestError(source_ + ":" + std::to_string(e.mark.line + 1) + ": invalid YAML: " + e.msg);
    }
    const YAML::Node& root = loaded;   // const: lookups never add keys
    Manifest m;
    m.source = source_;
    if (!root.IsDefined() || root.IsNull())
      throw ManifestError(source_ + ": the manifest is empty; expected a map with lcm_url and processes");
    if (!root.IsMap()) fail(root, "the manifest", "must be a map with lcm_url and processes, got " + shown(root));
    checkKeys(root, "", kTopLevelKeys);

    if (root["description"]) m.description = scalar(root["description"], "description");
    hostKeys(root, m);
    if (m.deployment.empty() || root["lcm_url"]) {   // with a deployment file, its lcm_url is the default
      m.lcm_url = scalar(require(root, "lcm_url", ""), "lcm_url");
      if (m.lcm_url.empty()) fail(root["lcm_url"], "lcm_url", "must not be empty, e.g. \"udpm://239.255.76.67:7667?ttl=0\"");
    }
    if (root["defaults"]) m.defaults = defaults(root["defaults"]);
    if (root["stop_grace_ms"]) m.stop_grace = std::chrono::milliseconds(stopGrace(root["stop_grace_ms"]));

    const YAML::Node processes = require(root, "processes", "");
    if (!processes.IsSequence()) fail(processes, "processes", "must be a list of processes, got " + shown(processes));
    if (processes.size() == 0) fail(processes, "processes", "must list at least one process");
    std::map<std::string, std::size_t> names;
    for (std::size_t i = 0; i < processes.size(); ++i) {
      ProcessEntry p = process(processes[i], "processes[" + std::to_string(i) + "]");
      const auto [it, fresh] = names.emplace(p.name, i);
      if (!fresh)
        fail(processes[i]["name"], "processes[" + std::to_string(i) + "].name",
             "'" + p.name + "' is a duplicate: processes[" + std::to_string(it->second) + "] has the same name");
      m.processes.push_back(std::move(p));
    }
    return m;
  }

 private:
  [[noreturn]] void fail(const YAML::Node& node, const std::string& key, const std::string& what) const {
    std::string where = source_;
    if (node.IsDefined() && node.Mark().line >= 0) where += ":" + std::to_string(node.Mark().line + 1);
    throw ManifestError(where + ": " + key + " " + what);
  }

  static std::string join(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
  }

  // Refuses unknown and duplicate keys of the map `node`.
  void checkKeys(const YAML::Node& node, const std::string& parent, const std::set<std::string>& allowed) const {
    std::set<std::string> seen;
    for (const auto& kv : node) {
      const std::string where = parent.empty() ? "the manifest" : parent;
      if (!kv.first.IsScalar()) fail(kv.first, where, "has a key that is not a string: " + shown(kv.first));
      const std::string key = kv.first.Scalar();
      if (allowed.count(key) == 0)
        fail(kv.first, join(parent, key), "is not a known key; valid keys" +
                                              std::string(parent.empty() ? "" : " of a process") + ": " + listOf(allowed));
      if (!seen.insert(key).second) fail(kv.first, join(parent, key), "appears twice");
    }
  }

  YAML::Node require(const YAML::Node& map, const std::string& key, const std::string& parent) const {
    const YAML::Node node = map[key];
    if (!node) fail(map, join(parent, key), "is missing");
    return node;
  }

  std::string scalar(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(node, key, "must be a string, got " + shown(node));
    return node.Scalar();
  }

  // `deployment:` (the shared deployment file, hosts.h) and `host:` (this host's role in it):
  // both or neither.
  void hostKeys(const YAML::Node& root, Manifest& m) const {
    if (root["deployment"]) m.deployment = scalar(root["deployment"], "deployment");
    if (root["host"]) m.host = scalar(root["host"], "host");
    if (m.deployment.empty() != m.host.empty())
      fail(root[m.host.empty() ? "deployment" : "host"], m.host.empty() ? "deployment" : "host",
           "needs " + std::string(m.host.empty() ? "host: ROLE (this host's role in the deployment file)"
                                                 : "deployment: FILE (the deployment file naming the hosts)"));
  }

  std::map<std::string, std::string> defaults(const YAML::Node& node) const {
    if (!node.IsMap()) fail(node, "defaults", "must be a map NAME: value, got " + shown(node));
    std::map<std::string, std::string> out;
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) fail(kv.first, "defaults", "has a key that is not a string: " + shown(kv.first));
      const std::string name = kv.first.Scalar();
      const std::string key = "defaults." + name;
      if (!isVariableName(name)) fail(kv.first, key, "is not a variable name ([A-Za-z_][A-Za-z0-9_]*)");
      if (name == kConfigVariable || name == kBinVariable)
        fail(kv.first, key, "is set by the launcher (--config, --bin-dir) and cannot have a default");
      if (out.count(name) != 0) fail(kv.first, key, "appears twice");
      if (!kv.second.IsScalar())
        fail(kv.second, key, "must be a string, got " + shown(kv.second) + " (write \"\" for an empty value)");
      out[name] = kv.second.Scalar();
    }
    return out;
  }

  long long stopGrace(const YAML::Node& node) const {
    const std::string text = node.IsScalar() ? node.Scalar() : "";
    long long value = 0;
    std::size_t used = 0;
    try {
      value = std::stoll(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (text.empty() || used != text.size() || value <= 0 || value > kMaxStopGraceMs)
      fail(node, "stop_grace_ms", "must be a whole number of milliseconds in 1.." + std::to_string(kMaxStopGraceMs) +
                                      ", got " + shown(node));
    return value;
  }

  // A number in [lo, hi] (YAML scalar), else a ManifestError naming the key.
  double number(const YAML::Node& node, const std::string& key, double lo, double hi) const {
    double v = 0.0;
    std::size_t used = 0;
    const std::string text = node.IsScalar() ? node.Scalar() : "";
    try {
      v = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (text.empty() || used != text.size() || !std::isfinite(v) || v < lo || v > hi) {
      std::ostringstream range;
      range << lo << ".." << hi;
      fail(node, key, "must be a number in " + range.str() + ", got " + shown(node));
    }
    return v;
  }

  ProcessEntry process(const YAML::Node& node, std::string key) const {
    if (!node.IsMap()) fail(node, key, "must be a map with name and command, got " + shown(node));
    const YAML::Node name = node["name"];
    checkKeys(node, name && name.IsScalar() ? key + " (" + name.Scalar() + ")" : key, kProcessKeys);
    ProcessEntry p;
    p.name = scalar(require(node, "name", key), key + ".name");
    if (!isProcessName(p.name))
      fail(name, key + ".name", "must be letters, digits, '_', '-' or '.' (starting with a letter or digit), got " +
                                    shown(name));
    key += " (" + p.name + ")";

    const YAML::Node command = require(node, "command", key);
    if (!command.IsSequence())
      fail(command, key + ".command",
           "must be a list of strings, e.g. [lcdr-sim, --config, \"${LCDR_CONFIG}\"], got " + shown(command));
    if (command.size() == 0) fail(command, key + ".command", "is empty; it needs at least the program");
    for (std::size_t i = 0; i < command.size(); ++i)
      p.command.push_back(scalar(command[i], key + ".command[" + std::to_string(i) + "]"));
    if (p.command[0].empty()) fail(command[0], key + ".command[0]", "(the program) is empty");

    if (node["required"]) {
      const YAML::Node r = node["required"];
      const std::string v = r.IsScalar() ? r.Scalar() : "";
      if (v == "true" || v == "True" || v == "TRUE") p.required = true;
      else if (v == "false" || v == "False" || v == "FALSE") p.required = false;
      else fail(r, key + ".required", "must be true or false, got " + shown(r));
    }
    if (node["restart"]) {
      const YAML::Node r = node["restart"];
      const std::string v = r.IsScalar() ? r.Scalar() : "";
      if (v == "never") p.restart = RestartPolicy::kNever;
      else if (v == "on-failure") p.restart = RestartPolicy::kOnFailure;
      else fail(r, key + ".restart", "must be one of: never, on-failure, got " + shown(r));
    }
    if (node["restart_limit"]) {
      const double v = number(node["restart_limit"], key + ".restart_limit", 0.0, 100.0);
      if (v != static_cast<int>(v))
        fail(node["restart_limit"], key + ".restart_limit", "must be a whole number, got " + shown(node["restart_limit"]));
      p.restart_limit = static_cast<int>(v);
    }
    if (node["restart_backoff_s"])
      p.restart_backoff_s = number(node["restart_backoff_s"], key + ".restart_backoff_s", 0.01, 60.0);
    if ((node["restart_limit"] || node["restart_backoff_s"]) && p.restart != RestartPolicy::kOnFailure)
      fail(node["restart_limit"] ? node["restart_limit"] : node["restart_backoff_s"], key + ".restart",
           "must be on-failure for restart_limit or restart_backoff_s to apply");
    if (node["heartbeat"]) {
      const YAML::Node h = node["heartbeat"];
      const std::string v = h.IsScalar() ? h.Scalar() : "";
      if (v == "true" || v == "True" || v == "TRUE") p.heartbeat = true;
      else if (v == "false" || v == "False" || v == "FALSE") p.heartbeat = false;
      else fail(h, key + ".heartbeat", "must be true or false, got " + shown(h));
    }
    if (node["heartbeat_timeout_s"])
      p.heartbeat_timeout_s = number(node["heartbeat_timeout_s"], key + ".heartbeat_timeout_s", 0.2, 60.0);
    if (node["startup_timeout_s"])
      p.startup_timeout_s = number(node["startup_timeout_s"], key + ".startup_timeout_s", 0.5, 600.0);
    if (node["env"]) {
      const YAML::Node env = node["env"];
      if (!env.IsMap()) fail(env, key + ".env", "must be a map NAME: value, got " + shown(env));
      std::set<std::string> seen;
      for (const auto& kv : env) {
        if (!kv.first.IsScalar()) fail(kv.first, key + ".env", "has a key that is not a string: " + shown(kv.first));
        const std::string var = kv.first.Scalar();
        const std::string var_key = key + ".env." + var;
        if (!isVariableName(var)) fail(kv.first, var_key, "is not a variable name ([A-Za-z_][A-Za-z0-9_]*)");
        if (var == kLcmUrlVariable)
          fail(kv.first, var_key, "is set by the launcher for every process; use lcm_url or --lcm-url");
        if (!seen.insert(var).second) fail(kv.first, var_key, "appears twice");
        if (!kv.second.IsScalar())
          fail(kv.second, var_key, "must be a string, got " + shown(kv.second) + " (write \"\" for an empty value)");
        p.env.emplace_back(var, kv.second.Scalar());
      }
    }
    if (node["realtime"]) p.realtime = parseRealtimeNode(node["realtime"], key + ".realtime", source_);
    return p;
  }

  std::string source_;
};

}  // namespace

Manifest parseManifest(const std::string& yaml_text, const std::string& source) {
  return Parser(source).parse(yaml_text);
}

Manifest loadManifest(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ManifestError("cannot read manifest " + path + ": " + std::strerror(errno));
  std::stringstream text;
  text << in.rdbuf();
  return parseManifest(text.str(), path);
}

bool isVariableName(const std::string& name) {
  if (name.empty()) return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool alpha = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_';
    const bool digit = c >= '0' && c <= '9';
    if (!alpha && !(digit && i > 0)) return false;
  }
  return true;
}

std::map<std::string, std::string> parseSetArguments(const std::vector<std::string>& sets) {
  std::map<std::string, std::string> out;
  for (const auto& s : sets) {
    const std::size_t eq = s.find('=');
    const std::string name = s.substr(0, eq);
    if (eq == std::string::npos || !isVariableName(name))
      throw ManifestError("--set '" + s + "': expected NAME=VALUE with NAME like SIM_MODE ([A-Za-z_][A-Za-z0-9_]*)");
    out[name] = s.substr(eq + 1);
  }
  return out;
}

std::map<std::string, std::string> currentEnvironment() {
  std::map<std::string, std::string> out;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
    const std::string entry = *e;
    const std::size_t eq = entry.find('=');
    if (eq == std::string::npos || eq == 0) continue;
    out.emplace(entry.substr(0, eq), entry.substr(eq + 1));
  }
  return out;
}

std::string expandVariables(const std::string& text, const std::map<std::string, std::string>& variables,
                            const std::string& where) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    if (text.compare(i, 3, "$${") == 0) {   // escaped: a literal "${"
      out += "${";
      i += 3;
      continue;
    }
    if (text.compare(i, 2, "${") != 0) {
      out += text[i++];
      continue;
    }
    const std::size_t close = text.find('}', i + 2);
    if (close == std::string::npos)
      throw ManifestError(where + ": '${' without a closing '}' in '" + text + "' (write $${ for a literal ${)");
    const std::string name = text.substr(i + 2, close - i - 2);
    if (!isVariableName(name))
      throw ManifestError(where + ": '${" + name + "}' in '" + text +
                          "' is not a variable name ([A-Za-z_][A-Za-z0-9_]*; write $${ for a literal ${)");
    const auto it = variables.find(name);
    if (it == variables.end())
      throw ManifestError(where + ": undefined variable ${" + name + "} in '" + text + "'; define it with --set " +
                          name + "=VALUE, in the environment, or under the manifest's defaults");
    out += it->second;
    i = close + 1;
  }
  return out;
}

std::map<std::string, std::string> deploymentVariables(const Manifest& manifest, const LaunchSettings& settings) {
  std::map<std::string, std::string> vars = manifest.defaults;
  for (const auto& [name, value] : settings.environment) vars[name] = value;
  for (const auto& [name, value] : settings.sets) {
    if (name == kConfigVariable) throw ManifestError("--set " + name + ": use --config FILE to choose the config");
    if (name == kBinVariable) throw ManifestError("--set " + name + ": use --bin-dir DIR to choose the executables");
    vars[name] = value;
  }
  vars[kConfigVariable] = settings.config_path;
  vars[kBinVariable] = settings.bin_dir;
  return vars;
}

std::string chooseLcmUrl(const std::string& manifest_url, const std::string& env_url, const std::string& flag_url) {
  if (!flag_url.empty()) return flag_url;
  if (!env_url.empty()) return env_url;
  return manifest_url;
}

std::string resolveProgram(const std::string& program, const std::string& bin_dir, const std::string& path) {
  if (program.find('/') != std::string::npos) return program;
  if (program.compare(0, 5, "lcdr-") == 0 && !bin_dir.empty())
    return bin_dir + (bin_dir.back() == '/' ? "" : "/") + program;
  std::size_t begin = 0;
  while (begin <= path.size()) {
    std::size_t end = path.find(':', begin);
    if (end == std::string::npos) end = path.size();
    const std::string dir = end == begin ? "." : path.substr(begin, end - begin);   // "" is the cwd
    const std::string candidate = dir + "/" + program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    begin = end + 1;
  }
  return program;   // not found: the supervisor refuses to start it, naming it
}

std::optional<HostsFile> manifestHosts(const Manifest& manifest, const std::map<std::string, std::string>& variables) {
  if (manifest.deployment.empty()) return std::nullopt;
  std::string path = expandVariables(manifest.deployment, variables, manifest.source + ": deployment");
  if (path.empty()) throw ManifestError(manifest.source + ": deployment expands to an empty path");
  const auto slash = manifest.source.rfind('/');
  if (path[0] != '/' && slash != std::string::npos) path = manifest.source.substr(0, slash + 1) + path;
  HostsFile hosts = loadHostsFile(path);
  if (hosts.find(manifest.host) == nullptr)
    throw ManifestError(manifest.source + ": host '" + manifest.host + "' is not a role of " + path +
                        "; its roles: " + hosts.roles());
  return hosts;
}

namespace {

// The host variables sit above the manifest's defaults and below the environment and --set.
std::map<std::string, std::string> withHostVariables(const Manifest& manifest, const LaunchSettings& settings,
                                                     std::optional<HostsFile>& hosts) {
  Manifest lowest = manifest;
  hosts = manifestHosts(manifest, deploymentVariables(manifest, settings));
  if (hosts)
    for (const auto& [name, value] : hostVariables(*hosts, manifest.host)) lowest.defaults[name] = value;
  return deploymentVariables(lowest, settings);
}

}  // namespace

Deployment resolveDeployment(const Manifest& manifest, const LaunchSettings& settings) {
  std::optional<HostsFile> hosts;
  const std::map<std::string, std::string> vars = withHostVariables(manifest, settings, hosts);
  const std::string& src = manifest.source;

  Deployment d;
  d.source = src;
  d.stop_grace = manifest.stop_grace;
  if (hosts) {
    const HostEntry& own = *hosts->find(manifest.host);
    d.host_count = hosts->lcmHostCount();
    d.host_role = own.role;
    d.host_interface = own.lcm ? own.interface : "";
    d.host_name = own.hostname;
    d.cable_model = hosts->cable_model;
    d.on_lcm = own.lcm;
    for (const auto& h : hosts->hosts)
      if (h.lcm) d.host_names.push_back(h.hostname);
  }
  const std::string manifest_url = manifest.lcm_url.empty() && hosts
                                       ? hosts->lcm_url
                                       : expandVariables(manifest.lcm_url, vars, src + ": lcm_url");
  const auto env_url = settings.environment.find(kLcmUrlVariable);
  d.lcm_url = chooseLcmUrl(manifest_url, env_url == settings.environment.end() ? "" : env_url->second,
                           settings.lcm_url);
  if (d.lcm_url.find("://") == std::string::npos) {
    const std::string from = !settings.lcm_url.empty() ? "--lcm-url"
                             : d.lcm_url != manifest_url ? "$LCM_DEFAULT_URL"
                                                         : src + ": lcm_url";
    throw ManifestError(from + ": expected an LCM URL like udpm://239.255.76.67:7667?ttl=0, got '" + d.lcm_url + "'");
  }

  const auto path = settings.environment.find("PATH");
  const int online_cpus = onlineCpuCount();
  for (std::size_t i = 0; i < manifest.processes.size(); ++i) {
    const ProcessEntry& p = manifest.processes[i];
    const std::string key = src + ": processes[" + std::to_string(i) + "] (" + p.name + ")";
    ProcessSpec spec;
    spec.name = p.name;
    spec.required = p.required;
    spec.restart.on_failure = p.restart == RestartPolicy::kOnFailure;
    spec.restart.limit = p.restart_limit;
    spec.restart.backoff = std::chrono::milliseconds(static_cast<long>(p.restart_backoff_s * 1000.0));
    spec.heartbeat_timeout =
        p.heartbeat ? std::chrono::milliseconds(static_cast<long>(p.heartbeat_timeout_s * 1000.0)) : std::chrono::milliseconds(0);
    spec.startup_timeout = std::chrono::milliseconds(static_cast<long>(p.startup_timeout_s * 1000.0));
    for (std::size_t k = 0; k < p.command.size(); ++k)
      spec.argv.push_back(expandVariables(p.command[k], vars, key + ".command[" + std::to_string(k) + "]"));
    if (spec.argv[0].empty())
      throw ManifestError(key + ".command[0]: the program '" + p.command[0] + "' expands to an empty string");
    spec.argv[0] = resolveProgram(spec.argv[0], settings.bin_dir,
                                  path == settings.environment.end() ? "/usr/bin:/bin" : path->second);
    spec.env.push_back(std::string(kLcmUrlVariable) + "=" + d.lcm_url);
    for (const auto& [name, value] : p.env)
      spec.env.push_back(name + "=" + expandVariables(value, vars, key + ".env." + name));
    checkCpusPresent(p.realtime, key, online_cpus);
    spec.realtime = p.realtime;
    if (!spec.realtime.policy_text.empty())
      resolveRealtimePolicy(spec.realtime, expandVariables(p.realtime.policy_text, vars, key + ".realtime.policy"), key);
    for (auto& e : realtimeEnvironment(spec.realtime)) spec.env.push_back(std::move(e));   // as resolved
    d.processes.push_back(std::move(spec));
  }
  return d;
}

void addRecorder(Deployment& deployment, const std::string& log_path, const std::string& logger) {
  ProcessSpec spec;
  spec.name = "recorder";
  // All channels, with the help it needs to keep up (recorder.h).
  // What each process will run with: its own request, or the launcher's scheduling, which a
  // process without `policy:` inherits (e.g. under `chrt -f 10 lcdr-launch ...`).
  RealtimeRequest inherited;
  sched_param param{};
  const int own = ::sched_getscheduler(0) & ~SCHED_RESET_ON_FORK;
  if ((own == SCHED_FIFO || own == SCHED_RR) && ::sched_getparam(0, &param) == 0) {
    inherited.policy = own == SCHED_FIFO ? SchedPolicy::kFifo : SchedPolicy::kRr;
    inherited.priority = param.sched_priority;
  }
  std::vector<RealtimeRequest> chain;
  for (const auto& p : deployment.processes)
    chain.push_back(p.realtime.policy == SchedPolicy::kInherit ? inherited : p.realtime);
  spec.argv = recorderCommand(logger, deployment.lcm_url, log_path, defaultChrt(),
                              recorderPriority(lowestRealtimePriority(chain)))
                  .argv;
  spec.env.push_back(std::string(kLcmUrlVariable) + "=" + deployment.lcm_url);
  spec.required = false;   // a recorder that dies is reported; the robot keeps running
  spec.heartbeat_timeout = std::chrono::milliseconds(0);   // lcm-logger publishes no HEARTBEAT
  deployment.processes.insert(deployment.processes.begin(), std::move(spec));
}

std::string shellQuote(const std::string& word) {
  if (word.empty()) return "''";
  bool safe = true;
  for (const char c : word) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    std::strchr("_@%+=:,./-", c) != nullptr;
    safe = safe && ok;
  }
  if (safe) return word;
  std::string out = "'";
  for (const char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string describeDeployment(const Deployment& deployment) {
  std::string out = "lcm_url: " + deployment.lcm_url + "\n";
  const std::string url_prefix = std::string(kLcmUrlVariable) + "=";
  for (const auto& p : deployment.processes) {
    out += p.name + (p.required ? " (required" : " (not required");
    if (p.restart.on_failure) out += ", restart on-failure up to " + std::to_string(p.restart.limit);
    out += "):";
    for (const auto& e : p.env) {
      if (e.compare(0, url_prefix.size(), url_prefix) == 0 || isRealtimeEnvironment(e)) continue;
      const std::size_t eq = e.find('=');
      out += " " + e.substr(0, eq + 1) + shellQuote(e.substr(eq + 1));
    }
    for (const auto& a : p.argv) out += " " + shellQuote(a);
    out += "\n";
    if (!p.realtime.empty()) out += "    realtime: " + describeRealtime(p.realtime) + "\n";
  }
  return out;
}

}  // namespace lcdr::launch
