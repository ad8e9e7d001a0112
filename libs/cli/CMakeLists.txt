lcdr_add_library(cli
  SOURCES
    src/args.cpp
    src/service.cpp
  DEPS
    lcdr::config
    CLI11::CLI11
    Eigen3::Eigen)

lcdr_add_test(cli SOURCES test/args_test.cpp test/service_test.cpp DEPS lcdr::cli)
