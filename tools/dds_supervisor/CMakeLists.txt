# lcdr-dds-supervisor: a minimal external DDS supervisor (watch, send missions and modes), for
# operators and the DDS bridge tests (tests/dds_bridge_test.cpp).
lcdr_add_executable(dds-supervisor SOURCES main.cpp DEPS lcdr::cli lcdr::dds_bridge)
