// lcdr-report LOG --out DIR [--config FILE]: the report of a recorded run (live, played
// back or from lcdr-replay): PNG plots after the paper's Figs. 7-10, the estimator error,
// the loop latency histogram, metrics.json (what lcdr-run writes for the same run) and
// report.md. Exit codes: 0 written, 2 bad arguments, unreadable log or config, or a
// report that cannot be written (nothing to plot, gnuplot failed).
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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : cli::kExitUsage;
  }
  const auto config = cli::loadConfigOrReport("lcdr-report", config_path);
  if (!config) return cli::kExitUsage;
  try {
    std::fprintf(stderr, "lcdr-report: reading %s\n", log_path.c_str());
    const runlog::Analysis analysis = runlog::analyzeLog(log_path);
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
  } catch (const std::exception& e) {
    std::cerr << "lcdr-report: " << e.what() << "\n";
    return cli::kExitUsage;
  }
  return 0;
}
