# lcdr::runlog: reading LCM logs with lcm::LogFile, accounting for lost messages, and the
# analysis of a run (metrics) shared by lcdr-run, lcdr-report and lcdr-replay.
lcdr_add_library(runlog
  SOURCES
    src/analysis.cpp
    src/log_reader.cpp
  DEPS
    lcdr::lcmtypes
    lcdr::scenario
    PkgConfig::LCM
    Eigen3::Eigen
  PRIVATE_DEPS
    lcdr::contract
    lcdr::trajectory)

lcdr_add_test(runlog SOURCES test/runlog_test.cpp DEPS lcdr::runlog lcdr::test_messages lcdr::test_support)
