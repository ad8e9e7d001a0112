lcdr_add_library(simulator
  SOURCES
    src/simulator_node.cpp
  DEPS
    lcdr::actuator
    lcdr::config
    lcdr::lcmio
    lcdr::physics)
