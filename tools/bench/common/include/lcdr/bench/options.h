#pragma once
// Command line of the benchmark tools:
//
//     <tool> [--quick] [--config=PATH | --config PATH] [--benchmark_* flags...]
//
//   --quick (or LCDR_BENCH_QUICK set, non-empty and not "0"): short run; unless a
//   --benchmark_min_time is given, the tool's quick min time is added for Google Benchmark.
//   Every other argument goes to Google Benchmark, which rejects what it does not know.
#include <memory>
#include <string>
#include <vector>

namespace lcdr::bench {

struct Options {
  bool quick = false;
  std::string config_path;
  bool text_to_stderr = false;        // --benchmark_format=json|csv owns stdout
  std::vector<char*> benchmark_argv;  // what Google Benchmark gets, null-terminated
  std::shared_ptr<std::string> quick_min_time_flag;  // storage behind the added flag, if any
};

/// Parses the command line; `default_config` is the config path without --config and
/// `quick_min_time` the --benchmark_min_time value (e.g. "0.02") added in quick mode.
Options parseOptions(int argc, char** argv, const std::string& default_config,
                     const std::string& quick_min_time);

/// Hands options.benchmark_argv to benchmark::Initialize. Returns false, after printing the
/// usage to stderr, if Google Benchmark left arguments it does not know (exit status 1).
bool initializeBenchmark(Options& options);

}  // namespace lcdr::bench
