lcdr_add_executable(controller SOURCES main.cpp DEPS lcdr::control CLI11::CLI11)
