lcdr_add_library(actuator
  SOURCES
    src/actuator_guard.cpp
  DEPS
    lcdr::config
    lcdr::model
    lcdr::lcmtypes)

lcdr_add_test(actuator SOURCES test/actuator_guard_test.cpp DEPS lcdr::actuator)
