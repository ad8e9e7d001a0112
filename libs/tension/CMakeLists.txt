lcdr_add_library(tension
  SOURCES
    src/cable_bounds.cpp
    src/tension_solver.cpp
  DEPS
    Eigen3::Eigen)

lcdr_add_test(tension
  SOURCES
    test/cable_bounds_test.cpp
    test/reference_solver.cpp
    test/tension_solver_test.cpp
  DEPS
    lcdr::tension
    lcdr::model
    lcdr::test_workspace
  TIMEOUT 600)
# lcdr::test_allocations replaces the global operator new of this binary: a test of its own.
lcdr_add_test(tension_allocation
  SOURCES test/solve_allocation_test.cpp
  DEPS lcdr::tension lcdr::model lcdr::test_allocations)
