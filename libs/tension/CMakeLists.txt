lcdr_add_library(tension
  SOURCES
    src/tension_solver.cpp
  DEPS
    Eigen3::Eigen)

lcdr_add_test(tension
  SOURCES
    test/reference_solver.cpp
    test/tension_solver_test.cpp
  DEPS
    lcdr::tension
    lcdr::model
  TIMEOUT 600)
