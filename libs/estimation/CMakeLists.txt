# lcdr::estimation: the pose estimator (closed-form FK + Ceres refinement over all winches,
# fault isolation, Kalman velocity) and its LCM node. All of Ceres is in
# src/winch_length_fit.cpp, a private dependency.
if(NOT TARGET Ceres::ceres)
  find_package(Ceres REQUIRED)
endif()

lcdr_add_library(estimation
  SOURCES
    src/compliance.cpp
    src/estimator.cpp
    src/estimator_node.cpp
    src/position_filter.cpp
    src/winch_length_fit.cpp
  DEPS
    lcdr::config
    lcdr::contract
    lcdr::lcmio
    lcdr::lcmtypes
    lcdr::model
    Eigen3::Eigen
  PRIVATE_DEPS
    Ceres::ceres)

lcdr_add_test(estimation
  SOURCES
    test/compliance_test.cpp
    test/estimator_node_test.cpp
    test/estimator_test.cpp
    test/position_filter_test.cpp
  DEPS
    lcdr::control
    lcdr::estimation
    lcdr::physics
    lcdr::test_workspace
    lcdr::trajectory)

# Message-level test of the lcdr-estimator process (LCM slots 10..19, tests/CMakeLists.txt).
lcdr_add_test(estimator_process
  SOURCES
    test/estimator_process_test.cpp
  DEPS
    lcdr::config
    lcdr::lcmio
    lcdr::model
    lcdr::tension
    lcdr::test_support)
add_dependencies(lcdr-test-estimator_process lcdr-estimator)
