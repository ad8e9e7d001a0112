lcdr_add_library(control
  SOURCES
    src/controller.cpp
    src/controller_node.cpp
  DEPS
    lcdr::config
    lcdr::contract
    lcdr::estimation
    lcdr::lcmio
    lcdr::model
    lcdr::tension
    lcdr::trajectory)

lcdr_add_test(control SOURCES test/controller_test.cpp test/controller_node_test.cpp DEPS lcdr::control lcdr::physics lcdr::test_messages)
# lcdr::test_allocations replaces the global operator new of this binary: a test of its own.
lcdr_add_test(control_allocation
  SOURCES test/step_allocation_test.cpp
  DEPS lcdr::control lcdr::model lcdr::test_allocations lcdr::test_messages)
lcdr_add_test(controller_process
  SOURCES test/controller_process_test.cpp
  DEPS lcdr::control lcdr::model lcdr::test_messages lcdr::test_support)
add_dependencies(lcdr-test-controller_process lcdr-controller)
