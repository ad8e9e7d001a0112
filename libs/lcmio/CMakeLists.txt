lcdr_add_library(lcmio
  SOURCES
    src/node.cpp
    src/realtime.cpp
  DEPS
    lcdr::lcmtypes)

lcdr_add_test(lcmio SOURCES test/node_loop_test.cpp test/node_test.cpp test/realtime_test.cpp DEPS lcdr::lcmio)
