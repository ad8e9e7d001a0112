# lcdr-estimator: the pose estimator process; the logic is in libs/estimation.
lcdr_add_executable(estimator SOURCES main.cpp DEPS lcdr::estimation lcdr::config lcdr::lcmio CLI11::CLI11)
