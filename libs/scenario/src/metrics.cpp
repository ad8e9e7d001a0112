#include "lcdr/scenario/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace lcdr::scenario {

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double rank = std::ceil(p / 100.0 * static_cast<double>(values.size()));
  const std::size_t i = static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(values.size()))) - 1;
  return values[i];
}

Metrics computeMetrics(const std::vector<StepRecord>& steps, std::int64_t from_utime, std::int64_t to_utime,
                       std::optional<std::int64_t> disturbance_onset_utime) {
  Metrics m;
  double sum_sq = 0.0, sum_sq_est = 0.0;
  int estimated = 0;
  m.window_min_tension_n = std::numeric_limits<double>::infinity();
  m.window_max_tension_n = -std::numeric_limits<double>::infinity();
  const auto usable = [](const StepRecord& s) { return s.has_truth && s.has_path; };
  for (const StepRecord& s : steps) {
    if (s.utime < from_utime || s.utime > to_utime) continue;
    if (!usable(s)) {
      ++m.incomplete_steps;
      continue;
    }
    const double e = (s.p_desired - s.p_true).norm();
    sum_sq += e * e;
    if (s.has_estimated) {
      sum_sq_est += (s.p_estimated - s.p_true).squaredNorm();
      ++estimated;
    }
    m.max_error_m = std::max(m.max_error_m, e);
    m.window_min_tension_n = std::min(m.window_min_tension_n, s.min_tension_n);
    m.window_max_tension_n = std::max(m.window_max_tension_n, s.max_tension_n);
    ++m.steps;
  }
  if (m.steps > 0) {
    m.rms_error_m = std::sqrt(sum_sq / m.steps);
  } else {
    m.window_min_tension_n = m.window_max_tension_n = 0.0;
  }
  if (estimated > 0) m.rms_estimation_error_m = std::sqrt(sum_sq_est / estimated);
  m.min_tension_n = m.window_min_tension_n;
  m.max_tension_n = m.window_max_tension_n;
  if (disturbance_onset_utime) {
    m.disturbance_onset_utime = disturbance_onset_utime;
    // Peak of |error| after the onset, then the last time it is above 2% of that peak.
    double peak = 0.0;
    for (const StepRecord& s : steps) {
      if (!usable(s)) continue;
      if (s.utime >= *disturbance_onset_utime && s.utime <= to_utime)
        peak = std::max(peak, (s.p_desired - s.p_true).norm());
    }
    double last_above = 0.0;
    for (const StepRecord& s : steps) {
      if (!usable(s)) continue;
      if (s.utime < *disturbance_onset_utime || s.utime > to_utime) continue;
      if ((s.p_desired - s.p_true).norm() > 0.02 * peak) last_above = (s.utime - *disturbance_onset_utime) * 1e-6;
    }
    m.settling_time_s = last_above;
    m.disturbance_peak_error_m = peak;
  }
  return m;
}

const char* const kRecorderLatencyLabel = "recorder-measured (unreliable when the chain runs at SCHED_FIFO)";

namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string optNum(const std::optional<double>& v) { return v ? num(*v) : "null"; }

std::string str(const std::string& s) { return "\"" + jsonEscape(s) + "\""; }

// Length of the valid UTF-8 sequence at s[i], 0 if there is none (overlong forms, surrogates
// and code points above U+10FFFF are invalid).
std::size_t utf8Length(const std::string& s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  std::size_t n = 0;
  std::uint32_t cp = 0;
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
    cp = c & 0x1Fu;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    cp = c & 0x0Fu;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    cp = c & 0x07u;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((b(i + k) & 0xC0u) != 0x80u) return 0;
    cp = (cp << 6) | (b(i + k) & 0x3Fu);
  }
  if ((n == 3 && cp < 0x800) || (n == 4 && (cp < 0x10000 || cp > 0x10FFFF)) || (cp >= 0xD800 && cp <= 0xDFFF))
    return 0;
  return n;
}

}  // namespace

std::string jsonEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 8);
  for (std::size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
      ++i;
    } else if (c == '\n') {
      out += "\\n";
      ++i;
    } else if (c == '\t') {
      out += "\\t";
      ++i;
    } else if (c == '\r') {
      out += "\\r";
      ++i;
    } else if (c < 0x20 || c == 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
      ++i;
    } else if (c < 0x80) {
      out += static_cast<char>(c);
      ++i;
    } else {
      const std::size_t n = utf8Length(text, i);
      if (n == 0) {
        out += "\\ufffd";
        ++i;
      } else {
        out.append(text, i, n);
        i += n;
      }
    }
  }
  return out;
}

