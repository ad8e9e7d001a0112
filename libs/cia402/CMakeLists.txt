# CiA 402 drive profile: state machine (drive and master side) and unit conversions.
lcdr_add_library(cia402
  SOURCES
    src/cia402.cpp
    src/scaling.cpp
  DEPS
    lcdr::config)

lcdr_add_test(cia402
  SOURCES test/cia402_test.cpp test/scaling_test.cpp
  DEPS lcdr::cia402)
