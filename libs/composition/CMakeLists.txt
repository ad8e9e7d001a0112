# lcdr::composition: the simulator, estimator, controller and planner node classes composed in
# one process on memq:// buses, stepped in lockstep without threads or waiting (sweeps, the
# robustness suite, lcdr-run --deploy inprocess).
lcdr_add_library(composition
  SOURCES
    src/composition.cpp
    src/robustness.cpp
  DEPS
    lcdr::config
    lcdr::scenario
  PRIVATE_DEPS
    lcdr::control
    lcdr::estimation
    lcdr::lcmio
    lcdr::planning
    lcdr::simulator
    lcdr::lcmtypes
    yaml-cpp)

lcdr_add_test(composition SOURCES test/composition_test.cpp
  DEPS lcdr::composition lcdr::runlog lcdr::lcmtypes
  CASES Composition.SameScenarioGivesBitIdenticalTruth
        Composition.SimConfigChangesOnlyTheRobot
        Composition.AnEncoderFaultRepeatsBitForBit
        Composition.SurveyedGeometryTracksTheElasticCircleLikeTheNominal
        Composition.ScenarioOptionsGiveTheFaultToTheSimulatorAlone
  TIMEOUT 240)

lcdr_add_test(robustness_cases SOURCES test/robustness_cases_test.cpp
  DEPS lcdr::composition lcdr::test_support yaml-cpp)
