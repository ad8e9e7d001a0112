// lcdr-run SCENARIO.yaml --out DIR [--deploy MANIFEST] [--mode lockstep|realtime]
//         [--floor-us N] [--path-bound-mm X]: runs one experiment on a deployment (the
// simulator in lockstep by default), records it (DIR/run.lcmlog) and writes its report
// (DIR/report.md, metrics.json, PNGs; the same as lcdr-report on the log). Exit 0 only when
// the mission was completed (libs/runlog/include/lcdr/runlog/analysis.h); 1 when it was not,
// with the reasons on stderr and a FAILED line at the top of report.md; 2 set-up errors.
#include <unistd.h>

#include <climits>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "lcdr/config/config.h"
#include "lcdr/experiment/runner.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-run: run a scenario (mission, disturbance) on a deployment and write its metrics"};
  experiment::RunOptions options;
  const std::filesystem::path source_dir = std::filesystem::path(LCDR_DEFAULT_CONFIG).parent_path().parent_path();
  options.manifest = (source_dir / "deploy" / "sim.yaml").string();
  app.add_option("scenario", options.scenario_path, "scenario file (config/scenarios/*.yaml)")->required();
  app.add_option("--out", options.out_dir, "output directory (run.lcmlog, report.md, metrics.json, PNGs, logs)")->required();
  app.add_option("--deploy", options.manifest, "deployment manifest, or inprocess (libs/composition)")
      ->capture_default_str();
  app.add_option("--sim-config", options.sim_config_path,
                 "the simulated robot's own complete config (default: the chain's; SIM_CONFIG of the manifest)");
  app.add_option("--lcm-url", options.lcm_url, "LCM URL (default: a private loopback port, ttl=0)");
  app.add_option("--dds-domain", options.dds_domain,
                 "DDS domain of the deployment's bridge (default: derived from the LCM port, 100..159)")
      ->check(CLI::Range(0, 232));
  app.add_option("--timeout", options.timeout_s, "wall-clock limit [s]")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--mode", options.sim_mode, "SIM_MODE of the manifest (deploy/hil.yaml: not used, the SYNC is the clock)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  double floor_us = 0.0;
  app.add_option("--floor-us", floor_us, "latency floor (one LCM round trip here) [us]: report.md shows the ratios")
      ->check(CLI::PositiveNumber);
  double bound_mm = options.path_bound_m * 1e3;
  app.add_option("--path-bound-mm", bound_mm, "the verdict's bound on |truth - mission path| [mm]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (floor_us > 0.0) options.latency_floor_us = floor_us;
  options.path_bound_m = bound_mm * 1e-3;

  char self[PATH_MAX] = {};
  const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
  options.bin_dir = n > 0 ? std::filesystem::path(std::string(self, static_cast<std::size_t>(n))).parent_path().string()
                          : std::string(".");
  try {
    const experiment::RunResult r = experiment::runScenario(options);
    if (!r.report_md.empty()) std::cout << scenario::toJson(r.metrics, options.scenario_path);
    if (r.exit_code != 0) {
      for (const auto& why : r.failures) std::cerr << "lcdr-run: not completed: " << why << "\n";
      std::cerr << "lcdr-run: " << r.message << "\n";
      return r.exit_code;
    }
    std::cerr << "lcdr-run: report: " << r.report_md << "\n";
    std::cerr << "lcdr-run: " << r.message << "\n";
  } catch (const config::ConfigError& e) {
    std::cerr << "lcdr-run: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "lcdr-run: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
