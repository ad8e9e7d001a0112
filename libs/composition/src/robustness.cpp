#include "lcdr/composition/robustness.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "lcdr/config/yaml_text.h"

namespace lcdr::composition {
namespace {

[[noreturn]] void fail(const std::string& key, const std::string& what) { throw config::ConfigError(key + " " + what); }

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

double number(const YAML::Node& n, const std::string& key, double lo, double hi) {
  double v = NAN;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(key, "must be a number");
  }
  if (!(v >= lo && v <= hi)) fail(key, "must be in [" + num(lo) + ", " + num(hi) + "], got " + num(v));
  return v;
}

}  // namespace

RobotChange loadRobotChange(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw config::ConfigError(path + ": " + e.what());
  }
  RobotChange c;
  c.source = path;
  if (!root.IsMap()) fail(path, "must be a map with name, description and sim");
  for (const auto& kv : root) {
    const std::string k = kv.first.as<std::string>();
    if (k != "name" && k != "description" && k != "sim") fail(path + ": " + k, "is not a key (name, description, sim)");
  }
  if (!root["name"] || !root["name"].IsScalar() || root["name"].Scalar().empty())
    fail(path + ": name", "must be a non-empty string");
  c.name = root["name"].Scalar();
  if (root["description"]) c.description = root["description"].as<std::string>();
  const YAML::Node sim = root["sim"];
  if (!sim) return c;
  if (!sim.IsMap()) fail(path + ": sim", "must be a map");
  for (const auto& kv : sim) {
    const std::string k = kv.first.as<std::string>();
    const std::string key = path + ": sim." + k;
    const YAML::Node& v = kv.second;
    if (k == "ea_scale") {
      c.ea_scale = number(v, key, 0.1, 10.0);
    } else if (k == "mass_scale") {
      c.mass_scale = number(v, key, 0.05, 20.0);   // wide: a gain-margin sweep (docs/stability.md)
    } else if (k == "drum_radius_scale") {
      c.drum_radius_scale = number(v, key, 0.9, 1.1);
    } else if (k == "drum_dynamics_scale") {
      c.drum_dynamics_scale = number(v, key, 0.1, 10.0);
    } else if (k == "encoder_noise_counts") {
      c.encoder_noise_counts = number(v, key, 0.0, 10.0);
    } else if (k == "tension_noise_n") {
      c.tension_noise_n = number(v, key, 0.0, 10.0);
    } else if (k == "extra_delay_ms") {
      c.extra_delay_ms = number(v, key, 0.0, 100.0);
    } else if (k == "com_offset_m") {
      if (!v.IsSequence() || v.size() != 3) fail(key, "must be a list of 3 numbers [x, y, z]");
      Eigen::Vector3d r;
      for (int i = 0; i < 3; ++i) r[i] = number(v[i], key + "[" + std::to_string(i) + "]", -0.05, 0.05);
      c.com_offset_m = r;
    } else {
      fail(key, "is not a key (ea_scale, mass_scale, com_offset_m, drum_radius_scale, drum_dynamics_scale, "
                "encoder_noise_counts, tension_noise_n, extra_delay_ms)");
    }
  }
  return c;
}

std::string robotChangeYaml(const RobotChange& c) {
  using config::yamlNumber;
  using config::yamlQuoted;
  std::ostringstream o;
  o << "name: " << yamlQuoted(c.name) << "\ndescription: " << yamlQuoted(c.description) << "\nsim:\n"
    << "  ea_scale: " << yamlNumber(c.ea_scale) << "\n  mass_scale: " << yamlNumber(c.mass_scale)
    << "\n  drum_radius_scale: " << yamlNumber(c.drum_radius_scale)
    << "\n  drum_dynamics_scale: " << yamlNumber(c.drum_dynamics_scale) << "\n";
  if (c.com_offset_m) {
    o << "  com_offset_m: [" << yamlNumber((*c.com_offset_m)[0]) << ", " << yamlNumber((*c.com_offset_m)[1]) << ", "
      << yamlNumber((*c.com_offset_m)[2]) << "]\n";
  }
  if (c.encoder_noise_counts) o << "  encoder_noise_counts: " << yamlNumber(*c.encoder_noise_counts) << "\n";
  if (c.tension_noise_n) o << "  tension_noise_n: " << yamlNumber(*c.tension_noise_n) << "\n";
  if (c.extra_delay_ms) o << "  extra_delay_ms: " << yamlNumber(*c.extra_delay_ms) << "\n";
  return o.str();
}

