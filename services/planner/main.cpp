// lcdr-planner: the mission planner. Consumes MISSION_REQUEST and POSE_ESTIMATE; publishes
// TRAJECTORY, PLANNER_STATUS and HEARTBEAT. All logic is in libs/planning (planner.h,
// planner_node.h); this file parses the command line.
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "lcdr/config/config.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/planning/planner_node.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-planner: plans and checks the LCDR's missions (MISSION_REQUEST in, TRAJECTORY and "
               "PLANNER_STATUS out)"};
  std::string config_path = LCDR_DEFAULT_CONFIG;
  std::string lcm_url, name = "planner";
  app.add_option("--config", config_path, "robot configuration (YAML)")->capture_default_str();
  app.add_option("--lcm-url", lcm_url, "LCM URL (default: $LCM_DEFAULT_URL, else loopback ttl=0)");
  app.add_option("--name", name, "process name in HEARTBEAT")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  config::LcdrConfig config;
  try {
    config = config::loadConfig(config_path);
  } catch (const config::ConfigError& e) {
    std::cerr << "lcdr-planner: " << e.what() << "\n";
    return 2;
  }

  try {
    lcmio::installStopSignals();
    lcmio::Node node(name, lcmio::lcmUrl(lcm_url));
    planning::PlannerNodeOptions options;
    // Trajectory ids above those of any earlier run of the planner (see Planner).
    options.first_trajectory_id = lcmio::wallUtime();
    planning::PlannerNode planner(config, node, options);
    std::fprintf(stderr, "lcdr-planner: '%s' on %s\n", name.c_str(), node.url().c_str());
    planner.run();
    std::fprintf(stderr, "lcdr-planner: %lld requests, %lld accepted, %lld rejected, %lld rejected messages\n",
                 static_cast<long long>(node.counters().value("requests")),
                 static_cast<long long>(node.counters().value("accepted")),
                 static_cast<long long>(node.counters().value("rejected")),
                 static_cast<long long>(node.counters().value("rejected_msgs")));
  } catch (const config::ConfigError& e) {
    std::cerr << "lcdr-planner: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "lcdr-planner: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
