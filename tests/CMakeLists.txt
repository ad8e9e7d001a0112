# Cross-library, process-level and end-to-end tests. Unit tests live beside each library.
#
# Each test that uses LCM over UDP takes its own port through
# lcdr::testing::privateLcmUrl(slot) (port 7700 + slot); slots in use:
#   1..9    sim process tests (tests/sim_process_test.cpp)
#   10..19  estimator process tests (libs/estimation/test/)
#   20..29  planner process tests (libs/planning/test/: 20, 21; tools/mission/test/: 25, 26)
#   30..39  controller process tests (libs/control/test/)
#   40..59  end-to-end tests (tests/)
#   50..51  record and replay (tests/record_replay_test.cpp)
#   60..69  launcher tests (libs/launch/test/)
#   70..79  DDS bridge (tests/dds_bridge_test.cpp: 70, 71, 72; DDS domains 170..179)

add_subdirectory(support)

lcdr_add_test(sim_process
  SOURCES sim_process_test.cpp
  DEPS lcdr::test_support lcdr::lcmio lcdr::config lcdr::model lcdr::tension)
add_dependencies(lcdr-test-sim_process lcdr-sim)

# The paper's scenarios through the real processes (lcdr-run -> lcdr-launch -> the chain).
lcdr_add_test(e2e
  SOURCES e2e_scenarios_test.cpp
  DEPS lcdr::test_support PkgConfig::LCM
  LABELS e2e
  TIMEOUT 600
  CASES
    EndToEnd.PaperCircleIdealCables
    EndToEnd.PaperCircleElasticCables
    EndToEnd.PaperDisturbanceSettlesWithinPoint3Seconds
    EndToEnd.ElasticDisturbanceSettlesWithinPoint3Seconds)
add_dependencies(lcdr-test-e2e lcdr-run lcdr-launch lcdr-sim lcdr-estimator lcdr-controller lcdr-planner lcdr-dds-bridge)

# lcdr-launch --record (lcm-logger) and lcm-logplayer replay (slots 50, 51).
lcdr_add_test(record_replay
  SOURCES record_replay_test.cpp
  DEPS lcdr::test_support lcdr::lcmio PkgConfig::LCM
  TIMEOUT 120)
add_dependencies(lcdr-test-record_replay lcdr-launch lcdr-sim)
target_compile_definitions(lcdr-test-record_replay PRIVATE LCDR_LCM_LOGPLAYER="${LCM_LOGPLAYER_EXECUTABLE}")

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
