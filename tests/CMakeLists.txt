# Cross-library, process-level and end-to-end tests. Unit tests live beside each library.
#
# Each test that uses LCM over UDP takes its own port through
# lcdr::testing::privateLcmUrl(slot) (port 7700 + slot); slots in use:
#   1..9    sim process tests (tests/sim_process_test.cpp)
#   10..19  estimator process tests (libs/estimation/test/)
#   20..29  planner process tests (libs/planning/test/: 20, 21; tools/mission/test/: 25, 26)
#   30..39  controller process tests (libs/control/test/)
#   40..59  end-to-end tests (tests/; e2e_scenarios_test.cpp: 40..45; faults_test.cpp: 46..49, 57, 99)
#   50..51  record and replay (tests/record_replay_test.cpp)
#   52, 56  record, replay, report (tests/operations_test.cpp)
#   53..55  lcdr-launch supervision of a real deployment (tests/supervision_test.cpp)
#   58      the in-process composition against lcdr-run (tests/composition_run_test.cpp)
#   59, 64, 65  self-calibration: record, circle before, circle after (tests/calibration_test.cpp)
#   60..69  launcher tests (libs/launch/test/: 60..63 launch_process, 68, 69 launch_realtime; 64, 65 see above)
#   70..79  DDS bridge (tests/dds_bridge_test.cpp: 70, 71, 72; DDS domains 170..179)
#   80..89  hardware-in-the-loop tests (tests/hil_test.cpp: 80, 81 circle HIL vs sim, 82 drive fault, 83 watchdog, 84 argument errors)
#   90..94  lcdr-spy (tests/spy_test.cpp: 90, 91, 92), systemd units (tests/systemd_units_test.cpp: 93)
#   95      lcdr-bench-latency smoke test (tools/bench/CMakeLists.txt)
#   96..98  lcdr-viewer (tests/viewer_test.cpp: 96 circle in chromium, 97 log playback, 98 operator control)
#   99      faults_test.cpp (the estimator stopped for 50 ms)
#   100     lcdr-bench-latency --hops 3 smoke test (tools/bench/CMakeLists.txt)
#   120..122, 125, 126  a faulty encoder end to end (tests/encoder_faults_test.cpp; 125 real time, 126 HIL)
#   123, 124  sim.encoder_fault in lcdr-sim, lockstep and real time (tests/sim_process_test.cpp)
#   127     a Node's UDP receive buffer (libs/lcmio/test/node_test.cpp)
# lcdr-run without --dds-domain gives its deployment's bridge DDS domain 100 + slot mod 60
# (experiment::ddsDomainFor): two lcdr-run tests whose slots are equal mod 60 share a domain.
# The robustness suite (tests/robustness_test.cpp) runs in process on memq://: no slot.

add_subdirectory(support)

lcdr_add_test(sim_process
  SOURCES sim_process_test.cpp
  DEPS lcdr::test_support lcdr::lcmio lcdr::config lcdr::model lcdr::tension)
add_dependencies(lcdr-test-sim_process lcdr-sim)

# The paper's scenarios through the real processes (lcdr-run -> lcdr-launch -> the chain).
lcdr_add_test(e2e
  SOURCES e2e_scenarios_test.cpp
  DEPS lcdr::test_support lcdr::lcmtypes PkgConfig::LCM
  LABELS e2e
  TIMEOUT 600
  CASES
    EndToEnd.PaperCircleIdealCables
    EndToEnd.PaperCircleElasticCables
    EndToEnd.PaperDisturbanceSettlesWithinPoint3Seconds
    EndToEnd.ElasticDisturbanceSettlesWithinPoint3Seconds
    EndToEnd.HoldMidCircleIsReportedAsNotCompleted
    EndToEnd.HostileSimTruthDoesNotBecomeTheRunnersClock)
add_dependencies(lcdr-test-e2e lcdr-run lcdr-report lcdr-launch lcdr-sim lcdr-estimator lcdr-controller lcdr-planner lcdr-dds-bridge)