std::string toJson(const Metrics& m, const std::string& scenario_name) {
  std::ostringstream o;
  o << "{\n";
  o << "  \"scenario\": " << str(scenario_name) << ",\n";
  o << "  \"mission_completed\": " << (m.mission_completed ? "true" : "false") << ",\n";
  o << "  \"failures\": [";
  for (std::size_t i = 0; i < m.failures.size(); ++i) o << (i ? ", " : "") << str(m.failures[i]);
  o << "],\n";
  o << "  \"path_bound_m\": " << num(m.path_bound_m) << ",\n";
  o << "  \"slack_threshold_n\": " << num(m.slack_threshold_n) << ",\n";
  o << "  \"mission_trajectory_id\": " << m.mission_trajectory_id << ",\n";
  o << "  \"steps\": " << m.steps << ",\n";
  o << "  \"incomplete_steps\": " << m.incomplete_steps << ",\n";
  o << "  \"rms_error_m\": " << num(m.rms_error_m) << ",\n";
  o << "  \"max_error_m\": " << num(m.max_error_m) << ",\n";
  o << "  \"rms_estimation_error_m\": " << num(m.rms_estimation_error_m) << ",\n";
  o << "  \"min_tension_n\": " << num(m.min_tension_n) << ",\n";
  o << "  \"max_tension_n\": " << num(m.max_tension_n) << ",\n";
  o << "  \"window_min_tension_n\": " << num(m.window_min_tension_n) << ",\n";
  o << "  \"window_max_tension_n\": " << num(m.window_max_tension_n) << ",\n";
  o << "  \"settling_time_s\": " << optNum(m.settling_time_s) << ",\n";
  o << "  \"disturbance_peak_error_m\": " << optNum(m.disturbance_peak_error_m) << ",\n";
  o << "  \"disturbance_onset_s\": "
    << (m.disturbance_onset_utime ? num(*m.disturbance_onset_utime * 1e-6) : "null") << ",\n";
  o << "  \"disturbance_planned_s\": "
    << (m.disturbance_planned_utime ? num(*m.disturbance_planned_utime * 1e-6) : "null") << ",\n";
  o << "  \"faults_total\": " << m.faults_total << ",\n";
  o << "  \"faults\": [";
  for (std::size_t i = 0; i < m.faults.size(); ++i) {
    const FaultEvent& f = m.faults[i];
    o << (i ? "," : "") << "\n    {\"t_s\": " << num(f.utime * 1e-6) << ", \"process\": " << str(f.process)
      << ", \"reason\": " << str(f.reason) << "}";
  }
  o << (m.faults.empty() ? "" : "\n  ") << "],\n";
  o << "  \"loop_latency_source\": " << str(kRecorderLatencyLabel) << ",\n";
  o << "  \"loop_latency_us_p50\": " << num(m.loop_latency_us_p50) << ",\n";
  o << "  \"loop_latency_us_p99\": " << num(m.loop_latency_us_p99) << ",\n";
  o << "  \"latency_samples\": " << m.latency_samples << ",\n";
  o << "  \"identified\": ";
  if (m.identified) {
    o << "{\"compliance_scale\": " << num(m.identified->compliance_scale) << ", \"com_offset_m\": ["
      << num(m.identified->com_offset_x_m) << ", " << num(m.identified->com_offset_y_m) << "]},\n";
  } else {
    o << "null,\n";
  }
  o << "  \"actuator_latency\": ";
  if (m.actuator_latency) {
    const ActuatorLatency& a = *m.actuator_latency;
    o << "{\"measured\": true, \"process\": " << str(a.process) << ", \"p50_us\": " << optNum(a.p50_us)
      << ", \"p99_us\": " << optNum(a.p99_us) << ", \"max_us\": " << optNum(a.max_us)
      << ", \"late_commands\": " << (a.late_commands ? std::to_string(*a.late_commands) : "null") << "},\n";
  } else {
    o << "{\"measured\": false, \"note\": \"not measured: no HEARTBEAT of the simulator or the drive gateway "
         "carried latency_p50_us\"},\n";
  }
  o << "  \"latency_floor_us\": " << optNum(m.latency_floor_us) << ",\n";
  o << "  \"missed_deadlines\": " << m.missed_deadlines << ",\n";
  o << "  \"sim_realtime_factor\": " << num(m.sim_realtime_factor) << ",\n";
  o << "  \"lost_messages\": " << m.lost_messages << "\n";
  o << "}\n";
  return o.str();
}

void writeJson(const Metrics& m, const std::string& scenario_name, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << toJson(m, scenario_name);
}

void writeStepsCsv(const std::vector<StepRecord>& steps, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << "t_s,x_true_m,y_true_m,z_true_m,x_path_m,y_path_m,z_path_m,x_est_m,y_est_m,z_est_m,"
         "min_tension_n,max_tension_n\n";
  char line[512];
  for (const StepRecord& s : steps) {
    if (!s.has_truth || !s.has_path) continue;   // a record lost on the way
    std::snprintf(line, sizeof line, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g\n", s.utime * 1e-6,
                  s.p_true.x(), s.p_true.y(), s.p_true.z(), s.p_desired.x(), s.p_desired.y(), s.p_desired.z(),
                  s.p_estimated.x(), s.p_estimated.y(), s.p_estimated.z(), s.min_tension_n, s.max_tension_n);
    out << line;
  }
}

}  // namespace lcdr::scenario
