# CANopen (CiA 301) subset: frames, NMT, SDO (expedited) client and server, PDO packing,
# SYNC, heartbeat, EMCY, and frame I/O over SocketCAN or a unix seqpacket test bus.
lcdr_add_library(canopen
  SOURCES
    src/frame.cpp
    src/bus.cpp
    src/sdo.cpp)

lcdr_add_test(canopen
  SOURCES test/frame_test.cpp test/sdo_test.cpp test/bus_test.cpp
  DEPS lcdr::canopen lcdr::test_support)
