lcdr_add_library(cli
  SOURCES
    src/args.cpp
  DEPS
    Eigen3::Eigen)

lcdr_add_test(cli SOURCES test/args_test.cpp DEPS lcdr::cli)
