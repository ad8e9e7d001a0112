# The physics simulator process and its benchmark; the logic is in libs/physics and
# libs/simulator.
lcdr_add_executable(sim SOURCES main.cpp DEPS lcdr::simulator lcdr::cli CLI11::CLI11)
lcdr_add_executable(bench-sim SOURCES bench_sim.cpp DEPS lcdr::physics CLI11::CLI11)

# The benchmark must at least run (its figures are read by people, not asserted).
add_test(NAME bench_sim_smoke COMMAND lcdr-bench-sim --seconds 0.05 --repeats 1)
set_tests_properties(bench_sim_smoke PROPERTIES LABELS bench TIMEOUT 60)
