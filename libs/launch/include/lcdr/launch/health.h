// The deployment's health as its HEARTBEATs tell it: each process's state, how fresh its
// heartbeat is, and the rates of its message counters (tx_/rx_<channel> per second), for
// `lcdr-launch --status` and the launcher's status line. Works for any deployment on the
// bus (lcdr-launch, systemd units, processes started by hand).
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "lcdr/heartbeat_t.hpp"

namespace lcdr::launch {

struct ProcessHealth {
  std::string name;
  std::int32_t pid = 0;
  int state = -1;                    ///< heartbeat_t::STATE_*
  double age_s = 0.0;                ///< since its last HEARTBEAT
  double heartbeat_hz = 0.0;
  std::vector<std::pair<std::string, double>> rates;   ///< counter -> per second, largest first
  std::string last_error;
  // The scheduling it runs with, and what it asked for and did not get (HEARTBEAT).
  int sched_policy = 0;              ///< heartbeat_t::POLICY_*
  int sched_priority = 0;
  std::int64_t cpu_mask = 0;
  bool memory_locked = false;
  std::string rt_warning;
};

/// "FIFO 20 cpus 1 locked", "OTHER cpus 0,1 not locked": one process's scheduling.
std::string describeScheduling(const ProcessHealth& process);

/// "STARTING", "RUNNING", "DEGRADED", "FAULT", "STOPPING" (or "UNKNOWN").
const char* stateName(int state);

class HealthMonitor {
 public:
  /// A HEARTBEAT received at `now_us` (monotonic). Processes are told apart by name and pid.
  void add(const heartbeat_t& heartbeat, std::int64_t now_us);
  /// Every process heard, sorted by name. Rates over the last ~2 s of heartbeats.
  std::vector<ProcessHealth> snapshot(std::int64_t now_us) const;
  /// A table, one line per process: name, pid, state, heartbeat age and rate, the top
  /// `max_rates` counter rates, the last error.
  static std::string table(const std::vector<ProcessHealth>& processes, std::size_t max_rates = 3);

 private:
  struct Sample {
    std::int64_t t_us;
    std::vector<std::pair<std::string, std::int64_t>> counters;
  };
  struct Entry {
    heartbeat_t last;
    std::deque<Sample> samples;
  };
  std::map<std::pair<std::string, std::int32_t>, Entry> entries_;
};

}  // namespace lcdr::launch
