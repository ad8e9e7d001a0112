lcdr_add_library(scenario
  SOURCES
    src/metrics.cpp
    src/runner.cpp
    src/scenario.cpp
  DEPS
    lcdr::config
    lcdr::lcmio
    Eigen3::Eigen
  PRIVATE_DEPS
    lcdr::trajectory
    yaml-cpp)
target_compile_definitions(lcdr_scenario PRIVATE
  LCDR_DEFAULT_CONFIG="${LCDR_DEFAULT_CONFIG}"
  LCDR_LCM_LOGGER="${LCM_LOGGER_EXECUTABLE}")

lcdr_add_test(scenario SOURCES test/scenario_test.cpp DEPS lcdr::scenario lcdr::trajectory)
