# lcdr-dds-bridge: LCM <-> DDS for external supervisors. The IDL is in idl/ (generated at build
# time in libs/dds_bridge); the logic is in libs/dds_bridge.
lcdr_add_executable(dds-bridge SOURCES main.cpp DEPS lcdr::cli lcdr::dds_bridge)
