lcdr_add_executable(fuzz SOURCES main.cpp DEPS lcdr::fuzz lcdr::lcmio lcdr::cli CLI11::CLI11)
