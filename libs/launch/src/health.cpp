#include "lcdr/launch/health.h"

#include <algorithm>
#include <cstdio>
#include <tuple>

#include "lcdr/contract/messages.h"

namespace lcdr::launch {


std::string describeScheduling(const ProcessHealth& p) {
  std::string out;
  switch (p.sched_policy) {
    case heartbeat_t::POLICY_FIFO:
      out = "FIFO " + std::to_string(p.sched_priority);
      break;
    case heartbeat_t::POLICY_RR:
      out = "RR " + std::to_string(p.sched_priority);
      break;
    case heartbeat_t::POLICY_BATCH:
      out = "BATCH";
      break;
    case heartbeat_t::POLICY_IDLE:
      out = "IDLE";
      break;
    default:
      out = "OTHER";
  }
  std::string cpus;
  for (int cpu = 0; cpu < 64; ++cpu)
    if ((p.cpu_mask >> cpu) & 1) cpus += (cpus.empty() ? "" : ",") + std::to_string(cpu);
  out += " cpus " + (cpus.empty() ? std::string("?") : cpus);
  out += p.memory_locked ? " locked" : " not locked";
  return out;
}

bool HealthMonitor::add(const heartbeat_t& h, std::int64_t now_us) {
  const std::string problem = contract::validateHeartbeat(h);
  if (!problem.empty()) {
    ++rejected_;
    last_rejection_ = problem;
    return false;
  }
  Entry& e = entries_[h.instance_id];
  e.last = h;
  Sample s{now_us, {}};
  const std::size_t n = std::min(h.counter_names.size(), h.counter_values.size());
  for (std::size_t i = 0; i < n; ++i) s.counters.emplace_back(h.counter_names[i], h.counter_values[i]);
  e.samples.push_back(std::move(s));
  while (e.samples.size() > 2 && now_us - e.samples.front().t_us > 2'000'000) e.samples.pop_front();
  return true;
}

std::vector<ProcessHealth> HealthMonitor::snapshot(std::int64_t now_us) const {
  std::vector<ProcessHealth> out;
  for (const auto& [key, e] : entries_) {
    ProcessHealth p;
    p.host = e.last.host;
    p.name = e.last.name;
    p.pid = e.last.pid;
    p.instance_id = key;
    p.state = e.last.state;
    p.last_error = e.last.last_error;
    p.sched_policy = e.last.sched_policy;
    p.sched_priority = e.last.sched_priority;
    p.cpu_mask = e.last.cpu_mask;
    p.memory_locked = e.last.memory_locked;
    p.rt_warning = e.last.rt_warning;
    p.age_s = (now_us - e.samples.back().t_us) * 1e-6;
    if (e.samples.size() >= 2) {
      const Sample& a = e.samples.front();
      const Sample& b = e.samples.back();
      const double dt = (b.t_us - a.t_us) * 1e-6;
      if (dt > 0) {
        p.heartbeat_hz = (e.samples.size() - 1) / dt;
        std::map<std::string, std::int64_t> before(a.counters.begin(), a.counters.end());
        for (const auto& [name, value] : b.counters) {
          if (name.rfind("rx_", 0) != 0 && name.rfind("tx_", 0) != 0) continue;
          if (name == "tx_HEARTBEAT") continue;
          const auto it = before.find(name);
          if (it != before.end()) p.rates.emplace_back(name, (value - it->second) / dt);
        }
        std::sort(p.rates.begin(), p.rates.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
      }
    }
    out.push_back(std::move(p));
  }
  std::sort(out.begin(), out.end(), [](const ProcessHealth& x, const ProcessHealth& y) {
    return std::tie(x.name, x.host, x.pid) < std::tie(y.name, y.host, y.pid);
  });
  return out;
}

std::vector<NameConflict> HealthMonitor::conflicts(const std::vector<ProcessHealth>& processes, double live_s) {
  std::map<std::string, std::vector<std::string>> by_name;
  for (const auto& p : processes)
    if (p.age_s <= live_s) by_name[p.name].push_back(p.host + " pid " + std::to_string(p.pid));
  std::vector<NameConflict> out;
  for (auto& [name, where] : by_name)
    if (where.size() > 1) out.push_back(NameConflict{name, std::move(where)});
  return out;
}

std::vector<std::string> HealthMonitor::silentHosts(const std::vector<ProcessHealth>& processes,
                                                    const std::vector<std::string>& expected) {
  std::vector<std::string> out;
  for (const auto& host : expected) {
    const bool heard = std::any_of(processes.begin(), processes.end(), [&](const ProcessHealth& p) { return p.host == host; });
    if (!heard) out.push_back(host);
  }
  return out;
}

std::string HealthMonitor::table(const std::vector<ProcessHealth>& processes, std::size_t max_rates) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-16s %-16s %8s %-9s %8s %7s  %s\n", "host", "process", "pid", "state", "age [s]",
                "hb [Hz]", "rates [1/s]");
  out += line;
  for (const auto& p : processes) {
    std::string rates;
    for (std::size_t i = 0; i < p.rates.size() && i < max_rates; ++i) {
      char r[96];
      std::snprintf(r, sizeof r, "%s%s %.0f", i ? ", " : "", p.rates[i].first.c_str(), p.rates[i].second);
      rates += r;
    }
    std::snprintf(line, sizeof line, "%-16s %-16s %8d %-9s %8.2f %7.1f  %s\n", p.host.c_str(), p.name.c_str(), p.pid,
                  contract::heartbeatStateName(p.state), p.age_s, p.heartbeat_hz, rates.c_str());
    out += line;
    out += "    sched: " + describeScheduling(p) + "\n";
    if (!p.rt_warning.empty()) out += "    real-time warning: " + p.rt_warning + "\n";
    if (!p.last_error.empty()) out += "    last error: " + p.last_error + "\n";
  }
  if (processes.empty()) out += "(no HEARTBEAT heard)\n";
  return out;
}

}  // namespace lcdr::launch
