# lcdr-bench-estimator: time per pose estimate (closed-form FK alone, and the full
# Estimator::update with Ceres) on the paper's circle with quantised encoder lengths.
lcdr_add_executable(bench-estimator
  SOURCES
    bench_estimator.cpp
  DEPS
    benchmark::benchmark
    lcdr::bench_common
    lcdr::config
    lcdr::estimation
    lcdr::model
    lcdr::tension
    lcdr::trajectory)

# Smoke test: a short run; exits non-zero only if set-up or the accuracy check fails.
add_test(NAME bench_estimator_smoke
  COMMAND lcdr-bench-estimator --quick --benchmark_min_time=0.01)
set_tests_properties(bench_estimator_smoke PROPERTIES TIMEOUT 120 LABELS bench)
