# lcdr-model: the model as a command-line calculator. The logic is the library
# lcdr_model_cli (headers in include/lcdr/model_cli/) so the tests call it directly;
# src/main.cpp only parses the command line.
lcdr_add_library(model_cli
  SOURCES
    src/commands.cpp
    src/json_writer.cpp
    src/workspace_plot.cpp
  DEPS
    lcdr::cli
    lcdr::config
    lcdr::model
    lcdr::tension
    lcdr::trajectory
    Eigen3::Eigen)

lcdr_add_executable(model
  SOURCES
    src/main.cpp
  DEPS
    lcdr::model_cli
    CLI11::CLI11)

lcdr_add_test(model_cli
  SOURCES
    test/model_cli_test.cpp
  DEPS
    lcdr::model_cli
    lcdr::test_workspace)

# Runs build/bin/lcdr-model as a process: exit codes, stdout, stderr, the PNG.
lcdr_add_test(model_cli_process
  SOURCES
    test/model_cli_process_test.cpp)
add_dependencies(lcdr-test-model_cli_process lcdr-model)
