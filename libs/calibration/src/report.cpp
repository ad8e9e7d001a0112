// lcdr-calibrate's report: calibration.md and a gnuplot PNG of the length residuals.

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "lcdr/calibration/calibration.h"
#include "lcdr/report/report.h"

namespace lcdr::calibration {
namespace {

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// Value in a readable unit: lengths in mm, forces in N.
std::string show(const Parameter& p, double v) {
  return p.unit == "m" ? fmt("%.4f", v * 1e3) + " mm" : fmt("%.1f", v) + " N";
}


}  // namespace

std::string writeReport(const CalibrationResult& r, const Recording& rec, const std::string& dir_arg) {
  std::error_code ec;
  std::filesystem::create_directories(dir_arg, ec);
  const std::string dir = std::filesystem::absolute(dir_arg).string();
  if (!std::filesystem::is_directory(dir)) throw std::runtime_error("cannot create the report directory " + dir);

  std::ostringstream md;
  md << "# Calibration report\n\n"
     << "Samples: " << r.samples << " of " << rec.cable_states << " CABLE_STATE (left out: " << rec.not_tension_control
      << " without tension control, " << rec.faulty << " faulty, " << r.slack_samples << " near slack, " << rec.no_pose << " without a pose), "
     << fmt("%.1f", rec.duration_s) << " s of recording; calibrated in " << fmt("%.2f", r.solve_time_s) << " s ("
     << r.iterations << " iterations).\n\n"
     << "Identifiability: " << r.free_parameters << " free parameters, rank " << r.rank
     << " of the normalised information, condition " << fmt("%.3g", r.condition) << "; a-posteriori variance factor "
     << fmt("%.3g", r.variance_factor) << ".\n\n";
  if (r.fixed_directions.empty()) {
    md << "Every free parameter is identified.\n\n";
  } else {
    md << "Not identified by this log, held at the nominal value:\n\n";
    for (const auto& d : r.fixed_directions) md << "- " << d << "\n";
    md << "\n";
  }
  md << "## Residuals\n\n| | before | after |\n|---|---|---|\n";
  for (int w = 0; w < r.before.length_rms_m.size(); ++w) {
    md << "| winch " << w + 1 << " length RMS | " << fmt("%.2f", r.before.length_rms_m[w] * 1e6) << " um | "
       << fmt("%.2f", r.after.length_rms_m[w] * 1e6) << " um |\n";
  }
  md << "| force balance RMS | " << fmt("%.4f", r.before.force_rms_n) << " N | " << fmt("%.4f", r.after.force_rms_n)
     << " N |\n| moment balance RMS | " << fmt("%.5f", r.before.moment_rms_nm) << " N m | "
     << fmt("%.5f", r.after.moment_rms_nm) << " N m |\n\n"
     << "![length residuals](residuals.png)\n\n"
     << "## Parameters\n\n| parameter | nominal | estimate | change | sigma |\n|---|---|---|---|---|\n";
  for (const Parameter& p : r.parameters) {
    if (!p.free) continue;
    md << "| " << p.name << " | " << show(p, p.nominal) << " | " << show(p, p.estimate) << " | "
       << show(p, p.estimate - p.nominal) << " | " << show(p, p.sigma) << " |\n";
  }
  md << "\nHeld at the nominal value: ";
  bool first = true;
  for (const Parameter& p : r.parameters) {
    if (p.free) continue;
    md << (first ? "" : ", ") << p.name;
    first = false;
  }
  md << (first ? "none" : "") << ".\n";

  {
    std::ofstream out(dir + "/calibration.md");
    out << md.str();
    if (!out) throw std::runtime_error("cannot write " + dir + "/calibration.md");
  }
  {
    // One row per sample (decimated to at most ~20000 rows): time, then before and after per winch [um].
    std::ofstream out(dir + "/residuals.dat");
    const std::size_t n = r.sample_time_s.size();
    const std::size_t step = std::max<std::size_t>(1, n / 20000);
    for (std::size_t s = 0; s < n; s += step) {
      out << r.sample_time_s[s];
      for (int w = 0; w < r.residual_before_m.cols(); ++w) out << ' ' << r.residual_before_m(static_cast<Eigen::Index>(s), w) * 1e6;
      for (int w = 0; w < r.residual_after_m.cols(); ++w) out << ' ' << r.residual_after_m(static_cast<Eigen::Index>(s), w) * 1e6;
      out << '\n';
    }
    if (!out) throw std::runtime_error("cannot write " + dir + "/residuals.dat");
  }
  {
    const int n_w = static_cast<int>(r.residual_before_m.cols());
    std::ofstream gp(dir + "/residuals.gp");
    gp << "cd '" << dir << "'\n"
       << "set terminal pngcairo size 1000,800 enhanced font 'Sans,11'\n"
       << "set output 'residuals.png'\n"
       << "set multiplot layout 2,1\n"
       << "set grid\nset xlabel 't [s]'\nset ylabel 'length residual [um]'\n"
       << "set title 'before calibration (nominal config)'\nplot ";
    for (int w = 0; w < n_w; ++w) gp << (w ? ", " : "") << "'residuals.dat' u 1:" << 2 + w << " w l t 'winch " << w + 1 << "'";
    gp << "\nset title 'after calibration'\nplot ";
    for (int w = 0; w < n_w; ++w) gp << (w ? ", " : "") << "'residuals.dat' u 1:" << 2 + n_w + w << " w l t 'winch " << w + 1 << "'";
    gp << "\nunset multiplot\n";
  }
  report::runGnuplot(LCDR_GNUPLOT, dir + "/residuals.gp", dir + "/gnuplot.log");
  return md.str();
}

}  // namespace lcdr::calibration
