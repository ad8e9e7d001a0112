# The physics simulator process and its benchmark; the logic is in libs/physics and
# libs/simulator.
lcdr_add_executable(sim SOURCES main.cpp DEPS lcdr::simulator lcdr::cli CLI11::CLI11)
lcdr_add_executable(bench-sim SOURCES bench_sim.cpp DEPS lcdr::physics CLI11::CLI11)
