lcdr_add_executable(replay SOURCES main.cpp DEPS lcdr::replay lcdr::cli CLI11::CLI11)
