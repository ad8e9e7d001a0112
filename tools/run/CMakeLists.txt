lcdr_add_executable(run SOURCES main.cpp DEPS lcdr::scenario CLI11::CLI11)
