#include "lcdr/bench/options.h"

#include <cstdio>
#include <cstdlib>

#include <benchmark/benchmark.h>

namespace lcdr::bench {
namespace {

bool startsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

}  // namespace

Options parseOptions(int argc, char** argv, const std::string& default_config,
                     const std::string& quick_min_time) {
  Options options;
  options.config_path = default_config;
  const char* env = std::getenv("LCDR_BENCH_QUICK");
  options.quick = env != nullptr && *env != '\0' && std::string(env) != "0";
  bool has_min_time = false;
  options.benchmark_argv.push_back(argv[0]);
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--quick") {
      options.quick = true;
    } else if (startsWith(arg, "--config=")) {
      options.config_path = arg.substr(9);
    } else if (arg == "--config" && i + 1 < argc) {
      options.config_path = argv[++i];
    } else {
      if (startsWith(arg, "--benchmark_min_time")) has_min_time = true;
      if (startsWith(arg, "--benchmark_format=") && arg != "--benchmark_format=console") {
        options.text_to_stderr = true;
      }
      options.benchmark_argv.push_back(argv[i]);
    }
  }
  if (options.quick && !has_min_time) {
    options.quick_min_time_flag =
        std::make_shared<std::string>("--benchmark_min_time=" + quick_min_time);
    options.benchmark_argv.push_back(options.quick_min_time_flag->data());
  }
  options.benchmark_argv.push_back(nullptr);
  return options;
}

bool initializeBenchmark(Options& options) {
  const char* program = options.benchmark_argv.front();
  int bench_argc = static_cast<int>(options.benchmark_argv.size()) - 1;
  benchmark::Initialize(&bench_argc, options.benchmark_argv.data());
  if (benchmark::ReportUnrecognizedArguments(bench_argc, options.benchmark_argv.data())) {
    std::fprintf(stderr, "usage: %s [--quick] [--config=PATH] [--benchmark_* flags]\n", program);
    return false;
  }
  return true;
}

}  // namespace lcdr::bench
