// lcdr-report's logic: from the analysis of a run's log (runlog::analyzeLog), the plots in
// the spirit of the paper's figures (docs/model.md §6), drawn by gnuplot into PNGs, the
// run's metrics.json (the very file lcdr-run writes, from the same analysis) and a
// report.md that shows the plots and a metrics table.
//
//   fig7_path_xy.png        Fig. 7: the mission's path and the actual (true) path in the x-y
//                           plane, with the controller's setpoint (which freezes in HOLD)
//   fig8_error.png          Fig. 8: tracking error X_d - X (mission path - truth) in x, y, z vs time
//   fig9_tensions.png       Fig. 9: commanded tensions of the upper pairs T_i and lower t_j, with t_min
//   fig10_disturbance.png   Fig. 10 (disturbance runs only): error after the step, the step and
//                           the settling time marked
//   estimator_error.png     estimate - truth (POSE_ESTIMATE vs SIM_TRUTH) vs time
//   latency_histogram.png   CABLE_STATE -> CABLE_CMD, as the recorder saw it
// The data behind the plots is kept in DIR/data/ and the gnuplot script as DIR/plots.gp,
// so a plot can be redrawn or restyled by hand.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "lcdr/runlog/analysis.h"

namespace lcdr::report {

/// Writing the report failed (cannot write DIR, gnuplot failed): exit code 2.
class ReportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ReportOptions {
  std::string out_dir;
  double t_min_n = 10.0;          ///< limits.t_min of the robot config, drawn on Fig. 9
  double t_max_n = 300.0;
  std::string gnuplot;            ///< gnuplot executable; empty: the one found at build time
};

struct ReportResult {
  std::vector<std::string> pngs;  ///< paths of the plots written
  std::string metrics_json;       ///< DIR/metrics.json
  std::string report_md;          ///< DIR/report.md
};

/// Writes the report of `analysis` into options.out_dir (created if needed). Throws
/// ReportError.
ReportResult writeReport(const runlog::Analysis& analysis, const ReportOptions& options);

/// A string from the bus (or any string) as plain markdown text: control characters become
/// spaces, markdown punctuation is backslash-escaped and <, >, & are HTML entities, so it can
/// neither end a table row nor inject a link, an image or HTML.
std::string markdownText(const std::string& text);

/// Runs `gnuplot script` (absolute paths), its output into `log_path`; throws ReportError with
/// the log on failure. The script changes into its directory itself (its first line), so this
/// process's working directory is never touched. For every report that draws (lcdr-report,
/// lcdr-calibrate).
void runGnuplot(const std::string& gnuplot, const std::string& script, const std::string& log_path);

/// A string for a gnuplot title inside '...': only [A-Za-z0-9 _.,:+-=/()] are kept (the rest
/// becomes '?'), at most 80 characters, then made literal for the enhanced mode. A quote, a
/// newline or a backquote (gnuplot's command substitution) therefore never reaches the script.
std::string gnuplotText(const std::string& text);

/// The report's first line: "PASSED: ..." or "FAILED: the mission was not completed: <first reason>".
std::string verdictLine(const scenario::Metrics& metrics);

/// report.md's text (public for tests). Starts with the verdict line.
std::string markdown(const runlog::Analysis& analysis, const std::vector<std::string>& png_names);

}  // namespace lcdr::report
