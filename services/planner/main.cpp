// lcdr-planner: the mission planner. Consumes MISSION_REQUEST and POSE_ESTIMATE; publishes
// TRAJECTORY, PLANNER_STATUS and HEARTBEAT. All logic is in libs/planning (planner.h,
// planner_node.h); this file parses the command line.
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "lcdr/cli/service.h"
#include "lcdr/config/config.h"
#include "lcdr/lcmio/node.h"
#include "lcdr/planning/planner_node.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-planner: plans and checks the LCDR's missions (MISSION_REQUEST in, TRAJECTORY and "
               "PLANNER_STATUS out)", "lcdr-planner"};
  cli::ServiceArgs args{LCDR_DEFAULT_CONFIG, "", "planner"};
  cli::addServiceOptions(app, args);
  if (const auto code = cli::parse(app, argc, argv, args)) return *code;
  const auto loaded = cli::loadConfigOrReport("lcdr-planner", args.config_path);
  if (!loaded) return cli::kExitUsage;
  const config::LcdrConfig& config = *loaded;

  try {
    lcmio::installStopSignals();
    lcmio::Node node(args.name, lcmio::lcmUrl(args.lcm_url));
    planning::PlannerNodeOptions options;
    // Trajectory ids above those of any earlier run of the planner (see Planner).
    options.first_trajectory_id = lcmio::wallUtime();
    planning::PlannerNode planner(config, node, options);
    std::fprintf(stderr, "lcdr-planner: '%s' on %s\n", args.name.c_str(), node.url().c_str());
    planner.run();
    std::fprintf(stderr, "lcdr-planner: %lld requests, %lld accepted, %lld rejected, %lld rejected messages\n",
                 static_cast<long long>(node.counters().value("requests")),
                 static_cast<long long>(node.counters().value("accepted")),
                 static_cast<long long>(node.counters().value("rejected")),
                 static_cast<long long>(node.counters().value("rejected_msgs")));
  } catch (const config::ConfigError& e) {
    std::cerr << "lcdr-planner: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "lcdr-planner: " << e.what() << "\n";
    return cli::kExitRuntime;
  }
  return 0;
}
