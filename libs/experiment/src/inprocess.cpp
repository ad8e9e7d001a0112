#include "lcdr/experiment/runner.h"

#include <cstdio>
#include <filesystem>

#include "lcdr/composition/composition.h"
#include "lcdr/config/config.h"
#include "lcdr/report/report.h"
#include "lcdr/runlog/analysis.h"

namespace lcdr::experiment {

// lcdr-run --deploy inprocess: the scenario through libs/composition (the same node classes in
// one process, lockstep, bit-identical SIM_TRUTH), its log analysed like a recording.
RunResult runInProcess(const RunOptions& options) {
  RunResult result;
  composition::CompositionOptions o;
  o.scenario = scenario::loadScenario(options.scenario_path);
  const std::string config_path = !o.scenario.config_path.empty() ? o.scenario.config_path : LCDR_DEFAULT_CONFIG;
  o.config = config::loadConfig(config_path);
  o.sim_config = options.sim_config_path.empty() ? o.config : config::loadConfig(options.sim_config_path);
  std::filesystem::create_directories(options.out_dir);
  o.log_path = options.out_dir + "/run.lcmlog";
  const composition::CompositionResult r = composition::runComposition(o);
  std::fprintf(stderr, "lcdr-run: in process: %lld steps (%.3f s sim) in %.3f s wall, real-time factor %.1f\n",
               static_cast<long long>(r.steps), r.sim_s, r.wall_s, r.realtimeFactor());
  if (r.exit_code != 0) {
    result.exit_code = r.exit_code;
    result.message = r.message;
    return result;
  }
  const runlog::Analysis analysis = runlog::analyzeLog(o.log_path);
  report::ReportOptions report_options;
  report_options.out_dir = options.out_dir;
  report_options.t_min_n = o.config.limits.t_min_n;
  report_options.t_max_n = o.config.limits.t_max_n;
  const report::ReportResult written = report::writeReport(analysis, report_options);
  result.metrics = analysis.metrics;
  result.report_md = written.report_md;
  result.message = "report written to " + written.report_md + " (metrics: " + written.metrics_json + ")";
  return result;
}

}  // namespace lcdr::experiment
