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

lcdr_add_test(scenario SOURCES test/scenario_test.cpp DEPS lcdr::scenario lcdr::trajectory)
