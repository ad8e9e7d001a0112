// lcdr-report LOG --out DIR [--config FILE]: the report of a recorded run (live, played
// back or from lcdr-replay): PNG plots after the paper's Figs. 7-10, the estimator error,
// the loop latency histogram, metrics.json (what lcdr-run writes for the same run) and
// report.md. The verdict is lcdr-run's (the same analysis): exit codes 0 written and the
// mission completed, 1 written and the mission not completed (the reasons on stderr and at
// the top of report.md), 2 bad arguments, unreadable log or config, or a report that cannot
// be written (nothing to plot, gnuplot failed). --floor-us and --path-bound-mm as lcdr-run's.
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>

#include "lcdr/cli/service.h"
#include "lcdr/report/report.h"
#include "lcdr/runlog/analysis.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-report: plots, metrics.json and report.md from an LCM log of a run"};
  std::string log_path, out_dir, config_path = LCDR_DEFAULT_CONFIG;
  app.add_option("log", log_path, "LCM log (lcdr-run's DIR/run.lcmlog, lcdr-launch --record, lcdr-replay --out)")
      ->required();
  app.add_option("--out", out_dir, "output directory")->required();
  app.add_option("--config", config_path, "robot config (for t_min on Fig. 9)")->capture_default_str();
  double floor_us = 0.0, bound_mm = scenario::kDefaultPathBoundM * 1e3;
  app.add_option("--floor-us", floor_us, "latency floor (one LCM round trip) [us]: report.md shows the ratios")
      ->check(CLI::PositiveNumber);
  app.add_option("--path-bound-mm", bound_mm, "the verdict's bound on |truth - mission path| [mm]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : cli::kExitUsage;
  }
  const auto config = cli::loadConfigOrReport("lcdr-report", config_path);
  if (!config) return cli::kExitUsage;
  try {
    std::fprintf(stderr, "lcdr-report: reading %s\n", log_path.c_str());
    runlog::AnalysisOptions analysis_options;
    analysis_options.path_bound_m = bound_mm * 1e-3;
    if (floor_us > 0.0) analysis_options.latency_floor_us = floor_us;
    const runlog::Analysis analysis = runlog::analyzeLog(log_path, analysis_options);
    std::fprintf(stderr, "lcdr-report: %lld events, %zu steps; plotting\n", static_cast<long long>(analysis.events),
                 analysis.steps.size());
    report::ReportOptions options;
    options.out_dir = out_dir;
    options.t_min_n = config->limits.t_min_n;
    options.t_max_n = config->limits.t_max_n;
    const report::ReportResult r = report::writeReport(analysis, options);
    for (const auto& note : analysis.notes) std::fprintf(stderr, "lcdr-report: %s\n", note.c_str());
    for (const auto& p : r.pngs) std::fprintf(stderr, "lcdr-report: wrote %s\n", p.c_str());
    std::cout << r.report_md << "\n";
    std::fprintf(stderr, "lcdr-report: %s\n", report::verdictLine(analysis.metrics).c_str());
    if (!analysis.metrics.mission_completed) {
      for (const auto& why : analysis.metrics.failures) std::fprintf(stderr, "lcdr-report: not completed: %s\n", why.c_str());
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "lcdr-report: " << e.what() << "\n";
    return cli::kExitUsage;
  }
  return 0;
}
