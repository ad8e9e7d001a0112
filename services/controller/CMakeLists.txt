lcdr_add_executable(controller SOURCES main.cpp DEPS lcdr::cli lcdr::control)
