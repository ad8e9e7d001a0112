// lcdr-fuzz: floods LCM channels with hostile datagrams (lcdr::fuzz::HostileTraffic: random bytes,
// truncated messages, other types, absurd values; never a valid command), for fault-injection
// tests of a running deployment. Prints what it sent per kind. Exit codes: 0 done, 2 bad arguments.
//
//   lcdr-fuzz --lcm-url URL --rate-hz 2000 --duration 5 [--channels CABLE_STATE,HEARTBEAT] [--seed 1]
#include <chrono>
#include <cstdio>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "lcdr/cli/service.h"
#include "lcdr/fuzz/hostile.h"
#include "lcdr/lcmio/node.h"

int main(int argc, char** argv) {
  using namespace lcdr;
  CLI::App app{"lcdr-fuzz: hostile datagrams on LCM channels (fault-injection tests)"};
  std::string url, channel_list;
  double rate_hz = 2000.0, duration_s = 5.0, delay_s = 0.0;
  std::uint64_t seed = 1;
  app.add_option("--lcm-url", url, "LCM URL (default $LCM_DEFAULT_URL, else the project default)");
  app.add_option("--rate-hz", rate_hz, "datagrams per second on each channel")->check(CLI::Range(1.0, 20000.0));
  app.add_option("--duration", duration_s, "how long [s]")->check(CLI::Range(0.0, 3600.0));
  app.add_option("--delay", delay_s, "wait this long before starting [s]")->check(CLI::Range(0.0, 3600.0));
  app.add_option("--channels", channel_list, "comma-separated channels (default: all of lcdr/channels.h)");
  app.add_option("--seed", seed, "random seed");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : cli::kExitUsage;
  }
  std::vector<std::string> targets;
  if (channel_list.empty()) {
    targets = fuzz::HostileTraffic::channels();
  } else {
    std::stringstream ss(channel_list);
    for (std::string c; std::getline(ss, c, ',');) {
      bool known = false;
      for (const auto& k : fuzz::HostileTraffic::channels()) known = known || k == c;
      if (!known) {
        std::fprintf(stderr, "lcdr-fuzz: --channels: unknown channel '%s'\n", c.c_str());
        return cli::kExitUsage;
      }
      targets.push_back(c);
    }
  }
  lcm::LCM lcm(lcmio::lcmUrl(url));
  if (!lcm.good()) {
    std::fprintf(stderr, "lcdr-fuzz: cannot open LCM on '%s'\n", lcmio::lcmUrl(url).c_str());
    return cli::kExitUsage;
  }
  lcmio::installStopSignals();
  std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
  fuzz::HostileTraffic traffic(seed);
  const auto period = std::chrono::duration<double>(1.0 / rate_hz);
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  std::int64_t sent = 0;
  while (!lcmio::stopRequested() && std::chrono::steady_clock::now() - start < std::chrono::duration<double>(duration_s)) {
    for (const std::string& channel : targets) {
      const std::vector<std::uint8_t> b = traffic.next(channel);
      lcm.publish(channel, b.data(), static_cast<unsigned int>(b.size()));
      ++sent;
    }
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
    // Behind by more than a second (a loaded host): do not burst to catch up.
    if (std::chrono::steady_clock::now() - next > std::chrono::seconds(1)) next = std::chrono::steady_clock::now();
  }
  const auto& c = traffic.counts();
  std::printf("lcdr-fuzz: sent %lld datagrams on %zu channels: %lld random bytes, %lld truncated, %lld other type, "
              "%lld absurd values\n",
              static_cast<long long>(sent), targets.size(), static_cast<long long>(c[0]), static_cast<long long>(c[1]),
              static_cast<long long>(c[2]), static_cast<long long>(c[3]));
  return 0;
}
