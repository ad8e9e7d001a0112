# bench_common: the command line (--quick, --config, --benchmark_* pass-through) and the
# timing statistics shared by the benchmark tools (lcdr-bench-tension, lcdr-bench-estimator).
lcdr_add_library(bench_common
  SOURCES
    src/options.cpp
    src/timing.cpp
  DEPS
    benchmark::benchmark)