# lcdr-launch --record (lcm-logger) and lcm-logplayer replay (slots 50, 51).
lcdr_add_test(record_replay
  SOURCES record_replay_test.cpp
  DEPS lcdr::test_support lcdr::lcmio PkgConfig::LCM
  TIMEOUT 120)
add_dependencies(lcdr-test-record_replay lcdr-launch lcdr-sim)
target_compile_definitions(lcdr-test-record_replay PRIVATE LCDR_LCM_LOGPLAYER="${LCM_LOGPLAYER_EXECUTABLE}")

# Self-calibration end to end: a robot that differs from its config, the calibration mission,
# lcdr-calibrate, the elastic circle before and after (slots 59, 64, 65).
lcdr_add_test(calibration_e2e
  SOURCES calibration_test.cpp
  DEPS lcdr::test_support lcdr::calibration lcdr::config
  LABELS e2e
  TIMEOUT 2400)
add_dependencies(lcdr-test-calibration_e2e lcdr-run lcdr-calibrate lcdr-report lcdr-launch lcdr-sim lcdr-estimator
                 lcdr-controller lcdr-planner lcdr-dds-bridge)

# lcdr-run records, lcdr-replay replays through the libraries, lcdr-report reports (slot 52).
lcdr_add_test(operations
  SOURCES operations_test.cpp
  DEPS lcdr::test_messages lcdr::test_support lcdr::lcmtypes PkgConfig::LCM
  LABELS e2e
  TIMEOUT 300)
add_dependencies(lcdr-test-operations lcdr-run lcdr-replay lcdr-report lcdr-launch lcdr-sim lcdr-estimator
                 lcdr-controller lcdr-planner lcdr-spy)
# lcdr-launch: restart policies, heartbeat watching and --status on the real chain (slots 53..55).
lcdr_add_test(supervision
  SOURCES supervision_test.cpp
  DEPS lcdr::test_support lcdr::lcmio
  TIMEOUT 180)
add_dependencies(lcdr-test-supervision lcdr-launch lcdr-sim lcdr-estimator lcdr-controller lcdr-planner)

