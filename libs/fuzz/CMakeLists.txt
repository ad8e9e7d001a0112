lcdr_add_library(fuzz
  SOURCES
    src/hostile.cpp
  DEPS
    lcdr::lcmtypes)

lcdr_add_test(fuzz SOURCES test/hostile_test.cpp DEPS lcdr::fuzz lcdr::contract)
