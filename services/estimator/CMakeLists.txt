# lcdr-estimator: the pose estimator process; the logic is in libs/estimation.
lcdr_add_executable(estimator SOURCES main.cpp DEPS lcdr::cli lcdr::estimation lcdr::lcmio)
