lcdr_add_executable(drive-gateway SOURCES main.cpp DEPS lcdr::cli lcdr::drive_gateway)
