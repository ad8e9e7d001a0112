// lcdr-record: records every channel of the LCM URL into a log, losing nothing below the
// loop's priority (libs/launch/include/lcdr/launch/record.h). Takes lcm-logger's options as
// lcdr-launch --record and lcdr-run use them:
//   lcdr-record [--lcm-url=URL] [--force] [--quiet] [--flush-interval=MS] LOG
// Stops on SIGINT/SIGTERM, writes what is buffered, prints what it recorded and dropped.
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include <CLI/CLI.hpp>

#include "lcdr/launch/record.h"

namespace {
std::atomic<bool> g_stop{false};
void onStop(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lcdr-record: records every channel of an LCM URL into an LCM log"};
  lcdr::launch::RecordOptions options;
  bool quiet = false;
  const char* env = std::getenv("LCM_DEFAULT_URL");
  options.lcm_url = env != nullptr && *env != '\0' ? env : "udpm://239.255.76.67:7667?ttl=0";
  app.add_option("--lcm-url", options.lcm_url, "LCM URL (default: $LCM_DEFAULT_URL)");
  app.add_flag("--force", options.force, "overwrite an existing log");
  app.add_flag("--quiet", quiet, "no summary at the end");
  app.add_option("--flush-interval", options.flush_interval_ms, "flush the log every MS milliseconds")
      ->check(CLI::Range(1, 60000))
      ->capture_default_str();
  app.add_option("log", options.log_path, "the log file")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  struct sigaction sa {};
  sa.sa_handler = onStop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  try {
    const lcdr::launch::RecordStats s = lcdr::launch::record(options, g_stop);
    if (!quiet || s.dropped > 0)
      std::fprintf(stderr, "lcdr-record: %lld messages recorded, %lld dropped (memory cap), peak buffer %zu bytes\n",
                   static_cast<long long>(s.recorded), static_cast<long long>(s.dropped), s.peak_buffered_bytes);
    return s.dropped > 0 ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "lcdr-record: " << e.what() << "\n";
    return 1;
  }
}
