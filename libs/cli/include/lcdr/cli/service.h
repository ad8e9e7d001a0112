// The command line every LCDR process shares: --config, --lcm-url, --name, and one rule
// for exit codes (0 help, 2 bad arguments or config, 1 run-time failure).
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lcdr/config/config.h"

namespace lcdr::cli {

inline constexpr int kExitRuntime = 1;
inline constexpr int kExitUsage = 2;

struct ServiceArgs {
  std::string config_path;   ///< defaults to the repository's config/lcdr.yaml
  std::string lcm_url;       ///< empty: $LCM_DEFAULT_URL, else the loopback default
  std::string name;          ///< process name in HEARTBEAT
};

/// Adds --config, --lcm-url and --name to `app`, with `args`' values as defaults.
void addServiceOptions(CLI::App& app, ServiceArgs& args);

/// Adds --cable-model (ideal | elastic: what the encoders measure) for the readers of cable
/// lengths; `value` stays empty if it is not given.
void addCableModelOption(CLI::App& app, std::string& value);
/// Applies a --cable-model value (config::applyCableModel); empty: the config as it is.
void applyCableModelOption(config::LcdrConfig& config, const std::string& value);

/// Parses; returns an exit code to return from main() (0 after --help, kExitUsage on an
/// error, which CLI11 has printed), or nothing to go on. Also refuses an empty --name.
std::optional<int> parse(CLI::App& app, int argc, char** argv, const ServiceArgs& args);

/// Parses a tool's command line given as strings (args[0] is the program, as argv[0]; the
/// tools take args so that tests can call them in process). Returns true to go on; else
/// false with *exit_code set: 0 after --help (the help printed on `out`), kExitUsage on an
/// error (printed on `err` as "<program>: <what CLI11 says>").
bool parseArgs(CLI::App& app, const std::vector<std::string>& args, const std::string& program, int* exit_code,
               std::ostream& out, std::ostream& err);

/// Loads the config; on a ConfigError prints "<program>: <message>" and returns nothing.
std::optional<config::LcdrConfig> loadConfigOrReport(const std::string& program, const std::string& path);

}  // namespace lcdr::cli
