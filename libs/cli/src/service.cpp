#include "lcdr/cli/service.h"

#include <algorithm>
#include <iostream>

namespace lcdr::cli {

void addServiceOptions(CLI::App& app, ServiceArgs& args) {
  app.add_option("--config", args.config_path, "robot configuration (YAML)")->capture_default_str();
  app.add_option("--lcm-url", args.lcm_url, "LCM URL (default: $LCM_DEFAULT_URL, else loopback ttl=0)");
  app.add_option("--name", args.name, "process name in HEARTBEAT")->capture_default_str();
}

void addCableModelOption(CLI::App& app, std::string& value) {
  app.add_option("--cable-model", value,
                 "what the encoders measure: ideal (inextensible cables, the geometric length: no stretch "
                 "compensation) or elastic (the unstretched pay-out: compensate); default: "
                 "estimator.compensate_stretch of the config")
      ->check(CLI::IsMember({"ideal", "elastic"}));
}

void applyCableModelOption(config::LcdrConfig& config, const std::string& value) {
  if (value == "ideal") config::applyCableModel(config, config::CableModel::kIdeal);
  if (value == "elastic") config::applyCableModel(config, config::CableModel::kElastic);
}

std::optional<int> parse(CLI::App& app, int argc, char** argv, const ServiceArgs& args) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);   // prints the help, or the error to stderr
    return code == 0 ? 0 : kExitUsage;
  }
  if (args.name.empty()) {
    std::cerr << app.get_name() << ": --name must not be empty\n";
    return kExitUsage;
  }
  return std::nullopt;
}

bool parseArgs(CLI::App& app, const std::vector<std::string>& args, const std::string& program, int* exit_code,
               std::ostream& out, std::ostream& err) {
  // CLI11 takes a vector of arguments last first, without the program.
  std::vector<std::string> reversed(args.begin() + (args.empty() ? 0 : 1), args.end());
  std::reverse(reversed.begin(), reversed.end());
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    *exit_code = 0;
    return false;
  } catch (const CLI::ParseError& e) {
    err << program << ": " << e.what() << "\n";
    *exit_code = kExitUsage;
    return false;
  }
  return true;
}

std::optional<config::LcdrConfig> loadConfigOrReport(const std::string& program, const std::string& path) {
  try {
    return config::loadConfig(path);
  } catch (const config::ConfigError& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return std::nullopt;
  }
}

}  // namespace lcdr::cli
