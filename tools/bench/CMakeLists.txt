add_subdirectory(common)

# Benchmarks. lcdr-bench-tension: time per solve of Eq. 22, our TensionSolver against
# NLopt SLSQP (the fmincon analogue), on the paper's circle and random workspace points.
lcdr_add_executable(bench-tension
  SOURCES
    bench_tension.cpp
    slsqp_baseline.cpp
  DEPS
    benchmark::benchmark
    lcdr::bench_common
    lcdr::config
    lcdr::model
    lcdr::tension
    lcdr::trajectory
    ${LCDR_NLOPT_TARGET})

# Smoke test: a short run; exits non-zero if SLSQP and TensionSolver disagree.
add_test(NAME bench_tension_smoke
  COMMAND lcdr-bench-tension --quick --benchmark_min_time=0.01)
set_tests_properties(bench_tension_smoke PROPERTIES TIMEOUT 60 LABELS bench)
