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

# lcdr-bench-latency: one LCM round trip between two processes (200-byte datagram), p50/p99:
# the floor the chain's latency is compared with.
lcdr_add_executable(bench-latency
  SOURCES
    bench_latency.cpp
  DEPS
    lcdr::bench_common
    CLI11::CLI11
    PkgConfig::LCM)

# Smoke test: a short run on a port of its own (slot 95); prints the figures, asserts none.
add_test(NAME bench_latency_smoke
  COMMAND lcdr-bench-latency --count 300 --warmup 50 --rate-hz 2000 --lcm-url "udpm://239.255.76.67:7795?ttl=0"
          --chain-us 200,400)
set_tests_properties(bench_latency_smoke PROPERTIES TIMEOUT 60 LABELS bench
  PASS_REGULAR_EXPRESSION "round_trip_us p50 [0-9.]+ p99 [0-9.]+ max [0-9.]+ mean [0-9.]+.*chain p50 200.0 us = [0-9.]+ x")
# lcdr-bench-wake: how late the host wakes a thread at the loop's rate (cyclictest-like), the
# scheduling floor under every process of the chain. No LCM: no slot.
lcdr_add_executable(bench-wake
  SOURCES
    bench_wake.cpp
  DEPS
    lcdr::bench_common
    CLI11::CLI11
    Threads::Threads)
add_test(NAME bench_wake_smoke COMMAND lcdr-bench-wake --seconds 0.5 --rate-hz 2000)
set_tests_properties(bench_wake_smoke PROPERTIES TIMEOUT 30 LABELS bench
  PASS_REGULAR_EXPRESSION "cpu 0: 1000 wakes, late p50 [0-9.]+ p99 [0-9.]+ p99.9 [0-9.]+ max [0-9.]+ us.*wake_late_us all")

# The deployed loop's three hops (simulator -> estimator -> controller -> simulator), slot 100.
add_test(NAME bench_latency_three_hops_smoke
  COMMAND lcdr-bench-latency --hops 3 --count 300 --warmup 50 --rate-hz 2000 --lcm-url "udpm://239.255.76.67:7800?ttl=0")
set_tests_properties(bench_latency_three_hops_smoke PROPERTIES TIMEOUT 60 LABELS bench
  PASS_REGULAR_EXPRESSION "3 hops, .*\\(0 lost\\).*round_trip_us p50 [0-9.]+ p99")

# lcdr-bench-model: kinematics and statics per call (IK, winch lengths, their Jacobian, W, FK),
# the shipped parallelogram geometry against a surveyed one (docs/model.md §15).
lcdr_add_executable(bench-model
  SOURCES
    bench_model.cpp
  DEPS
    benchmark::benchmark
    lcdr::bench_common
    lcdr::config
    lcdr::model)

# Smoke test: a short run; exits non-zero if the surveyed FK does not invert its IK.
add_test(NAME bench_model_smoke
  COMMAND lcdr-bench-model --quick --benchmark_min_time=0.01)
set_tests_properties(bench_model_smoke PROPERTIES TIMEOUT 60 LABELS bench)
