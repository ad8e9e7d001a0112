# lcdr::experiment: lcdr-run's logic (launch a deployment, record it, run a scenario,
# analyse the recording, write the report).
lcdr_add_library(experiment
  SOURCES
    src/inprocess.cpp
    src/runner.cpp
    src/sim_clock.cpp
  DEPS
    lcdr::lcmtypes
    lcdr::scenario
    lcdr::runlog
    lcdr::report
  PRIVATE_DEPS
    lcdr::composition
    lcdr::config
    lcdr::contract
    lcdr::launch
    lcdr::lcmio)
target_compile_definitions(lcdr_experiment PRIVATE
  LCDR_DEFAULT_CONFIG="${LCDR_DEFAULT_CONFIG}"
  LCDR_LCM_LOGGER="${LCM_LOGGER_EXECUTABLE}")

lcdr_add_test(experiment SOURCES test/sim_clock_test.cpp DEPS lcdr::experiment)
