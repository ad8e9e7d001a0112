lcdr_add_executable(report SOURCES main.cpp DEPS lcdr::report lcdr::cli CLI11::CLI11)
