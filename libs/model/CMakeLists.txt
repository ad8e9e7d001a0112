lcdr_add_library(model
  SOURCES
    src/elastic.cpp
    src/robot_model.cpp
  DEPS
    lcdr::config
    Eigen3::Eigen)

lcdr_add_test(model SOURCES test/robot_model_test.cpp test/surveyed_geometry_test.cpp test/tilt_correction_test.cpp DEPS lcdr::model lcdr::tension lcdr::test_workspace)
