# lcdr::replay: lcdr-replay's logic (a recorded run through the estimator and controller
# libraries, and the comparison with what was recorded).
lcdr_add_library(replay
  SOURCES
    src/replay.cpp
  DEPS
    lcdr::config
  PRIVATE_DEPS
    lcdr::control
    lcdr::estimation
    lcdr::lcmio
    lcdr::runlog
    lcdr::lcmtypes)
