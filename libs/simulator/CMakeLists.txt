lcdr_add_library(simulator
  SOURCES
    src/simulator_node.cpp
    src/emulated_drive.cpp
    src/drive_sim_node.cpp
  DEPS
    lcdr::actuator
    lcdr::canopen
    lcdr::cia402
    lcdr::config
    lcdr::lcmio
    lcdr::physics)

lcdr_add_test(emulated_drive
  SOURCES test/emulated_drive_test.cpp
  DEPS lcdr::simulator)
