// lcdr-controller: feedback linearisation + PID (Eq. 19) with the optimal positive
// tension distribution (Eq. 22). POSE_ESTIMATE, TRAJECTORY, CONTROL_MODE in; CABLE_CMD,
// CONTROLLER_STATUS out. The logic is in libs/control.
#include <exception>
#include <iostream>

#include "lcdr/cli/service.h"
#include "lcdr/control/controller_node.h"
#include "lcdr/lcmio/node.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-controller: FL + PID control with optimal tension distribution for the LCDR", "lcdr-controller"};
  cli::ServiceArgs args{LCDR_DEFAULT_CONFIG, "", "controller"};
  cli::addServiceOptions(app, args);
  std::string cable_model;
  cli::addCableModelOption(app, cable_model);   // for the controller's own kinematics
  if (const auto code = cli::parse(app, argc, argv, args)) return *code;
  auto config = cli::loadConfigOrReport("lcdr-controller", args.config_path);
  if (!config) return cli::kExitUsage;
  cli::applyCableModelOption(*config, cable_model);
  try {
    lcmio::installStopSignals();
    lcmio::Node node(args.name, lcmio::lcmUrl(args.lcm_url));
    control::ControllerNode controller(*config, node);
    std::cerr << "lcdr-controller: running on " << node.url() << ", stretch compensation "
              << (config->estimator.compensate_stretch ? "on" : "off") << "\n";
    controller.run();
  } catch (const std::exception& e) {
    std::cerr << "lcdr-controller: " << e.what() << "\n";
    return cli::kExitRuntime;
  }
  return 0;
}
