# lcdr::calibration: lcdr-calibrate's logic (the recording, the Ceres problem over every sample,
# identifiability and covariance, the calibrated config as YAML, the report). All of Ceres is
# in src/calibration_solve.cpp, a private dependency.
if(NOT TARGET Ceres::ceres)
  find_package(Ceres REQUIRED)
endif()

lcdr_add_library(calibration
  SOURCES
    src/calibration_solve.cpp
    src/config_writer.cpp
    src/recording.cpp
    src/report.cpp
  DEPS
    lcdr::config
    lcdr::model
    Eigen3::Eigen
  PRIVATE_DEPS
    lcdr::lcmtypes
    lcdr::report
    lcdr::runlog
    Ceres::ceres)
target_compile_definitions(lcdr_calibration PRIVATE LCDR_GNUPLOT="${GNUPLOT_EXECUTABLE}")

lcdr_add_test(calibration
  SOURCES
    test/calibration_test.cpp
  DEPS
    lcdr::calibration
    lcdr::control
    lcdr::physics
    lcdr::planning
    lcdr::scenario
    lcdr::trajectory
  TIMEOUT 600
  # The two full calibrations take ~25 s each: apart, so that they run in parallel.
  CASES
    Calibration.RecoversARobotThatDiffersFromItsConfig
    Calibration.FreedUpperAnchorsReportTheGaugeAsNotIdentified
  OTHERS)
