#include "lcdr/report/report.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

extern char** environ;

namespace lcdr::report {
namespace {

namespace fs = std::filesystem;

std::ofstream openOut(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw ReportError("cannot write " + path);
  return out;
}

// A plot's unit for lengths: mm above 1 mm, else um, so small errors stay readable.
struct Unit {
  double factor;
  const char* name;
};
Unit errorUnit(double max_abs_m) { return max_abs_m >= 1e-3 ? Unit{1e3, "mm"} : Unit{1e6, "{/Symbol m}m"}; }

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// `text` for gnuplot's enhanced mode: '_' and '^' literal.
std::string literal(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '_' || c == '^' || c == '{' || c == '}' || c == '@' || c == '&' || c == '~') out += '\\';
    if (c == '\'') {
      out += "''";
      continue;
    }
    out += c;
  }
  return out;
}

}  // namespace

void runGnuplot(const std::string& gnuplot, const std::string& script, const std::string& log_path) {
  std::vector<std::string> args = {gnuplot, script};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw ReportError("cannot start gnuplot (" + gnuplot + "): " + std::strerror(rc));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream in(log_path);
    std::stringstream tail;
    tail << in.rdbuf();
    throw ReportError("gnuplot failed on " + script + ":\n" + tail.str());
  }
}


std::string markdownText(const std::string& text) {
  std::string out;
  for (char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7F) {
      out += ' ';   // a newline would end the table row or the list item
    } else if (c == '<') {
      out += "&lt;";
    } else if (c == '>') {
      out += "&gt;";
    } else if (c == '&') {
      out += "&amp;";
    } else if (std::strchr("\\`*_{}[]()#+-.!|~", c) != nullptr) {
      out += '\\';
      out += c;
    } else {
      out += c;
    }
  }
  return out;
}

std::string gnuplotText(const std::string& text) {
  std::string safe;
  for (char c : text) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    std::strchr(" _.,:+-=/()", c) != nullptr;
    safe += ok ? c : '?';
    if (safe.size() >= 80) break;
  }
  return literal(safe);
}

std::string verdictLine(const scenario::Metrics& m) {
  if (m.mission_completed) return "PASSED: the mission was completed";
  std::string line = "FAILED: the mission was not completed";
  if (!m.failures.empty()) line += ": " + m.failures.front();
  if (m.failures.size() > 1) line += " (and " + std::to_string(m.failures.size() - 1) + " more)";
  return line;
}

