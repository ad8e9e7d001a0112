# The drive gateway: CANopen master of the CiA 402 winch drives (DriveGateway) and its LCM
# side (GatewayNode) behind lcdr-drive-gateway.
lcdr_add_library(drive_gateway
  SOURCES
    src/drive_gateway.cpp
    src/gateway_node.cpp
  DEPS
    lcdr::actuator
    lcdr::canopen
    lcdr::cia402
    lcdr::config
    lcdr::lcmio
    lcdr::model)

lcdr_add_test(drive_gateway
  SOURCES test/drive_gateway_test.cpp
  DEPS lcdr::drive_gateway lcdr::simulator lcdr::test_support)
# The same command sequences through both front ends of the actuator contract (the
# simulator's SimulatorNode on memq://, this gateway against emulated drives): identical decisions.
lcdr_add_test(actuator_front_ends
  SOURCES test/front_ends_test.cpp
  DEPS lcdr::drive_gateway lcdr::simulator lcdr::test_support)
