// lcdr-sweep: a scenario through the in-process composition (libs/composition), optionally with
// a simulated robot that differs from the model, and the report lcdr-report writes; or, with
// --suite DIR, every robot change of DIR on every scenario given, two runs at a time (each in
// a child lcdr-sweep), and robustness.md; or, with --monte-carlo N, the same for N robots drawn
// at random within the suite's ranges (their case files in OUT/cases). A suite exits 1 when a
// run misses a target (robustness.md names it). All logic is in libs/composition and libs/report.
//
//   lcdr-sweep config/scenarios/paper_circle_elastic.yaml --out out/c [--sim-config FILE] [--config FILE]
//   lcdr-sweep config/scenarios/paper_circle_elastic.yaml config/scenarios/disturbance_elastic.yaml
//       --suite config/robustness --out out/robustness      (one command line)
//   lcdr-sweep ...elastic scenarios... --monte-carlo 40 --seed 7 --out out/mc
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lcdr/cli/args.h"
#include "lcdr/cli/service.h"
#include "lcdr/composition/composition.h"
#include "lcdr/composition/robustness.h"
#include "lcdr/launch/spawn.h"
#include "lcdr/report/report.h"
#include "lcdr/runlog/analysis.h"


namespace {

using namespace lcdr;

struct Args {
  std::vector<std::string> scenarios;
  std::string out_dir, config_path, sim_config_path, case_path, suite_dir;
  int jobs = 2;
  int monte_carlo = 0;
  std::uint64_t seed = 1;
};

std::string baseName(const std::string& path) { return std::filesystem::path(path).stem().string(); }

// One run; writes DIR/{run.lcmlog, report.md, metrics.json, *.png, summary.txt}.
int runOne(const Args& a) {
  composition::CompositionOptions o =
      composition::scenarioOptions(a.scenarios.front(), a.config_path, a.sim_config_path, LCDR_DEFAULT_CONFIG);
  std::string description = "the model itself";
  if (!a.case_path.empty()) {
    const composition::RobotChange change = composition::loadRobotChange(a.case_path);
    o.sim_config = composition::applyRobotChange(o.sim_config, change);
    description = change.description;
  }
  std::filesystem::create_directories(a.out_dir);
  o.log_path = a.out_dir + "/run.lcmlog";
  const composition::CompositionResult r = composition::runComposition(o);
  std::fprintf(stderr,
               "lcdr-sweep: %s: %lld steps (%.3f s sim) in %.3f s wall (%.3f s CPU): real-time factor %.1f "
               "(%.1f per CPU second); %s\n",
               o.scenario.name.c_str(), static_cast<long long>(r.steps), r.sim_s, r.wall_s, r.cpu_s, r.realtimeFactor(),
               r.cpuRealtimeFactor(), r.message.c_str());
  const runlog::Analysis analysis = runlog::analyzeLog(o.log_path);
  report::ReportOptions ro;
  ro.out_dir = a.out_dir;
  ro.t_min_n = o.config.limits.t_min_n;
  ro.t_max_n = o.config.limits.t_max_n;
  const report::ReportResult written = report::writeReport(analysis, ro);
  const scenario::Metrics& m = analysis.metrics;
  std::ofstream s(a.out_dir + "/summary.txt");
  s.precision(17);
  s << "scenario=" << o.scenario.name << "\ndescription=" << description << "\nexit_code=" << r.exit_code
    << "\nmessage=" << r.message << "\ndisturbance=" << (o.scenario.disturbance ? 1 : 0)
    << "\nrms_error_m=" << m.rms_error_m << "\nmax_error_m=" << m.max_error_m << "\nmin_tension_n=" << m.min_tension_n
    << "\nsettling_time_s=" << (m.settling_time_s ? *m.settling_time_s : -1.0) << "\nsteps=" << m.steps
    << "\nestimates_lost=" << r.estimates_lost << "\nestimates_degraded=" << r.estimates_degraded
    << "\nrealtime_factor=" << r.realtimeFactor() << "\ncpu_realtime_factor=" << r.cpuRealtimeFactor() << "\nmissed_deadlines=" << r.missed_deadlines << "\n";
  if (m.identified) {
    s << "identified_compliance_scale=" << m.identified->compliance_scale << "\nidentified_com_offset_x_m="
      << m.identified->com_offset_x_m << "\nidentified_com_offset_y_m=" << m.identified->com_offset_y_m << "\n";
  }
  std::printf("%s: RMS %.4f mm, max %.4f mm, min tension %.2f N, settling %s, LOST %lld, real-time factor %.1f\n"
              "report: %s\n",
              o.scenario.name.c_str(), m.rms_error_m * 1e3, m.max_error_m * 1e3, m.min_tension_n,
              m.settling_time_s ? (std::to_string(*m.settling_time_s) + " s").c_str() : "-",
              static_cast<long long>(r.estimates_lost), r.realtimeFactor(), written.report_md.c_str());
  return r.exit_code;
}

std::map<std::string, std::string> readSummary(const std::string& path) {
  std::map<std::string, std::string> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) out[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return out;
}

pid_t spawn(const std::vector<std::string>& argv, const std::string& log_path) {
  try {
    return launch::spawnLogged(argv, log_path);
  } catch (const std::runtime_error& e) {
    std::cerr << "lcdr-sweep: " << e.what() << "\n";
    return -1;
  }
}

int runSuite(const Args& a) {
  std::vector<std::string> cases;
  for (const auto& e : std::filesystem::directory_iterator(a.suite_dir))
    if (e.path().extension() == ".yaml") cases.push_back(e.path().string());
  std::sort(cases.begin(), cases.end());
  if (cases.empty()) {
    std::cerr << "lcdr-sweep: --suite " << a.suite_dir << ": no *.yaml case files\n";
    return cli::kExitUsage;
  }
  std::vector<composition::RobotChange> changes;
  for (const auto& c : cases) changes.push_back(composition::loadRobotChange(c));   // refuse a bad one first
  std::filesystem::create_directories(a.out_dir);
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  struct Job {
    std::size_t case_index;
    std::string scenario, dir;
  };
  std::vector<Job> jobs;
  for (std::size_t i = 0; i < cases.size(); ++i)
    for (const auto& s : a.scenarios)
      jobs.push_back({i, s, a.out_dir + "/" + changes[i].name + "/" + baseName(s)});

  // At most a.jobs children at a time; every child is waited for by its pid.
  std::map<pid_t, std::size_t> running;
  std::size_t next = 0, done = 0;
  const auto wall_start = std::chrono::steady_clock::now();
  while (done < jobs.size()) {
    while (running.size() < static_cast<std::size_t>(a.jobs) && next < jobs.size()) {
      const Job& j = jobs[next];
      std::filesystem::create_directories(j.dir);
      std::vector<std::string> argv = {self, j.scenario, "--out", j.dir, "--case", cases[j.case_index]};
      if (!a.config_path.empty()) argv.insert(argv.end(), {"--config", a.config_path});
      if (!a.sim_config_path.empty()) argv.insert(argv.end(), {"--sim-config", a.sim_config_path});
      const pid_t pid = spawn(argv, j.dir + "/sweep.log");
      if (pid < 0) {
        std::cerr << "lcdr-sweep: cannot start " << self << "\n";
        for (const auto& kv : running) ::waitpid(kv.first, nullptr, 0);
        return cli::kExitRuntime;
      }
      running[pid] = next++;
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) break;
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const Job& j = jobs[it->second];
    std::fprintf(stderr, "lcdr-sweep: [%zu/%zu] %s on %s: exit %d\n", done + 1, jobs.size(),
                 changes[j.case_index].name.c_str(), baseName(j.scenario).c_str(),
                 WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));
    running.erase(it);
    ++done;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  composition::Targets targets;
  std::vector<composition::SuiteRow> rows;
  std::ofstream tsv(a.out_dir + "/robustness.tsv");
  tsv << "case\tscenario\tdisturbance\tcompleted\trms_error_m\tmax_error_m\tmin_tension_n\tsettling_time_s\t"
         "estimates_lost\testimates_degraded\trealtime_factor\tpass\tidentified_compliance_scale\t"
         "identified_com_offset_x_m\tidentified_com_offset_y_m\n";
  for (const Job& j : jobs) {
    auto s = readSummary(j.dir + "/summary.txt");
    composition::SuiteRow row;
    row.case_name = changes[j.case_index].name;
    row.description = changes[j.case_index].description;
    row.scenario = s.count("scenario") ? s["scenario"] : baseName(j.scenario);
    const auto d = [&](const char* k) { return s.count(k) ? std::stod(s[k]) : NAN; };
    row.completed = s.count("exit_code") && s["exit_code"] == "0";
    row.message = s.count("message") ? s["message"] : "no summary (see " + j.dir + "/sweep.log)";
    row.disturbance = s.count("disturbance") && s["disturbance"] == "1";
    row.metrics.rms_error_m = d("rms_error_m");
    row.metrics.max_error_m = d("max_error_m");
    row.metrics.min_tension_n = d("min_tension_n");
    if (d("settling_time_s") >= 0.0) row.metrics.settling_time_s = d("settling_time_s");
    row.estimates_lost = s.count("estimates_lost") ? std::stoll(s["estimates_lost"]) : -1;
    row.estimates_degraded = s.count("estimates_degraded") ? std::stoll(s["estimates_degraded"]) : -1;
    row.realtime_factor = d("realtime_factor");
    if (s.count("identified_compliance_scale")) {
      row.metrics.identified = scenario::IdentifiedModel{d("identified_compliance_scale"), d("identified_com_offset_x_m"),
                                                         d("identified_com_offset_y_m")};
    }
    composition::judge(row, targets);
    tsv << row.case_name << "\t" << row.scenario << "\t" << row.disturbance << "\t" << row.completed << "\t"
        << row.metrics.rms_error_m << "\t" << row.metrics.max_error_m << "\t" << row.metrics.min_tension_n << "\t"
        << (row.metrics.settling_time_s ? *row.metrics.settling_time_s : -1.0) << "\t" << row.estimates_lost << "\t"
        << row.estimates_degraded << "\t" << row.realtime_factor << "\t" << row.pass() << "\t"
        << (row.metrics.identified ? row.metrics.identified->compliance_scale : NAN) << "\t"
        << (row.metrics.identified ? row.metrics.identified->com_offset_x_m : NAN) << "\t"
        << (row.metrics.identified ? row.metrics.identified->com_offset_y_m : NAN) << "\n";
    rows.push_back(row);
  }
  tsv.close();
  const std::string md = composition::writeRobustnessReport(rows, targets, a.out_dir, LCDR_GNUPLOT);
  std::ifstream in(md);
  std::cout << in.rdbuf();
  const auto failed = std::count_if(rows.begin(), rows.end(), [](const composition::SuiteRow& r) { return !r.pass(); });
  std::fprintf(stderr, "lcdr-sweep: %zu runs in %.1f s wall (%d at a time), %lld missed a target; %s\n", jobs.size(),
               wall, a.jobs, static_cast<long long>(failed), md.c_str());
  return failed == 0 ? 0 : cli::kExitRuntime;
}

// The drawn robots' case files, then the suite on them.
int runMonteCarlo(Args a) {
  const std::vector<composition::RobotChange> robots = composition::drawRobotChanges(a.monte_carlo, a.seed);
  a.suite_dir = a.out_dir + "/cases";
  std::filesystem::create_directories(a.suite_dir);
  for (const auto& r : robots) {
    std::ofstream f(a.suite_dir + "/" + r.name + ".yaml");
    f << composition::robotChangeYaml(r);
    if (!f) throw std::runtime_error("cannot write " + a.suite_dir + "/" + r.name + ".yaml");
  }
  std::fprintf(stderr, "lcdr-sweep: %d robots drawn with seed %llu: %s\n", a.monte_carlo,
               static_cast<unsigned long long>(a.seed), a.suite_dir.c_str());
  return runSuite(a);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lcdr-sweep: scenarios through the in-process composition (simulated robot vs model)", "lcdr-sweep"};
  Args a;
  app.add_option("scenario", a.scenarios, "scenario file(s) (config/scenarios/*.yaml); one without --suite")
      ->required();
  app.add_option("--out", a.out_dir, "output directory")->required();
  app.add_option("--config", a.config_path, "the chain's config (default: the scenario's, else config/lcdr.yaml)");
  app.add_option("--sim-config", a.sim_config_path, "the simulated robot's complete config (default: the chain's)");
  app.add_option("--case", a.case_path, "a robot change (config/robustness/*.yaml) applied to the simulated robot");
  app.add_option("--suite", a.suite_dir, "run every case file of this directory on every scenario: robustness.md");
  app.add_option("--monte-carlo", a.monte_carlo,
                 "run N robots drawn within the suite's ranges (EA x 0.5..2, mass +-20 %, CoM <= 10 mm, drum +-1 %, "
                 "noise <= 1 count and 1 N, delay 0..1 ms) on every scenario: robustness.md")
      ->check(CLI::Range(1, 1000));
  app.add_option("--seed", a.seed, "with --monte-carlo: the draw's seed")->capture_default_str();
  app.add_option("--jobs", a.jobs, "with --suite: runs at a time")->check(CLI::Range(1, 16))->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : cli::kExitUsage;
  }
  try {
    if (static_cast<int>(!a.suite_dir.empty()) + static_cast<int>(!a.case_path.empty()) +
            static_cast<int>(a.monte_carlo > 0) > 1) {
      std::cerr << "lcdr-sweep: --case, --suite and --monte-carlo exclude each other\n";
      return cli::kExitUsage;
    }
    if (app.count("--seed") > 0 && a.monte_carlo == 0) {
      std::cerr << "lcdr-sweep: --seed needs --monte-carlo\n";
      return cli::kExitUsage;
    }
    if (a.monte_carlo > 0) return runMonteCarlo(a);
    if (!a.suite_dir.empty()) return runSuite(a);
    if (a.scenarios.size() != 1) {
      std::cerr << "lcdr-sweep: one scenario without --suite\n";
      return cli::kExitUsage;
    }
    return runOne(a);
  } catch (const config::ConfigError& e) {
    std::cerr << "lcdr-sweep: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::cerr << "lcdr-sweep: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "lcdr-sweep: " << e.what() << "\n";
    return cli::kExitRuntime;
  }
}
