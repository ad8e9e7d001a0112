lcdr_add_library(contract
  SOURCES
    src/messages.cpp
  DEPS
    lcdr::config
    lcdr::lcmtypes
    lcdr::trajectory)

lcdr_add_test(contract SOURCES test/messages_test.cpp DEPS lcdr::contract lcdr::test_messages)
