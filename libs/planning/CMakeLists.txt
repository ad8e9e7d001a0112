# Mission planning: the Planner (no LCM) and the PlannerNode behind services/planner
# (lcdr-planner). Unit tests here; the message-level test runs the lcdr-planner process.
lcdr_add_library(planning
  SOURCES
    src/messages.cpp
    src/mission.cpp
    src/path_check.cpp
    src/planner.cpp
    src/planner_node.cpp
    src/trajectory_slice.cpp
  DEPS
    lcdr::config
    lcdr::contract
    lcdr::lcmio
    lcdr::lcmtypes
    lcdr::model
    lcdr::tension
    lcdr::trajectory
    Eigen3::Eigen)

lcdr_add_test(planning
  SOURCES
    test/messages_test.cpp
    test/path_check_test.cpp
    test/planner_node_test.cpp
    test/planner_test.cpp
    test/trajectory_slice_test.cpp
  DEPS
    lcdr::planning
    lcdr::test_messages)

# Runs build/bin/lcdr-planner on private LCM ports (slots 20..29, tests/CMakeLists.txt).
lcdr_add_test(planner_process
  SOURCES
    test/planner_process_test.cpp
  DEPS
    lcdr::planning
    lcdr::test_support)
add_dependencies(lcdr-test-planner_process lcdr-planner)
