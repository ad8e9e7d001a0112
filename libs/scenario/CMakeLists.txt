lcdr_add_library(scenario
  SOURCES
    src/metrics.cpp
    src/scenario.cpp
  DEPS
    lcdr::config
    lcdr::lcmio
    lcdr::lcmtypes
    Eigen3::Eigen
  PRIVATE_DEPS
    lcdr::trajectory
    yaml-cpp)

# An encoder_fault is checked against the robot of the scenario's config (else this one).
target_compile_definitions(lcdr_scenario PRIVATE LCDR_DEFAULT_CONFIG="${LCDR_DEFAULT_CONFIG}")

lcdr_add_test(scenario SOURCES test/scenario_test.cpp DEPS lcdr::scenario lcdr::trajectory)
