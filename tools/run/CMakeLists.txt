lcdr_add_executable(run SOURCES main.cpp DEPS lcdr::experiment lcdr::config CLI11::CLI11)