# lcdr-spy: arguments, --check, and lcm-spy's window under Xvfb against deploy/sim.yaml
# (slots 90..92). Xvfb, xwd and convert are optional (the window part is skipped without Xvfb).
if(TARGET lcdr-spy)
  find_program(LCDR_XVFB_EXECUTABLE Xvfb)
  find_program(LCDR_XWD_EXECUTABLE xwd)
  find_program(LCDR_CONVERT_EXECUTABLE convert)
  foreach(_v LCDR_XVFB_EXECUTABLE LCDR_XWD_EXECUTABLE LCDR_CONVERT_EXECUTABLE)
    if(NOT ${_v})
      set(${_v} "")
    endif()
  endforeach()
  lcdr_add_test(spy
    SOURCES spy_test.cpp
    DEPS lcdr::test_support lcdr::lcmtypes PkgConfig::LCM
    TIMEOUT 180)
  # A realtime deployment (1 kHz) and two JVMs decoding it load both cores: run it alone, so
  # that the end-to-end runs beside it are not slowed (PaperCircleIdealCables saw 4849 < 4900
  # steps when they overlapped).
  set_tests_properties(spy PROPERTIES RUN_SERIAL TRUE)
  add_dependencies(lcdr-test-spy lcdr-spy lcdr-launch lcdr-sim lcdr-estimator lcdr-controller lcdr-planner)
  file(GLOB _lcm_files ${PROJECT_SOURCE_DIR}/lcmtypes/*.lcm)
  list(LENGTH _lcm_files _lcm_type_count)
  target_compile_definitions(lcdr-test-spy PRIVATE
    LCDR_LCM_TYPE_COUNT=${_lcm_type_count}
    LCDR_XVFB="${LCDR_XVFB_EXECUTABLE}" LCDR_XWD="${LCDR_XWD_EXECUTABLE}" LCDR_CONVERT="${LCDR_CONVERT_EXECUTABLE}")
endif()

include(GNUInstallDirs)   # CMAKE_INSTALL_FULL_BINDIR, as deploy/systemd uses it

# deploy/systemd: systemd-analyze verify on the build-tree units, their ExecStart lines run
# (slot 93), and cmake --install into a DESTDIR.
find_program(LCDR_SYSTEMD_ANALYZE_EXECUTABLE systemd-analyze)
if(NOT LCDR_SYSTEMD_ANALYZE_EXECUTABLE)
  set(LCDR_SYSTEMD_ANALYZE_EXECUTABLE "")
endif()
lcdr_add_test(systemd_units
  SOURCES systemd_units_test.cpp
  DEPS lcdr::test_support lcdr::lcmio
  TIMEOUT 180)
add_dependencies(lcdr-test-systemd_units lcdr-sim lcdr-estimator lcdr-controller lcdr-planner
  lcdr-launch lcdr-mission lcdr-run lcdr-report lcdr-replay lcdr-model lcdr-drive-gateway lcdr-dds-bridge)
if(TARGET lcdr-spy)
  add_dependencies(lcdr-test-systemd_units lcdr-spy)
endif()
target_compile_definitions(lcdr-test-systemd_units PRIVATE
  LCDR_SYSTEMD_ANALYZE="${LCDR_SYSTEMD_ANALYZE_EXECUTABLE}"
  LCDR_CMAKE_COMMAND="${CMAKE_COMMAND}"
  LCDR_INSTALL_BINDIR="${CMAKE_INSTALL_FULL_BINDIR}"
  LCDR_SYSCONF_DIR="${LCDR_SYSCONF_DIR}"
  LCDR_SYSTEMD_UNIT_DIR="${LCDR_SYSTEMD_UNIT_DIR}")

# Hardware in the loop: lcdr-drive-gateway against lcdr-sim --drives canopen on a unix test
# bus (slots 80..83).
lcdr_add_test(hil
  SOURCES hil_test.cpp
  DEPS lcdr::test_support lcdr::lcmio
  LABELS e2e
  TIMEOUT 300
  CASES
    Hil.PaperCircleElasticOnTheHilChainAndLatencyAgainstThePlainSimulator
    Hil.DriveFaultMidRunQuickStopsAllDrivesReportedNoFurtherTorque
    Hil.GatewayWatchdogHoldsThenStopsTautWhenTheControllerDiesAndARestartResumes
    Hil.BadArgumentsAreUsageErrors
    Hil.ManifestsResolveWithTheRunnersVariables)
# The HIL chain runs under SCHED_FIFO where allowed (its wall-clock safety trips when a
# process is starved): alone, so that it neither starves nor is starved by other tests.
set_tests_properties(
  hil.Hil.PaperCircleElasticOnTheHilChainAndLatencyAgainstThePlainSimulator
  hil.Hil.DriveFaultMidRunQuickStopsAllDrivesReportedNoFurtherTorque
  hil.Hil.GatewayWatchdogHoldsThenStopsTautWhenTheControllerDiesAndARestartResumes
  PROPERTIES RUN_SERIAL TRUE)
add_dependencies(lcdr-test-hil lcdr-run lcdr-launch lcdr-sim lcdr-drive-gateway lcdr-estimator lcdr-controller lcdr-planner)

# lcdr-dds-bridge with lcdr-dds-supervisor as the external supervisor (LCM slots 70..72, DDS
# domains 170..172, loopback only); one ctest test per case so that they run in parallel.
lcdr_add_test(dds_bridge_process
  SOURCES dds_bridge_test.cpp
  DEPS lcdr::test_support lcdr::lcmio
  TIMEOUT 180
  CASES
    DdsBridge.EndToEnd
    DdsBridge.LcmRestart
    DdsBridge.Security)
add_dependencies(lcdr-test-dds_bridge_process lcdr-launch lcdr-sim lcdr-estimator lcdr-controller lcdr-planner
  lcdr-dds-bridge lcdr-dds-supervisor)

# Three hosts as network namespaces on a bridge (root only; skipped otherwise): the elastic
# circle across hosts against one host, 2 % loss, --status, the start-up checks, a stopped
# estimator (LCM slot 94 for the one-host reference, DDS domains 194..195). Timing-sensitive
# (real time on two cores): alone.
lcdr_add_test(multihost
  SOURCES multihost_test.cpp
  DEPS lcdr::test_support lcdr::runlog
  TIMEOUT 240
  CASES
    MultiHost.CircleAcrossHostsStatusChecksTcpqAndAStoppedEstimator
    MultiHost.TwoPercentLossBetweenRobotAndControl
    DdsSupervisor.ExitCodesInHelpDdsOnlyConfigAndNoBridgeMatched)
target_compile_definitions(lcdr-test-multihost PRIVATE
  LCDR_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  LCDR_LCM_LOGGER="${LCM_LOGGER_EXECUTABLE}"
  LCDR_JAVA="${Java_JAVA_EXECUTABLE}"
  LCDR_LCM_JAR="$<$<BOOL:${LCM_JAR}>:${LCM_JAR}>")
set_tests_properties(
  multihost.MultiHost.CircleAcrossHostsStatusChecksTcpqAndAStoppedEstimator
  multihost.MultiHost.TwoPercentLossBetweenRobotAndControl
  PROPERTIES RUN_SERIAL TRUE)
add_dependencies(lcdr-test-multihost lcdr-launch lcdr-sim lcdr-estimator lcdr-controller lcdr-planner
  lcdr-dds-bridge lcdr-dds-supervisor)
# lcdr-viewer end to end: deploy/sim.yaml with the page in headless chromium (puppeteer-core),
# bad input, log playback, operator control (slots 96..98, DDS domain 197).
lcdr_add_test(viewer_process
  SOURCES viewer_test.cpp
  DEPS lcdr::test_support lcdr::lcmtypes PkgConfig::LCM nlohmann_json::nlohmann_json Eigen3::Eigen
  TIMEOUT 420
  CASES
    Viewer.CircleInHeadlessChromiumAgainstSimYaml
    Viewer.LogPlaybackPauseAndSeek
    Viewer.OperatorHoldOnlyWhenEnabled
    Viewer.BadArgumentsAreUsageErrors)
target_include_directories(lcdr-test-viewer_process PRIVATE ${PROJECT_SOURCE_DIR}/libs/viewer/test)
find_program(LCDR_NODE_EXECUTABLE node)
find_program(LCDR_CHROMIUM_EXECUTABLE chromium)
foreach(_v LCDR_NODE_EXECUTABLE LCDR_CHROMIUM_EXECUTABLE)
  if(NOT ${_v})
    set(${_v} "")
  endif()
endforeach()
target_compile_definitions(lcdr-test-viewer_process PRIVATE
  LCDR_NODE="${LCDR_NODE_EXECUTABLE}" LCDR_CHROMIUM="${LCDR_CHROMIUM_EXECUTABLE}")
add_dependencies(lcdr-test-viewer_process lcdr-viewer lcdr-launch lcdr-sim lcdr-estimator lcdr-controller lcdr-planner
  lcdr-mission lcdr-dds-bridge)
# A realtime deployment and a browser with a software renderer load both cores: alone.
set_tests_properties(viewer_process.Viewer.CircleInHeadlessChromiumAgainstSimYaml PROPERTIES RUN_SERIAL TRUE)

# Faults and hostile input end to end (slots 46..49, 57, 99): a flood of hostile datagrams during
# the circle (lockstep), the estimator stopped or killed, the controller killed (real time: alone).
lcdr_add_test(faults
  SOURCES faults_test.cpp
  DEPS lcdr::test_support lcdr::lcmtypes lcdr::contract lcdr::config PkgConfig::LCM Eigen3::Eigen
  TIMEOUT 600
  CASES
    Faults.AFloodOfHostileDatagramsChangesNothing
    Faults.EstimatorStoppedFor50msMidCircleIsRiddenThrough
    Faults.EstimatorStoppedFor200msMidCircleIsRiddenThrough
    Faults.EstimatorKilledAndRestartedMidCircleIsRiddenThrough
    Faults.ControllerKilledMidCircleTheRobotStopsTautAndRunsOn)
set_tests_properties(
  faults.Faults.EstimatorStoppedFor50msMidCircleIsRiddenThrough
  faults.Faults.EstimatorStoppedFor200msMidCircleIsRiddenThrough
  faults.Faults.EstimatorKilledAndRestartedMidCircleIsRiddenThrough
  faults.Faults.ControllerKilledMidCircleTheRobotStopsTautAndRunsOn
  PROPERTIES RUN_SERIAL TRUE)
add_dependencies(lcdr-test-faults lcdr-run lcdr-fuzz lcdr-launch lcdr-record lcdr-sim lcdr-estimator lcdr-controller
  lcdr-planner lcdr-dds-bridge lcdr-viewer)

# A faulty encoder end to end (slots 120..122, 125, 126): stuck upper, stuck lower, flagged jump,
# each mid-circle in lockstep (no real-time pacing: they may run beside other tests), and the jump
# in real time and on the HIL chain (alone).
lcdr_add_test(encoder_faults
  SOURCES encoder_faults_test.cpp
  DEPS lcdr::test_support lcdr::lcmtypes lcdr::config PkgConfig::LCM Eigen3::Eigen
  LABELS e2e
  TIMEOUT 600
  CASES
    EncoderFaults.StuckUpperEncoderMidCircleDegradesAndTheCircleCompletes
    EncoderFaults.StuckLowerEncoderMidCircleDegradesAndTheCircleCompletes
    EncoderFaults.FlaggedJumpMidCircleIsExcludedAtOnceAndTheCircleCompletes
    EncoderFaults.FlaggedJumpMidCircleInRealTime
    EncoderFaults.UnflaggedJumpOnTheHilChainIsExcludedAndTheCircleCompletes)
set_tests_properties(
  encoder_faults.EncoderFaults.FlaggedJumpMidCircleInRealTime
  encoder_faults.EncoderFaults.UnflaggedJumpOnTheHilChainIsExcludedAndTheCircleCompletes
  PROPERTIES RUN_SERIAL TRUE)
add_dependencies(lcdr-test-encoder_faults lcdr-run lcdr-launch lcdr-record lcdr-sim lcdr-estimator lcdr-controller
  lcdr-planner lcdr-dds-bridge lcdr-viewer lcdr-drive-gateway)

# The in-process composition against the multi-process lockstep run (slot 58).
lcdr_add_test(composition_run
  SOURCES composition_run_test.cpp
  DEPS lcdr::test_support lcdr::composition lcdr::planning lcdr::lcmtypes PkgConfig::LCM
  LABELS e2e
  TIMEOUT 400)
add_dependencies(lcdr-test-composition_run lcdr-run lcdr-report lcdr-launch lcdr-sim lcdr-estimator lcdr-controller lcdr-planner lcdr-dds-bridge)

# The robustness suite through lcdr-sweep --suite, and Monte Carlo robots through
# --monte-carlo (in process: no LCM port).
lcdr_add_test(robustness
  SOURCES robustness_test.cpp
  DEPS lcdr::test_support
  LABELS e2e
  TIMEOUT 600
  CASES
    Robustness.SuiteRunsAndEveryCaseMeetsEveryTarget
    Robustness.MonteCarloRobotsMeetEveryTarget
  OTHERS)
add_dependencies(lcdr-test-robustness lcdr-sweep)
