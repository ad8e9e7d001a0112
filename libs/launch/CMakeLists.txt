# Deployment manifests (deploy/*.yaml) and the process supervisor behind lcdr-launch.
lcdr_add_library(launch
  SOURCES
    src/health.cpp
    src/hosts.cpp
    src/manifest.cpp
    src/realtime.cpp
    src/record.cpp
    src/recorder.cpp
    src/spawn.cpp
    src/supervisor.cpp
  DEPS
    lcdr::contract
    lcdr::lcmtypes
  PRIVATE_DEPS
    PkgConfig::LCM
    lcdr::config
    lcdr::lcmio
    Threads::Threads
    yaml-cpp)
find_program(CHRT_EXECUTABLE chrt)   # util-linux: the recorder's real-time priority
if(NOT CHRT_EXECUTABLE)
  set(CHRT_EXECUTABLE "")
endif()
target_compile_definitions(lcdr_launch PRIVATE LCDR_CHRT="${CHRT_EXECUTABLE}")

# Manifest parsing, validation, expansion; the Supervisor in-process with /bin/sh children.
lcdr_add_test(launch
  SOURCES
    test/hosts_test.cpp
    test/manifest_test.cpp
    test/realtime_manifest_test.cpp
    test/supervisor_test.cpp
  DEPS
    lcdr::launch
    lcdr::test_messages
    lcdr::test_support
  TIMEOUT 60)
target_compile_definitions(lcdr-test-launch PRIVATE
  LCDR_DEPLOY_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../deploy")

# Runs build/bin/lcdr-launch (defined in tools/launch) on small manifests of /bin/sh children.
lcdr_add_test(launch_process
  SOURCES
    test/launch_process_test.cpp
  DEPS
    lcdr::test_support
  TIMEOUT 120)
target_compile_definitions(lcdr-test-launch_process PRIVATE
  LCDR_DEPLOY_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../deploy")
add_dependencies(lcdr-test-launch_process lcdr-launch)

# lcdr-launch applies `realtime:` to an lcdr-planner child, which reports it in HEARTBEAT;
# and the fallback without CAP_SYS_NICE (capsh). LCM slots 68, 69.
lcdr_add_test(launch_realtime
  SOURCES
    test/launch_realtime_test.cpp
  DEPS
    lcdr::launch
    lcdr::test_support
    PkgConfig::LCM
  TIMEOUT 120)
add_dependencies(lcdr-test-launch_realtime lcdr-launch lcdr-planner)
