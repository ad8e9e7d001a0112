// lcdr-estimator: CABLE_STATE in, POSE_ESTIMATE out (docs/architecture.md, estimator).
// All logic is in libs/estimation (Estimator, EstimatorNode); this file parses the
// command line, loads the config and runs the node.
//
// Exit status: 0 stopped by SIGINT/SIGTERM, 1 run-time failure (e.g. LCM cannot open),
// 2 bad arguments or configuration.
#include <cstdio>
#include <exception>
#include <iostream>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "lcdr/cli/service.h"
#include "lcdr/config/config.h"
#include "lcdr/estimation/estimator_node.h"
#include "lcdr/lcmio/node.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-estimator: platform position from the winch lengths (CABLE_STATE in, POSE_ESTIMATE out)",
               "lcdr-estimator"};
  cli::ServiceArgs args{LCDR_DEFAULT_CONFIG, "", "estimator"};
  cli::addServiceOptions(app, args);
  std::string cable_model;
  cli::addCableModelOption(app, cable_model);
  if (const auto code = cli::parse(app, argc, argv, args)) return *code;
  const std::string& config_path = args.config_path;

  config::LcdrConfig config;
  try {
    config = config::loadConfig(config_path);
    cli::applyCableModelOption(config, cable_model);
    estimation::Estimator probe(config);   // refuses unusable estimator settings up front
  } catch (const config::ConfigError& e) {
    std::cerr << "lcdr-estimator: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::cerr << "lcdr-estimator: " << config_path << ": " << e.what() << "\n";
    return cli::kExitUsage;
  }

  try {
    lcmio::installStopSignals();
    lcmio::Node node(args.name, lcmio::lcmUrl(args.lcm_url));
    estimation::EstimatorNode estimator(config, node);
    std::fprintf(stderr, "lcdr-estimator: %d winches, sigma %.3g m, stretch compensation %s, on %s\n",
                 estimator.estimator().model().numWinches(), estimator.estimator().sigma()[0],
                 config.estimator.compensate_stretch ? "on" : "off", node.url().c_str());
    estimator.run();
    const auto& c = node.counters();
    std::fprintf(stderr, "lcdr-estimator: %lld estimates (%lld degraded, %lld lost), %lld rejected messages\n",
                 static_cast<long long>(c.value("estimates")), static_cast<long long>(c.value("degraded")),
                 static_cast<long long>(c.value("lost")), static_cast<long long>(c.value("rejected_msgs")));
  } catch (const std::exception& e) {
    std::cerr << "lcdr-estimator: " << e.what() << "\n";
    return cli::kExitRuntime;
  }
  return 0;
}
