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
                       std::optional<std::int64_t> disturbance_utime) {
  Metrics m;
  double sum_sq = 0.0, sum_sq_est = 0.0;
  m.min_tension_n = std::numeric_limits<double>::infinity();
  m.max_tension_n = -std::numeric_limits<double>::infinity();
  for (const StepRecord& s : steps) {
    if (s.utime < from_utime || s.utime > to_utime) continue;
    if (!s.has_truth || !s.has_status) {
      ++m.incomplete_steps;
      continue;
    }
    const double e = (s.p_desired - s.p_true).norm();
    sum_sq += e * e;
    sum_sq_est += (s.p_estimated - s.p_true).squaredNorm();
    m.max_error_m = std::max(m.max_error_m, e);
    m.min_tension_n = std::min(m.min_tension_n, s.min_tension_n);
    m.max_tension_n = std::max(m.max_tension_n, s.max_tension_n);
    ++m.steps;
  }
  if (m.steps > 0) {
    m.rms_error_m = std::sqrt(sum_sq / m.steps);
    m.rms_estimation_error_m = std::sqrt(sum_sq_est / m.steps);
  } else {
    m.min_tension_n = m.max_tension_n = 0.0;
  }
  if (disturbance_utime) {
    // Peak of |error| after the step, then the last time it is above 2% of that peak.
    double peak = 0.0;
    for (const StepRecord& s : steps) {
      if (!s.has_truth || !s.has_status) continue;
      if (s.utime >= *disturbance_utime && s.utime <= to_utime) peak = std::max(peak, (s.p_desired - s.p_true).norm());
    }
    double last_above = 0.0;
    for (const StepRecord& s : steps) {
      if (!s.has_truth || !s.has_status) continue;
      if (s.utime < *disturbance_utime || s.utime > to_utime) continue;
      if ((s.p_desired - s.p_true).norm() > 0.02 * peak) last_above = (s.utime - *disturbance_utime) * 1e-6;
    }
    m.settling_time_s = last_above;
    m.disturbance_peak_error_m = peak;
  }
  return m;
}

namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::string toJson(const Metrics& m, const std::string& scenario_name) {
  std::ostringstream o;
  o << "{\n";
  o << "  \"scenario\": \"" << scenario_name << "\",\n";
  o << "  \"steps\": " << m.steps << ",\n";
  o << "  \"incomplete_steps\": " << m.incomplete_steps << ",\n";
  o << "  \"rms_error_m\": " << num(m.rms_error_m) << ",\n";
  o << "  \"max_error_m\": " << num(m.max_error_m) << ",\n";
  o << "  \"rms_estimation_error_m\": " << num(m.rms_estimation_error_m) << ",\n";
  o << "  \"min_tension_n\": " << num(m.min_tension_n) << ",\n";
  o << "  \"max_tension_n\": " << num(m.max_tension_n) << ",\n";
  o << "  \"settling_time_s\": " << (m.settling_time_s ? num(*m.settling_time_s) : "null") << ",\n";
  o << "  \"disturbance_peak_error_m\": "
    << (m.disturbance_peak_error_m ? num(*m.disturbance_peak_error_m) : "null") << ",\n";
  o << "  \"loop_latency_us_p50\": " << num(m.loop_latency_us_p50) << ",\n";
  o << "  \"loop_latency_us_p99\": " << num(m.loop_latency_us_p99) << ",\n";
  o << "  \"latency_samples\": " << m.latency_samples << ",\n";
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
  out << "t_s,x_true_m,y_true_m,z_true_m,x_desired_m,y_desired_m,z_desired_m,x_est_m,y_est_m,z_est_m,"
         "min_tension_n,max_tension_n\n";
  char line[512];
  for (const StepRecord& s : steps) {
    if (!s.has_truth || !s.has_status) continue;   // a record lost on the way
    std::snprintf(line, sizeof line, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g\n", s.utime * 1e-6,
                  s.p_true.x(), s.p_true.y(), s.p_true.z(), s.p_desired.x(), s.p_desired.y(), s.p_desired.z(),
                  s.p_estimated.x(), s.p_estimated.y(), s.p_estimated.z(), s.min_tension_n, s.max_tension_n);
    out << line;
  }
}

}  // namespace lcdr::scenario
