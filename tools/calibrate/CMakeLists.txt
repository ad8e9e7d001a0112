lcdr_add_executable(calibrate SOURCES main.cpp DEPS lcdr::calibration lcdr::cli CLI11::CLI11)
