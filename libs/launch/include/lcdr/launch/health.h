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
  std::string host;                  ///< heartbeat_t::host
  std::string name;
  std::int32_t pid = 0;
  std::string instance_id;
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


/// Two or more live instances of one process name: on two hosts, or twice on one host.
struct NameConflict {
  std::string name;
  std::vector<std::string> where;    ///< "host pid N" of each instance
};

class HealthMonitor {
 public:
  /// A HEARTBEAT received at `now_us` (monotonic). It is validated first (contract::validateHeartbeat):
  /// a bad one is counted in rejected() and returns false. Processes are told apart by their
  /// instance id (host, boot, pid and start), so equal pids on two hosts stay two processes.
  bool add(const heartbeat_t& heartbeat, std::int64_t now_us);
  /// Every process heard, sorted by name, then host. Rates over the last ~2 s of heartbeats.
  std::vector<ProcessHealth> snapshot(std::int64_t now_us) const;
  /// A table, one line per process: host, name, pid, state, heartbeat age and rate, the top
  /// `max_rates` counter rates, the last error.
  static std::string table(const std::vector<ProcessHealth>& processes, std::size_t max_rates = 3);
  /// Names heard from more than one instance with a HEARTBEAT younger than `live_s`.
  static std::vector<NameConflict> conflicts(const std::vector<ProcessHealth>& processes, double live_s = 1.0);
  /// The hosts of `expected` from which no HEARTBEAT was heard.
  static std::vector<std::string> silentHosts(const std::vector<ProcessHealth>& processes,
                                              const std::vector<std::string>& expected);
  std::int64_t rejected() const { return rejected_; }
  const std::string& lastRejection() const { return last_rejection_; }

 private:
  struct Sample {
    std::int64_t t_us;
    std::vector<std::pair<std::string, std::int64_t>> counters;
  };
  struct Entry {
    heartbeat_t last;
    std::deque<Sample> samples;
  };
  std::map<std::string, Entry> entries_;   // by instance id
  std::int64_t rejected_ = 0;
  std::string last_rejection_;
};

}  // namespace lcdr::launch