std::vector<RobotChange> drawRobotChanges(int count, std::uint64_t seed, const RobotRanges& r) {
  if (count < 0 || !(r.ea_scale_min > 0.0 && r.ea_scale_min <= r.ea_scale_max) ||
      !(r.mass_scale_min > 0.0 && r.mass_scale_min <= r.mass_scale_max) || !(r.com_offset_max_m >= 0.0) ||
      !(r.drum_radius_scale_min > 0.0 && r.drum_radius_scale_min <= r.drum_radius_scale_max) ||
      !(r.encoder_noise_max_counts >= 0.0) || !(r.tension_noise_max_n >= 0.0) || r.extra_delay_max_ms < 0) {
    throw std::invalid_argument("drawRobotChanges: a negative count or an empty or non-positive range");
  }
  std::mt19937_64 rng(seed);
  const auto unit = [&rng]() { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };   // [0, 1)
  const auto between = [&](double lo, double hi) { return lo + (hi - lo) * unit(); };
  std::vector<RobotChange> out;
  for (int i = 0; i < count; ++i) {
    RobotChange c;
    c.name = "mc" + std::to_string(seed) + "_" + std::to_string(i);
    c.ea_scale = std::exp(between(std::log(r.ea_scale_min), std::log(r.ea_scale_max)));
    c.mass_scale = between(r.mass_scale_min, r.mass_scale_max);
    Eigen::Vector3d com;
    do {
      com = Eigen::Vector3d(between(-1.0, 1.0), between(-1.0, 1.0), between(-1.0, 1.0));
    } while (com.squaredNorm() > 1.0);
    c.com_offset_m = r.com_offset_max_m * com;
    c.drum_radius_scale = between(r.drum_radius_scale_min, r.drum_radius_scale_max);
    c.encoder_noise_counts = between(0.0, r.encoder_noise_max_counts);
    c.tension_noise_n = between(0.0, r.tension_noise_max_n);
    c.extra_delay_ms = static_cast<double>(rng() % static_cast<std::uint64_t>(r.extra_delay_max_ms + 1));
    char b[256];
    std::snprintf(b, sizeof b, "EA x %.3f, mass x %.3f, CoM %.1f mm, drum x %.4f, noise %.2f count %.2f N, delay %g ms",
                  c.ea_scale, c.mass_scale, c.com_offset_m->norm() * 1e3, c.drum_radius_scale, *c.encoder_noise_counts,
                  *c.tension_noise_n, *c.extra_delay_ms);
    c.description = b;
    out.push_back(c);
  }
  return out;
}

config::LcdrConfig applyRobotChange(const config::LcdrConfig& model, const RobotChange& change) {
  config::LcdrConfig c = model;
  c.robot.cable_axial_stiffness_n *= change.ea_scale;
  c.robot.mass_kg *= change.mass_scale;
  if (change.com_offset_m) c.robot.p_MG = *change.com_offset_m;
  for (auto& w : c.robot.winches) {
    w.drum_radius_m *= change.drum_radius_scale;
    w.drum_inertia_kgm2 *= change.drum_dynamics_scale;
    w.drum_damping_nms *= change.drum_dynamics_scale;
  }
  if (change.encoder_noise_counts) c.sim.encoder_noise_counts = *change.encoder_noise_counts;
  if (change.tension_noise_n) c.sim.tension_noise_n = *change.tension_noise_n;
  if (change.extra_delay_ms) c.sim.extra_delay_ms = *change.extra_delay_ms;
  if (c.robot.p_MG.norm() > 0.05) {
    throw config::ConfigError(change.source + ": sim.com_offset_m must have a length <= 0.05 m, got " +
                              num(c.robot.p_MG.norm()));
  }
  return c;
}

bool SuiteRow::pass() const {
  const auto ok = [](const std::optional<bool>& b) { return !b || *b; };
  return completed && ok(rms_ok) && ok(max_ok) && ok(settling_ok) && tension_ok && lost_ok;
}

void judge(SuiteRow& row, const Targets& t) {
  const scenario::Metrics& m = row.metrics;
  if (!row.disturbance) {
    row.rms_ok = m.rms_error_m <= t.rms_error_m;
    row.max_ok = m.max_error_m <= t.max_error_m;
  } else {
    row.settling_ok = m.settling_time_s.has_value() && *m.settling_time_s <= t.settling_s;
  }
  row.tension_ok = m.min_tension_n >= t.min_tension_n;
  row.lost_ok = row.estimates_lost == 0;
}

