lcdr_add_library(physics
  SOURCES
    src/platform_sim.cpp
  DEPS
    lcdr::config
    lcdr::model
    Eigen3::Eigen
  PRIVATE_DEPS
    lcdr::tension
    PkgConfig::ODE)

lcdr_add_test(physics SOURCES test/platform_sim_test.cpp DEPS lcdr::physics lcdr::tension)
