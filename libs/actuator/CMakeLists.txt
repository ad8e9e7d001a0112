lcdr_add_library(actuator
  SOURCES
    src/contract.cpp
    src/counters.cpp
  DEPS
    lcdr::config
    lcdr::lcmio
    lcdr::model
    lcdr::tension
    lcdr::lcmtypes)

lcdr_add_test(actuator SOURCES test/contract_test.cpp DEPS lcdr::actuator)
# lcdr::test_allocations replaces the global operator new of this binary: a test of its own.
lcdr_add_test(actuator_allocation SOURCES test/offer_allocation_test.cpp DEPS lcdr::actuator lcdr::test_allocations)