std::string writeRobustnessReport(const std::vector<SuiteRow>& rows, const Targets& targets, const std::string& dir,
                                  const std::string& gnuplot) {
  const std::string md_path = dir + "/robustness.md";
  std::ofstream md(md_path);
  const auto mark = [](const std::optional<bool>& b) -> std::string { return !b ? "" : (*b ? "" : " ✗"); };
  md << "# Robustness: the simulated robot differs from the model\n\n"
     << "Each case changes only the simulated robot (lcdr-sweep --suite); the chain keeps its config. Figures "
        "from SIM_TRUTH against the mission's path, through the in-process composition (bit-identical to the "
        "lockstep processes).\n\n"
     << "Targets: circle RMS <= " << targets.rms_error_m * 1e3 << " mm and max <= " << targets.max_error_m * 1e3
     << " mm; no true tension below " << targets.min_tension_n << " N; disturbance settling <= " << targets.settling_s
     << " s; no LOST estimate. ✗ marks a figure that misses its target. \"identified\": the cables' compliance "
        "scale c = EA_model / EA_true and the centre of mass's x, y offset as the estimator had them at the end "
        "(docs/model.md §10).\n\n"
     << "![max error and min tension per case](robustness.png)\n\n"
     << "| case | scenario | RMS error [mm] | max error [mm] | min tension [N] | settling [s] | LOST | DEGRADED | "
        "real time x | identified c, CoM [mm] | result |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  char b[512];
  int failed = 0;
  for (const auto& r : rows) {
    const auto& m = r.metrics;
    std::string settling = "";
    if (r.disturbance) settling = m.settling_time_s ? num(*m.settling_time_s) : "none";
    char identified[96] = "";
    if (m.identified) {
      std::snprintf(identified, sizeof identified, "%.3f, (%.1f, %.1f)", m.identified->compliance_scale,
                    m.identified->com_offset_x_m * 1e3, m.identified->com_offset_y_m * 1e3);
    }
    std::snprintf(b, sizeof b, "| %s | %s | %.4f%s | %.4f%s | %.1f%s | %s%s | %lld%s | %lld | %.0f | %s | %s |\n",
                  r.case_name.c_str(), r.scenario.c_str(), m.rms_error_m * 1e3, mark(r.rms_ok).c_str(),
                  m.max_error_m * 1e3, mark(r.max_ok).c_str(), m.min_tension_n, r.tension_ok ? "" : " ✗",
                  settling.c_str(), mark(r.settling_ok).c_str(), static_cast<long long>(r.estimates_lost),
                  r.lost_ok ? "" : " ✗", static_cast<long long>(r.estimates_degraded), r.realtime_factor, identified,
                  r.pass() ? "pass" : (r.completed ? "FAIL" : ("FAIL: " + r.message).c_str()));
    md << b;
    if (!r.pass()) ++failed;
  }
  md << "\n" << rows.size() - static_cast<std::size_t>(failed) << " of " << rows.size() << " runs meet every target.\n";
  md << "\n## Cases\n\n";
  std::set<std::string> seen;
  for (const auto& r : rows)
    if (seen.insert(r.case_name).second) md << "- `" << r.case_name << "`: " << r.description << "\n";
  md.close();

  if (gnuplot.empty()) return md_path;
  const std::string data = dir + "/robustness.dat";
  {
    std::ofstream d(data);
    int i = 0;
    for (const auto& r : rows) {
      d << i++ << " \"" << r.case_name << (r.disturbance ? " (dist)" : " (circle)") << "\" " << r.metrics.max_error_m * 1e3
        << " " << r.metrics.min_tension_n << "\n";
    }
  }
  const std::string script = dir + "/robustness.gp";
  {
    std::ofstream g(script);
    g << "set terminal pngcairo noenhanced size 1400,700\nset output '" << dir << "/robustness.png'\n"
      << "set multiplot layout 2,1 title 'Robustness suite: simulated robot vs model'\n"
      << "set style fill solid 0.6\nset boxwidth 0.7\nset xtics rotate by -60 font ',8'\nset grid ytics\n"
      << "set logscale y\nset ylabel 'max error [mm]'\n"
      << "plot '" << data << "' using 1:3:xtic(2) with boxes title 'max error', " << targets.max_error_m * 1e3
      << " with lines lw 2 title 'circle target'\n"
      << "unset logscale y\nset ylabel 'min true tension [N]'\n"
      << "plot '" << data << "' using 1:4:xtic(2) with boxes title 'min tension', " << targets.min_tension_n
      << " with lines lw 2 title '10 N'\nunset multiplot\n";
  }
  const std::string cmd = "'" + gnuplot + "' '" + script + "' 2>/dev/null";
  if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "lcdr-sweep: gnuplot failed on %s\n", script.c_str());
  return md_path;
}

}  // namespace lcdr::composition
