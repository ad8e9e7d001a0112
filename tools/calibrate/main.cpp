// lcdr-calibrate LOG --config NOMINAL.yaml --out CALIBRATED.yaml [--report DIR]
//                [--free upper_anchors,drum_radii] [--cable-model elastic|ideal]
// Self-calibration from a recording of the calibration mission (README.md, "Calibration";
// the model in lcdr/calibration/calibration.h). Exit codes: 0 written, 1 the log was refused
// (too little excitation, with the reason) or the solve failed, 2 bad arguments, an unreadable
// log or config, or an output that cannot be written.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "lcdr/calibration/calibration.h"
#include "lcdr/cli/service.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-calibrate: encoder zero offsets, lower anchors and EA (optionally upper anchors and drum "
               "radii) from a recorded run of the calibration mission"};
  std::string log_path, config_path = LCDR_DEFAULT_CONFIG, out_path, report_dir, free_list, cable_model = "elastic";
  int threads = 1;
  app.add_option("log", log_path, "LCM log of the calibration mission (lcdr-run's DIR/run.lcmlog)")->required();
  app.add_option("--config", config_path, "the nominal config the log was recorded with")->capture_default_str();
  app.add_option("--out", out_path, "the calibrated config to write (complete, same schema)")->required();
  app.add_option("--report", report_dir, "also write DIR/calibration.md and DIR/residuals.png");
  app.add_option("--free", free_list, "comma-separated extra parameters to estimate: upper_anchors, drum_radii");
  app.add_option("--cable-model", cable_model, "the cables of the recorded robot")
      ->check(CLI::IsMember({"elastic", "ideal"}))
      ->capture_default_str();
  app.add_option("--threads", threads, "Ceres threads")->check(CLI::Range(1, 64))->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : cli::kExitUsage;
  }
  calibration::CalibrationOptions options;
  options.threads = threads;
  options.cable_model = cable_model == "ideal" ? config::CableModel::kIdeal : config::CableModel::kElastic;
  {
    std::stringstream list(free_list);
    std::string item;
    while (std::getline(list, item, ',')) {
      if (item == "upper_anchors") {
        options.free_upper_anchors = true;
      } else if (item == "drum_radii") {
        options.free_drum_radii = true;
      } else if (!item.empty()) {
        std::cerr << "lcdr-calibrate: --free: unknown parameter set '" << item
                  << "' (valid: upper_anchors, drum_radii)\n";
        return cli::kExitUsage;
      }
    }
  }
  const auto nominal = cli::loadConfigOrReport("lcdr-calibrate", config_path);
  if (!nominal) return cli::kExitUsage;

  calibration::Recording recording;
  try {
    recording = calibration::readRecording(log_path, *nominal);
  } catch (const std::exception& e) {
    std::cerr << "lcdr-calibrate: " << e.what() << "\n";
    return cli::kExitUsage;
  }
  std::fprintf(stderr, "lcdr-calibrate: %zu usable samples of %lld CABLE_STATE, %.1f s of recording\n",
               recording.samples.size(), static_cast<long long>(recording.cable_states), recording.duration_s);
  calibration::CalibrationResult result;
  try {
    result = calibration::calibrate(*nominal, recording, options);
  } catch (const calibration::ExcitationError& e) {
    std::cerr << "lcdr-calibrate: refused: " << e.what() << "\n";
    return cli::kExitRuntime;
  } catch (const std::exception& e) {
    std::cerr << "lcdr-calibrate: " << e.what() << "\n";
    return cli::kExitRuntime;
  }
  std::fprintf(stderr, "lcdr-calibrate: calibrated in %.2f s (%d iterations); rank %d of %d, condition %.3g\n",
               result.solve_time_s, result.iterations, result.rank, result.free_parameters, result.condition);
  for (const auto& d : result.fixed_directions) std::fprintf(stderr, "lcdr-calibrate: not identified, held: %s\n", d.c_str());
  for (const auto& p : result.parameters) {
    if (!p.free) continue;
    const double k = p.unit == "m" ? 1e3 : 1.0;
    std::printf("%-40s %14.6f -> %14.6f  (%+.6f +- %.6f) %s\n", p.name.c_str(), p.nominal * k, p.estimate * k,
                (p.estimate - p.nominal) * k, p.sigma * k, p.unit == "m" ? "mm" : p.unit.c_str());
  }
  const std::string yaml = calibration::toYaml(
      result.calibrated, "Calibrated by lcdr-calibrate from " + log_path + "\n(nominal: " + config_path + ")");
  try {
    config::parseConfig(yaml, out_path);   // what is written must load
  } catch (const config::ConfigError& e) {
    std::cerr << "lcdr-calibrate: the calibrated config does not load: " << e.what() << "\n";
    return cli::kExitRuntime;
  }
  {
    std::ofstream out(out_path);
    out << yaml;
    if (!out) {
      std::cerr << "lcdr-calibrate: cannot write " << out_path << "\n";
      return cli::kExitUsage;
    }
  }
  std::fprintf(stderr, "lcdr-calibrate: wrote %s\n", out_path.c_str());
  if (!report_dir.empty()) {
    try {
      calibration::writeReport(result, recording, report_dir);
      std::fprintf(stderr, "lcdr-calibrate: wrote %s/calibration.md and residuals.png\n", report_dir.c_str());
    } catch (const std::exception& e) {
      std::cerr << "lcdr-calibrate: " << e.what() << "\n";
      return cli::kExitUsage;
    }
  }
  return 0;
}
