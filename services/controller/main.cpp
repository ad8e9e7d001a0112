// lcdr-controller: feedback linearisation + PID (Eq. 19) with the optimal positive
// tension distribution (Eq. 22). POSE_ESTIMATE, TRAJECTORY, CONTROL_MODE in; CABLE_CMD,
// CONTROLLER_STATUS out. The logic is in libs/control.
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "lcdr/config/config.h"
#include "lcdr/control/controller_node.h"
#include "lcdr/lcmio/node.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-controller: FL + PID control with optimal tension distribution for the LCDR"};
  std::string config_path = LCDR_DEFAULT_CONFIG, lcm_url, name = "controller";
  app.add_option("--config", config_path, "robot configuration (YAML)")->capture_default_str();
  app.add_option("--lcm-url", lcm_url, "LCM URL (default: $LCM_DEFAULT_URL, else loopback ttl=0)");
  app.add_option("--name", name, "process name in HEARTBEAT")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  config::LcdrConfig config;
  try {
    config = config::loadConfig(config_path);
  } catch (const config::ConfigError& e) {
    std::cerr << "lcdr-controller: " << e.what() << "\n";
    return 2;
  }
  try {
    lcmio::installStopSignals();
    lcmio::Node node(name, lcmio::lcmUrl(lcm_url));
    control::ControllerNode controller(config, node);
    std::cerr << "lcdr-controller: running on " << node.url() << "\n";
    controller.run();
  } catch (const std::exception& e) {
    std::cerr << "lcdr-controller: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
