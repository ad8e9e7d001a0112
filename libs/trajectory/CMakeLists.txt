lcdr_add_library(trajectory
  SOURCES
    src/circle.cpp
    src/piecewise_polynomial.cpp
    src/quintic.cpp
  DEPS
    Eigen3::Eigen)

lcdr_add_test(trajectory
  SOURCES
    test/circle_test.cpp
    test/evaluate_allocation_test.cpp
    test/piecewise_polynomial_test.cpp
    test/quintic_test.cpp
  DEPS
    lcdr::test_allocations   # counts allocations for evaluate_allocation_test.cpp (whole binary)
    lcdr::trajectory)
