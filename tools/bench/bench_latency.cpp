// lcdr-bench-latency: the physical floor of the loop's latency on this machine. A child
// process echoes every datagram it receives on one channel onto another; this process sends
// a datagram (200 bytes by default, the size of a CABLE_STATE), waits for its echo and times
// the round trip, at the loop's rate. Two hops through the kernel and two wake-ups, as a
// sample -> command exchange between the actuator side and the controller needs at least,
// with no computation. The chain's latency can be printed as a multiple of it (--chain-us).
// --hops 3 relays through two children instead: actuator -> estimator -> controller ->
// actuator, the deployed loop's three hops with no computation (docs/architecture.md,
// "Known gaps").
//
//   lcdr-bench-latency [--lcm-url URL] [--count N] [--size BYTES] [--rate-hz HZ] [--hops N] [--chain-us P50[,P99]]
//   chrt -f 20 lcdr-bench-latency ...        # both processes under SCHED_FIFO (inherited)
//
// It prints figures; it never judges them (timing depends on the machine and its load).
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include <lcm/lcm-cpp.hpp>

#include "lcdr/bench/timing.h"

namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kPong = "LCDR_BENCH_PONG";

// The channel of hop i (0: what this process sends); the last relay answers on kPong.
std::string hopChannel(int i) { return i == 0 ? "LCDR_BENCH_PING" : "LCDR_BENCH_HOP" + std::to_string(i); }

// A relay: republishes every datagram of channel `in` on `out` until its parent goes.
[[noreturn]] void relay(const std::string& url, pid_t parent, int index, const std::string& in, const std::string& out) {
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (::getppid() != parent) ::_exit(0);
  // Under SCHED_FIFO each stage one step below the one before, as deploy/sim.yaml ranks the
  // simulator, estimator and controller (20, 18, 16): a stage that wakes the next one keeps
  // the CPU only until it blocks.
  sched_param sp{};
  if (::sched_getscheduler(0) == SCHED_FIFO && ::sched_getparam(0, &sp) == 0 && sp.sched_priority > 2 * (index + 1)) {
    sp.sched_priority -= 2 * (index + 1);
    ::sched_setscheduler(0, SCHED_FIFO, &sp);
  }
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    std::fprintf(stderr, "lcdr-bench-latency: relay: cannot use LCM on %s\n", url.c_str());
    ::_exit(1);
  }
  struct Echo {
    lcm::LCM* lcm;
    std::string out;
    void handle(const lcm::ReceiveBuffer* rbuf, const std::string&) { lcm->publish(out, rbuf->data, rbuf->data_size); }
  } e{&lcm, out};
  lcm.subscribe(in, &Echo::handle, &e);
  for (;;) lcm.handleTimeout(1000);
}

// A bystander: a process on the same URL subscribed to a channel nobody publishes, at normal
// priority, like the planner or the bridge beside the loop. On udpm:// the kernel still hands
// it every datagram (its receive thread wakes, reads and drops it); on mpudpm:// it is on
// another port and hears nothing.
[[noreturn]] void bystander(const std::string& url, pid_t parent) {
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (::getppid() != parent) ::_exit(0);
  sched_param normal{};
  ::sched_setscheduler(0, SCHED_OTHER, &normal);
  lcm::LCM lcm(url);
  struct Drop {
    void handle(const lcm::ReceiveBuffer*, const std::string&) {}
  } drop;
  lcm.subscribe("LCDR_BENCH_NOBODY", &Drop::handle, &drop);
  for (;;) lcm.handleTimeout(1000);
}

