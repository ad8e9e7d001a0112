// lcdr-replay LOG --through estimator|controller|estimator+controller [--out NEWLOG]
//             [--config FILE]
// Feeds a recorded run's inputs through the estimator and/or controller libraries as fast
// as the CPU allows, writes NEWLOG (the recording with the replayed outputs in place of
// the recorded ones, for lcdr-report) and prints the comparison. Exit status like diff's:
// 0 the outputs are identical, 1 they differ, 2 trouble (arguments, config, log).
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>

#include "lcdr/cli/service.h"
#include "lcdr/replay/replay.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-replay: a recorded run through the estimator / controller libraries, compared"};
  std::string log_path, through, out_log, config_path = LCDR_DEFAULT_CONFIG;
  std::string cable_model;
  bool quiet = false;
  app.add_option("log", log_path, "LCM log of a run (lcdr-run's DIR/run.lcmlog, lcdr-launch --record)")->required();
  app.add_option("--through", through, "stages to replay: estimator, controller or estimator+controller")->required();
  app.add_option("--out", out_log, "write the replayed run as a new LCM log");
  app.add_option("--config", config_path, "robot config for the replayed stages (try a change here)")
      ->capture_default_str();
  app.add_option("--cable-model", cable_model,
                 "what the encoders measured: ideal or elastic (default: the run's, from its RUN_MARKER)")
      ->check(CLI::IsMember({"ideal", "elastic"}));
  app.add_flag("--quiet", quiet, "no progress");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  const auto stages = replay::parseStages(through);
  if (!stages) {
    std::cerr << "lcdr-replay: --through must be estimator, controller or estimator+controller, got '" << through
              << "'\n";
    return 2;
  }
  const auto config = cli::loadConfigOrReport("lcdr-replay", config_path);
  if (!config) return 2;
  try {
    replay::ReplayOptions options;
    options.log_path = log_path;
    options.out_log = out_log;
    options.stages = *stages;
    options.config = *config;
    if (!cable_model.empty())
      options.cable_model = cable_model == "ideal" ? config::CableModel::kIdeal : config::CableModel::kElastic;
    if (!quiet) options.progress = [](double f) { std::fprintf(stderr, "lcdr-replay: %3.0f %%\n", 100.0 * f); };
    const replay::ReplayResult r = replay::replayLog(options);
    std::cout << replay::describe(r);
    if (!out_log.empty()) std::cerr << "lcdr-replay: wrote " << out_log << "\n";
    return r.identical() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "lcdr-replay: " << e.what() << "\n";
    return 2;
  }
}
