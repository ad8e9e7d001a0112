// lcdr-bench-wake: the host's own wake-up floor at the loop's rate, with no LCM and no
// computation. One thread per CPU (pinned) sleeps to absolute deadlines one control period
// apart (clock_nanosleep, CLOCK_MONOTONIC, TIMER_ABSTIME) and records how late it woke, as
// cyclictest does. Every process of the chain waits like this or on a datagram, so no
// process of this host can answer more reliably than this: a wake later than one period
// here is a step that any 1 kHz loop on this host would have missed. docs/architecture.md,
// "Real time on this host", compares the chain's figures with it.
//
//   lcdr-bench-wake [--rate-hz HZ] [--seconds S] [--cpus LIST]
//   chrt -f 80 lcdr-bench-wake ...           # the threads inherit the policy and priority
//
// It prints figures; it never judges them (timing depends on the machine and its load).
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "lcdr/bench/timing.h"

namespace {

std::int64_t nowNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

struct CpuResult {
  int cpu = -1;
  bool pinned = false;
  std::vector<double> late_ns;   // one per wake-up
};

void wakeLoop(CpuResult& r, std::int64_t period_ns, std::int64_t wakes) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(r.cpu, &set);
  r.pinned = ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set) == 0;
  r.late_ns.reserve(static_cast<std::size_t>(wakes));
  std::int64_t next = nowNs() + period_ns;
  for (std::int64_t i = 0; i < wakes; ++i) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(next / 1000000000);
    ts.tv_nsec = static_cast<long>(next % 1000000000);
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
    }
    const std::int64_t now = nowNs();
    r.late_ns.push_back(static_cast<double>(now - next));
    next += period_ns;
    // Like the simulator's pacer: a wake more than a period late skips to the present
    // instead of replaying the periods it missed.
    if (next < now) next = now + period_ns - (now - next) % period_ns;
  }
}

struct Summary {
  std::size_t n = 0;
  double p50_us = 0, p99_us = 0, p999_us = 0, max_us = 0;
  std::size_t over_300us = 0, over_period = 0;
};

Summary summarise(std::vector<double> late_ns, double period_ns) {
  Summary s;
  s.n = late_ns.size();
  if (s.n == 0) return s;
  for (const double l : late_ns) {
    if (l >= 300e3) ++s.over_300us;
    if (l >= period_ns) ++s.over_period;
  }
  s.max_us = *std::max_element(late_ns.begin(), late_ns.end()) * 1e-3;
  s.p50_us = lcdr::bench::percentile(late_ns, 0.50) * 1e-3;
  s.p99_us = lcdr::bench::percentile(late_ns, 0.99) * 1e-3;
  s.p999_us = lcdr::bench::percentile(late_ns, 0.999) * 1e-3;
  return s;
}

void print(const char* what, const Summary& s, double seconds) {
  std::printf("%s: %zu wakes, late p50 %.1f p99 %.1f p99.9 %.1f max %.1f us; %zu >= 300 us, %zu >= one period (%.1f per minute)\n",
              what, s.n, s.p50_us, s.p99_us, s.p999_us, s.max_us, s.over_300us, s.over_period,
              seconds > 0 ? s.over_period * 60.0 / seconds : 0.0);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lcdr-bench-wake: how late this host wakes a thread at the loop's rate (the scheduling floor)"};
  double rate_hz = 1000.0, seconds = 10.0;
  std::vector<int> cpus;
  app.add_option("--rate-hz", rate_hz, "wake-ups per second per thread (the control rate)")
      ->check(CLI::Range(1.0, 100000.0))
      ->capture_default_str();
  app.add_option("--seconds", seconds, "how long to measure")->check(CLI::Range(0.01, 3600.0))->capture_default_str();
  app.add_option("--cpus", cpus, "CPUs to measure on, one thread each (default: every CPU this process may use)")
      ->check(CLI::Range(0, CPU_SETSIZE - 1));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (::sched_getaffinity(0, sizeof allowed, &allowed) != 0) {
    std::perror("lcdr-bench-wake: sched_getaffinity");
    return 1;
  }
  if (cpus.empty()) {
    for (int c = 0; c < CPU_SETSIZE; ++c) {
      if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
    }
  }
  for (const int c : cpus) {
    if (!CPU_ISSET(c, &allowed)) {
      std::fprintf(stderr, "lcdr-bench-wake: --cpus: CPU %d is not in this process's affinity mask\n", c);
      return 2;
    }
  }

  const double period_ns = 1e9 / rate_hz;
  const auto wakes = static_cast<std::int64_t>(seconds * rate_hz);
  std::vector<CpuResult> results(cpus.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < cpus.size(); ++i) {
    results[i].cpu = cpus[i];
    threads.emplace_back(wakeLoop, std::ref(results[i]), static_cast<std::int64_t>(period_ns), wakes);
  }
  for (auto& t : threads) t.join();

  int policy = ::sched_getscheduler(0);
  sched_param sp{};
  ::sched_getparam(0, &sp);
  std::printf("lcdr-bench-wake: %zu thread(s) at %.0f Hz for %.1f s, %s priority %d\n", cpus.size(), rate_hz, seconds,
              policy == SCHED_FIFO ? "SCHED_FIFO" : policy == SCHED_RR ? "SCHED_RR" : "SCHED_OTHER", sp.sched_priority);
  std::vector<double> all;
  for (const auto& r : results) {
    const std::string what = "cpu " + std::to_string(r.cpu) + (r.pinned ? "" : " (not pinned)");
    print(what.c_str(), summarise(r.late_ns, period_ns), seconds);
    all.insert(all.end(), r.late_ns.begin(), r.late_ns.end());
  }
  print("wake_late_us all", summarise(std::move(all), period_ns), seconds);
  return 0;
}