std::string markdown(const runlog::Analysis& a, const std::vector<std::string>& png_names) {
  const scenario::Metrics& m = a.metrics;
  std::ostringstream o;
  o << "# Run report: " << markdownText(a.scenario) << "\n\n";
  o << "**" << markdownText(verdictLine(m)) << "**\n\n";
  if (!m.failures.empty()) {
    o << "Why:\n\n";
    for (const auto& f : m.failures) o << "- " << markdownText(f) << "\n";
    o << "\n";
  }
  o << "Log: `" << markdownText(a.log_path) << "` (" << a.events << " events)";
  if (a.window_start_utime)
    o << "; metrics window " << fmt("%.3f", *a.window_start_utime * 1e-6) << " s to "
      << fmt("%.3f", *a.window_end_utime * 1e-6) << " s of sim time";
  o << ".\n\n";
  o << "Tracking error: SIM\\_TRUTH against the mission's path (TRAJECTORY " << m.mission_trajectory_id
    << " as the planner accepted it), bound " << fmt("%.3f", m.path_bound_m * 1e3) << " mm; slack below "
    << fmt("%g", m.slack_threshold_n) << " N.\n\n";
  o << "3D view of the run, with play, pause, speed and scrub: `lcdr-viewer --log " << markdownText(a.log_path) << "`\n\n";
  for (const auto& n : a.notes) o << "- " << markdownText(n) << "\n";
  o << "\n## Metrics\n\n| metric | value |\n|---|---|\n";
  o << "| mission completed | " << (m.mission_completed ? "yes" : "**no**") << " |\n";
  o << "| steps in the window | " << m.steps << " (incomplete: " << m.incomplete_steps << ") |\n";
  o << "| RMS tracking error (truth vs path) | " << fmt("%.3f", m.rms_error_m * 1e6) << " µm |\n";
  o << "| max tracking error (truth vs path) | " << fmt("%.3f", m.max_error_m * 1e6) << " µm |\n";
  o << "| RMS estimation error | " << fmt("%.3f", m.rms_estimation_error_m * 1e6) << " µm |\n";
  if (m.identified) {
    o << "| identified by the estimator, at the end | compliance scale c = " << fmt("%.4f", m.identified->compliance_scale)
      << " (EA × " << fmt("%.3f", 1.0 / m.identified->compliance_scale) << "), centre of mass offset ("
      << fmt("%.2f", m.identified->com_offset_x_m * 1e3) << ", " << fmt("%.2f", m.identified->com_offset_y_m * 1e3)
      << ") mm |\n";
  }
  o << "| true tension min / max, whole run | " << fmt("%.2f", m.min_tension_n) << " / "
    << fmt("%.2f", m.max_tension_n) << " N |\n";
  o << "| true tension min / max, window | " << fmt("%.2f", m.window_min_tension_n) << " / "
    << fmt("%.2f", m.window_max_tension_n) << " N |\n";
  if (m.disturbance_planned_utime || m.disturbance_onset_utime)
    o << "| disturbance planned / onset (SIM\\_TRUTH) | "
      << (m.disturbance_planned_utime ? fmt("%.3f s", *m.disturbance_planned_utime * 1e-6) : std::string("none"))
      << " / " << (m.disturbance_onset_utime ? fmt("%.3f s", *m.disturbance_onset_utime * 1e-6) : std::string("never"))
      << " |\n";
  if (m.settling_time_s)
    o << "| settling time (2 %) from the onset | " << fmt("%.3f", *m.settling_time_s) << " s (peak error "
      << fmt("%.3f", *m.disturbance_peak_error_m * 1e3) << " mm) |\n";
  o << "| loop latency p50 / p99, " << scenario::kRecorderLatencyLabel << " | " << fmt("%.0f", m.loop_latency_us_p50)
    << " / " << fmt("%.0f", m.loop_latency_us_p99) << " µs (" << m.latency_samples << " samples) |\n";
  const auto ratio = [&](const std::optional<double>& v) {
    return v && m.latency_floor_us && *m.latency_floor_us > 0 ? fmt(" (%.2f x the floor)", *v / *m.latency_floor_us)
                                                              : std::string();
  };
  if (m.actuator_latency) {
    const scenario::ActuatorLatency& l = *m.actuator_latency;
    const auto us = [](const std::optional<double>& v) { return v ? fmt("%.0f µs", *v) : std::string("n/a"); };
    o << "| actuator-side latency p50 / p99 / max (" << markdownText(l.process) << "'s clock) | " << us(l.p50_us)
      << ratio(l.p50_us) << " / " << us(l.p99_us) << ratio(l.p99_us) << " / " << us(l.max_us) << " |\n";
    o << "| commands that missed their step | "
      << (l.late_commands ? std::to_string(*l.late_commands) : std::string("n/a")) << " |\n";
  } else {
    o << "| actuator-side latency | not measured (no HEARTBEAT of the simulator or the drive gateway carried "
         "latency\\_p50\\_us) |\n";
  }
  if (m.latency_floor_us) {
    o << "| latency floor (one LCM round trip) | " << fmt("%.0f", *m.latency_floor_us) << " µs; recorder p50 / p99"
      << ratio(m.loop_latency_us_p50) << " /" << ratio(m.loop_latency_us_p99) << " |\n";
  }
  o << "| missed deadlines | " << m.missed_deadlines << " |\n";
  o << "| sim real-time factor | " << fmt("%.2f", m.sim_realtime_factor) << " |\n";
  o << "| messages lost by the recorder | " << m.lost_messages << " |\n";
  o << "| messages rejected by the analysis | " << a.rejected_messages << " |\n";
  o << "\n## Faults\n\n";
  if (m.faults.empty()) {
    o << "None seen (no HOLD, stale or LOST estimate, DEGRADED or FAULT heartbeat).\n";
  } else {
    o << "| sim time | process | what |\n|---|---|---|\n";
    for (const auto& f : m.faults)
      o << "| " << fmt("%.3f s", f.utime * 1e-6) << " | " << markdownText(f.process) << " | " << markdownText(f.reason)
        << " |\n";
    if (m.faults_total > static_cast<std::int64_t>(m.faults.size()))
      o << "\n(" << m.faults_total - static_cast<std::int64_t>(m.faults.size()) << " more not listed.)\n";
  }
  o << "\n## Plots\n\n";
  for (const auto& p : png_names) o << "![" << p << "](" << p << ")\n\n";
  o << "## Channels\n\n| channel | messages | lost | undecodable | restarts |\n|---|---|---|---|---|\n";
  for (const auto& c : a.channels)
    o << "| " << markdownText(c.channel) << " | " << c.messages << " | " << c.lost << " | " << c.decode_errors << " | "
      << c.restarts << " |\n";
  o << "\nData behind the plots: `data/`; redraw with `gnuplot plots.gp`.\n";
  return o.str();
}