struct Waiter {
  std::uint32_t want = 0;
  bool got = false;
  void handle(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    std::uint32_t id = 0;
    if (rbuf->data_size >= sizeof id) std::memcpy(&id, rbuf->data, sizeof id);
    if (id == want) got = true;
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lcdr-bench-latency: LCM round trip between two processes (the loop's latency floor)"};
  std::string url = "udpm://239.255.76.67:7799?ttl=0";
  int count = 5000, size = 200, warmup = 200, listeners = 0, hops = 2;
  double rate_hz = 1000.0;
  std::string chain;
  app.add_option("--lcm-url", url, "LCM URL (use the deployment's URL kind on a port of its own)")->capture_default_str();
  app.add_option("--count", count, "round trips timed")->check(CLI::Range(10, 10000000))->capture_default_str();
  app.add_option("--warmup", warmup, "round trips before timing")->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--size", size, "datagram size [bytes]")->check(CLI::Range(4, 60000))->capture_default_str();
  app.add_option("--rate-hz", rate_hz, "round trips per second (0: back to back)")
      ->check(CLI::Range(0.0, 100000.0))
      ->capture_default_str();
  app.add_option("--listeners", listeners, "bystander processes on the URL (normal priority), as the planner, bridge...")
      ->check(CLI::Range(0, 32))
      ->capture_default_str();
  app.add_option("--hops", hops, "hops of the exchange: 2 a round trip, 3 the deployed loop's (sim, estimator, controller)")
      ->check(CLI::Range(2, 8))
      ->capture_default_str();
  app.add_option("--chain-us", chain, "the chain's latency P50[,P99] [us], printed as a multiple of the floor");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (url.find("://") == std::string::npos) {
    std::fprintf(stderr, "lcdr-bench-latency: --lcm-url: expected an LCM URL like udpm://239.255.76.67:7799?ttl=0, got '%s'\n",
                 url.c_str());
    return 2;
  }
  double chain_p50 = 0.0, chain_p99 = 0.0;
  if (!chain.empty()) {
    char* end = nullptr;
    chain_p50 = std::strtod(chain.c_str(), &end);
    if (end != nullptr && *end == ',') chain_p99 = std::strtod(end + 1, &end);
    if (end == nullptr || *end != '\0' || !(chain_p50 > 0.0) || chain_p99 < 0.0) {
      std::fprintf(stderr, "lcdr-bench-latency: --chain-us: expected P50[,P99] in microseconds (> 0), got '%s'\n",
                   chain.c_str());
      return 2;
    }
  }

  const pid_t parent = ::getpid();
  std::vector<pid_t> others;
  for (int i = 0; i + 1 < hops; ++i) {
    const pid_t p = ::fork();
    if (p < 0) {
      std::perror("lcdr-bench-latency: fork");
      for (const pid_t o : others) ::kill(o, SIGTERM);
      return 1;
    }
    if (p == 0) relay(url, parent, i, hopChannel(i), i + 2 == hops ? kPong : hopChannel(i + 1));
    others.push_back(p);
  }
  for (int i = 0; i < listeners; ++i) {
    const pid_t p = ::fork();
    if (p == 0) bystander(url, parent);
    if (p > 0) others.push_back(p);
  }

  int rc = 0;
  {
    lcm::LCM lcm(url);
    if (!lcm.good()) {
      std::fprintf(stderr, "lcdr-bench-latency: cannot use LCM on %s\n", url.c_str());
      rc = 1;
    } else {
      Waiter waiter;
      lcm.subscribe(kPong, &Waiter::handle, &waiter);
      std::vector<std::uint8_t> payload(static_cast<std::size_t>(size), 0x5a);
      std::vector<double> samples_ns;
      samples_ns.reserve(static_cast<std::size_t>(count));
      int lost = 0;
      const auto period = rate_hz > 0 ? std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate_hz))
                                      : std::chrono::nanoseconds(0);
      auto next = Clock::now();
      // The echo may need a moment to subscribe: the warm-up waits for its first answer.
      const auto ready_by = Clock::now() + std::chrono::seconds(5);
      for (std::uint32_t id = 1; static_cast<int>(samples_ns.size()) < count; ++id) {
        const bool warming = static_cast<int>(id) <= warmup;
        std::memcpy(payload.data(), &id, sizeof id);
        waiter.want = id;
        waiter.got = false;
        const auto t0 = Clock::now();
        lcm.publish(hopChannel(0), payload.data(), static_cast<unsigned>(payload.size()));
        const auto give_up = t0 + std::chrono::milliseconds(100);
        while (!waiter.got && Clock::now() < give_up) lcm.handleTimeout(100);
        const auto t1 = Clock::now();
        if (!waiter.got) {
          if (warming && Clock::now() < ready_by) continue;
          if (warming) {
            std::fprintf(stderr, "lcdr-bench-latency: no echo within 5 s on %s\n", url.c_str());
            rc = 1;
            break;
          }
          ++lost;
        } else if (!warming) {
          samples_ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
        }
        if (period.count() > 0) {
          next += period;
          if (next < Clock::now()) next = Clock::now();   // overran: skip to the present
          std::this_thread::sleep_until(next);
        }
      }
      if (rc == 0) {
        std::vector<double> sorted = samples_ns;
        const double p50 = lcdr::bench::percentile(sorted, 0.50) * 1e-3;
        const double p99 = lcdr::bench::percentile(sorted, 0.99) * 1e-3;
        const double max = *std::max_element(samples_ns.begin(), samples_ns.end()) * 1e-3;
        double mean = 0.0;
        for (const double s : samples_ns) mean += s * 1e-3;
        mean /= static_cast<double>(samples_ns.size());
        std::printf("lcdr-bench-latency: %d round trips of %d bytes, %d hops, on %s at %.0f Hz, %d bystanders (%d lost)\n",
                    count, size, hops, url.c_str(), rate_hz, listeners, lost);
        std::printf("round_trip_us p50 %.1f p99 %.1f max %.1f mean %.1f\n", p50, p99, max, mean);
        if (chain_p50 > 0.0) {
          std::printf("chain p50 %.1f us = %.2f x the floor's p50", chain_p50, chain_p50 / p50);
          if (chain_p99 > 0.0) std::printf("; chain p99 %.1f us = %.2f x the floor's p99", chain_p99, chain_p99 / p99);
          std::printf("\n");
        }
      }
    }
  }
  for (const pid_t p : others) {
    ::kill(p, SIGTERM);
    int status = 0;
    while (::waitpid(p, &status, 0) < 0 && errno == EINTR) {
    }
  }
  return rc;
}
