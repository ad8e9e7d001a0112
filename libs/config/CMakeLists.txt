lcdr_add_library(config
  SOURCES
    src/config.cpp
    src/yaml_text.cpp
  DEPS
    Eigen3::Eigen
  PRIVATE_DEPS
    yaml-cpp)

lcdr_add_test(config SOURCES test/config_test.cpp test/yaml_text_test.cpp DEPS lcdr::config yaml-cpp)