ReportResult writeReport(const runlog::Analysis& a, const ReportOptions& options) {
  const fs::path dir = fs::absolute(options.out_dir);
  std::error_code ec;
  fs::create_directories(dir / "data", ec);
  if (ec) throw ReportError("cannot create " + (dir / "data").string() + ": " + ec.message());
  ReportResult result;

  // The plotted span: the metrics window (the whole log if there is none).
  const std::int64_t t0 = a.window_start_utime ? *a.window_start_utime : (a.steps.empty() ? 0 : a.steps.front().utime);
  const std::int64_t t1 = a.window_end_utime ? *a.window_end_utime : (a.steps.empty() ? 0 : a.steps.back().utime);
  double max_err = 0.0, max_est_err = 0.0;
  int rows = 0;
  {
    std::ofstream out = openOut((dir / "data" / "steps.dat").string());
    out << "# t_s x_true y_true z_true x_path y_path z_path x_est y_est z_est ex ey ez |e| [m]; T1..T6 t1..t3 commanded [N];"
           " T1..T6 t1..t3 true [N]; est-true x y z [m]; controller setpoint x y z [m]\n";
    char line[1024];
    for (const runlog::Step& s : a.steps) {
      if (s.utime < t0 || s.utime > t1 || !s.has_truth || !s.has_path) continue;
      const Eigen::Vector3d e = s.p_path - s.p_true;
      max_err = std::max(max_err, e.cwiseAbs().maxCoeff());
      const Eigen::Vector3d ee = s.p_estimate - s.p_true;
      if (s.has_estimate) max_est_err = std::max(max_est_err, ee.cwiseAbs().maxCoeff());
      int n = std::snprintf(line, sizeof line, "%.6f %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.6e %.6e %.6e %.6e",
                            (s.utime - t0) * 1e-6, s.p_true.x(), s.p_true.y(), s.p_true.z(), s.p_path.x(),
                            s.p_path.y(), s.p_path.z(), s.p_estimate.x(), s.p_estimate.y(), s.p_estimate.z(),
                            e.x(), e.y(), e.z(), e.norm());
      for (double t : s.tension_cmd_n) n += std::snprintf(line + n, sizeof line - n, s.has_cmd ? " %.6g" : " NaN", t);
      for (double t : s.tension_true_n) n += std::snprintf(line + n, sizeof line - n, " %.6g", t);
      if (s.has_estimate) {
        n += std::snprintf(line + n, sizeof line - n, " %.6e %.6e %.6e", ee.x(), ee.y(), ee.z());
      } else {
        n += std::snprintf(line + n, sizeof line - n, " NaN NaN NaN");
      }
      if (s.has_status) {
        n += std::snprintf(line + n, sizeof line - n, " %.9g %.9g %.9g", s.p_desired.x(), s.p_desired.y(),
                           s.p_desired.z());
      } else {
        n += std::snprintf(line + n, sizeof line - n, " NaN NaN NaN");
      }
      out << line << "\n";
      ++rows;
    }
  }
  if (rows == 0) throw ReportError("the log " + a.log_path + " has no step with both SIM_TRUTH and a path "
                                   "in the metrics window: nothing to plot");

  // Latency histogram, binned here (50 bins up to the 99.9th percentile).
  {
    std::ofstream out = openOut((dir / "data" / "latency.dat").string());
    out << "# bin_center_us count\n";
    if (!a.latencies_us.empty()) {
      // Up to the 99.9th percentile, but no wider than 4x the 99th: one outlier must not
      // squash the histogram into its first bins (p99 and the max are in the title and metrics).
      const double hi = std::max(1.0, std::min(scenario::percentile(a.latencies_us, 99.9),
                                               4.0 * scenario::percentile(a.latencies_us, 99)));
      const int bins = 50;
      const double width = hi / bins;
      std::vector<int> count(bins, 0);
      for (double v : a.latencies_us) count[std::min(bins - 1, static_cast<int>(std::max(0.0, v) / width))]++;
      for (int i = 0; i < bins; ++i) out << (i + 0.5) * width << " " << count[i] << "\n";
    } else {
      out << "0 0\n";
    }
  }

  const Unit eu = errorUnit(max_err);
  const Unit su = errorUnit(max_est_err);
  const std::string span = "sim time since the trajectory start [s]";
  std::ostringstream gp;
  std::string quoted_dir;
  for (char ch : dir.string()) quoted_dir += ch == '\'' ? std::string("''") : std::string(1, ch);
  gp << "# gnuplot script written by lcdr-report; data in data/. Redraw: gnuplot plots.gp\n"
     << "cd '" << quoted_dir << "'\n"
     << "set terminal pngcairo size 1000,700 enhanced font 'Sans,12'\n"
     << "set grid\nset key outside right top\n";
  // Fig. 7
  gp << "set output 'fig7_path_xy.png'\n"
     << "set title 'Fig. 7: mission path and actual path in the x-y plane (" << gnuplotText(a.scenario) << ")'\n"
     << "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset size ratio -1\nset key inside bottom right box opaque\n"
     << "plot 'data/steps.dat' using 5:6 with lines lw 3 lc rgb '#1f77b4' title 'mission path X_d', \\\n"
     << "     '' using 2:3 with lines lw 1.5 dt 2 lc rgb '#d62728' title 'actual X (truth)', \\\n"
     << "     '' using 36:37 with lines lw 1 dt 3 lc rgb '#2ca02c' title 'controller setpoint'\n"
     << "set size noratio\nset key outside right top nobox\n";
  // Fig. 8
  gp << "set output 'fig8_error.png'\n"
     << "set title 'Fig. 8: tracking error E = X_d - X (mission path - truth)'\n"
     << "set xlabel '" << span << "'\nset ylabel 'error [" << eu.name << "]'\n"
     << "plot 'data/steps.dat' using 1:($11*" << eu.factor << ") with lines lw 1.5 title 'e_x', \\\n"
     << "     '' using 1:($12*" << eu.factor << ") with lines lw 1.5 title 'e_y', \\\n"
     << "     '' using 1:($13*" << eu.factor << ") with lines lw 1.5 title 'e_z'\n";
  // Fig. 9
  gp << "set output 'fig9_tensions.png'\n"
     << "set multiplot layout 2,1 title 'Fig. 9: commanded cable tensions (Eq. 22), t_{min} = "
     << fmt("%g", options.t_min_n) << " N'\n"
     << "set title 'upper pairs T_i (cables 1-6)'\nset xlabel ''\nset ylabel 'tension [N]'\n"
     << "set yrange [" << std::max(0.0, options.t_min_n - 10.0) << ":*]\n"
     << "plot for [i=1:6] 'data/steps.dat' using 1:(column(14+i)) with lines lw 1.2 title sprintf('T_%d', i), \\\n"
     << "     " << options.t_min_n << " with lines dt 2 lw 2 lc rgb 'black' title 't_{min}'\n"
     << "set title 'lower cables t_j (cables 7-9)'\nset xlabel '" << span << "'\n"
     << "plot for [j=1:3] 'data/steps.dat' using 1:(column(20+j)) with lines lw 1.2 title sprintf('t_%d', j), \\\n"
     << "     " << options.t_min_n << " with lines dt 2 lw 2 lc rgb 'black' title 't_{min}'\n"
     << "unset multiplot\nset yrange [*:*]\n";
  std::vector<std::string> pngs = {"fig7_path_xy.png", "fig8_error.png", "fig9_tensions.png"};
  // Fig. 10
  if (a.disturbance_utime) {
    const double td = (*a.disturbance_utime - t0) * 1e-6;
    const double peak = a.metrics.disturbance_peak_error_m.value_or(0.0);
    const Unit du = errorUnit(peak);
    gp << "set output 'fig10_disturbance.png'\n"
       << "set title 'Fig. 10: error after the disturbance onset (SIM\\_TRUTH; settling time "
       << (a.metrics.settling_time_s ? fmt("%.3f s", *a.metrics.settling_time_s) : std::string("n/a"))
       << ", 2 % of the peak)'\n"
       << "set xlabel 'time since the disturbance step [s]'\nset ylabel 'error [" << du.name << "]'\n"
       << "set xrange [-0.1:" << std::max(1.0, 3.0 * a.metrics.settling_time_s.value_or(0.3)) << "]\n"
       << "set arrow 1 from 0, graph 0 to 0, graph 1 nohead lw 2 lc rgb 'black'\n"
       << "set label 1 'step' at 0, graph 0.95 offset 0.5,0\n";
    if (a.metrics.settling_time_s) {
      gp << "set arrow 2 from " << *a.metrics.settling_time_s << ", graph 0 to " << *a.metrics.settling_time_s
         << ", graph 1 nohead dt 2 lw 2 lc rgb '#2ca02c'\n"
         << "set label 2 'settled' at " << *a.metrics.settling_time_s << ", graph 0.88 offset 0.5,0\n";
    }
    gp << "plot 'data/steps.dat' using ($1-" << td << "):($11*" << du.factor << ") with lines lw 1.5 title 'e_x', \\\n"
       << "     '' using ($1-" << td << "):($12*" << du.factor << ") with lines lw 1.5 title 'e_y', \\\n"
       << "     '' using ($1-" << td << "):($13*" << du.factor << ") with lines lw 1.5 title 'e_z', \\\n"
       << "     '' using ($1-" << td << "):($14*" << du.factor << ") with lines lw 2.5 lc rgb 'black' title '|E|', \\\n"
       << "     " << 0.02 * peak * du.factor << " with lines dt 3 lc rgb 'gray40' title '2 % of peak'\n"
       << "unset arrow 1\nunset arrow 2\nunset label 1\nunset label 2\nset xrange [*:*]\n";
    pngs.push_back("fig10_disturbance.png");
  }
  // Estimator error
  gp << "set output 'estimator_error.png'\n"
     << "set title 'estimator error: POSE\\_ESTIMATE - SIM\\_TRUTH'\n"
     << "set xlabel '" << span << "'\nset ylabel 'error [" << su.name << "]'\n"
     << "plot 'data/steps.dat' using 1:($33*" << su.factor << ") with lines lw 1.5 title 'x', \\\n"
     << "     '' using 1:($34*" << su.factor << ") with lines lw 1.5 title 'y', \\\n"
     << "     '' using 1:($35*" << su.factor << ") with lines lw 1.5 title 'z'\n";
  // Latency
  gp << "set output 'latency_histogram.png'\n"
     << "set title 'loop latency CABLE\\_STATE -> CABLE\\_CMD, recorder-measured (p50 " << fmt("%.0f", a.metrics.loop_latency_us_p50)
     << " {/Symbol m}s, p99 " << fmt("%.0f", a.metrics.loop_latency_us_p99) << " {/Symbol m}s, "
     << a.metrics.latency_samples << " samples)'\n"
     << "set xlabel 'latency [{/Symbol m}s]'\nset ylabel 'control steps'\n"
     << "set style fill solid 0.6\nset boxwidth 0.9 relative\n"
     << "plot 'data/latency.dat' using 1:2 with boxes lc rgb '#1f77b4' notitle\n";
  pngs.push_back("estimator_error.png");
  pngs.push_back("latency_histogram.png");
  {
    std::ofstream out = openOut((dir / "plots.gp").string());
    out << gp.str();
  }
  for (const auto& p : pngs) fs::remove(dir / p, ec);
  runGnuplot(options.gnuplot.empty() ? std::string(LCDR_GNUPLOT) : options.gnuplot, (dir / "plots.gp").string(),
             (dir / "gnuplot.log").string());
  for (const auto& p : pngs) {
    const fs::path f = dir / p;
    if (!fs::exists(f, ec) || fs::file_size(f, ec) == 0) throw ReportError("gnuplot did not write " + f.string());
    result.pngs.push_back(f.string());
  }
  result.metrics_json = (dir / "metrics.json").string();
  scenario::writeJson(a.metrics, a.scenario, result.metrics_json);
  scenario::writeStepsCsv(a.stepRecords(), (dir / "steps.csv").string());
  result.report_md = (dir / "report.md").string();
  std::ofstream md = openOut(result.report_md);
  md << markdown(a, pngs);
  return result;
}

}  // namespace lcdr::report
