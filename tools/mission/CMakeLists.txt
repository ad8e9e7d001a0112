# lcdr-mission: sends one mission to lcdr-planner and waits for its answer. The logic is the
# library lcdr_mission_cli (headers in include/lcdr/mission_cli/) so the tests call it directly;
# src/main.cpp only hands over argv.
lcdr_add_library(mission_cli
  SOURCES
    src/mission_cli.cpp
  DEPS
    lcdr::cli
    lcdr::dds_logic
    lcdr::lcmio
    lcdr::planning
  PRIVATE_DEPS
    CLI11::CLI11)

lcdr_add_executable(mission
  SOURCES
    src/main.cpp
  DEPS
    lcdr::mission_cli)

lcdr_add_test(mission_cli
  SOURCES
    test/mission_cli_test.cpp
  DEPS
    lcdr::mission_cli)

# Runs build/bin/lcdr-mission against a running build/bin/lcdr-planner (LCM slots 25..29).
lcdr_add_test(mission_process
  SOURCES
    test/mission_process_test.cpp
  DEPS
    lcdr::planning
    lcdr::test_support)
add_dependencies(lcdr-test-mission_process lcdr-mission lcdr-planner)
# The test plays the estimator with the planner tests' PoseFeeder.
target_include_directories(lcdr-test-mission_process PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../libs/planning/test)
