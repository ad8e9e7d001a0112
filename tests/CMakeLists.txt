# Cross-library, process-level and end-to-end tests. Unit tests live beside each library.
#
# Each test that uses LCM over UDP takes its own port through
# lcdr::testing::privateLcmUrl(slot); slots in use:
#   1..9   sim process tests (tests/sim_process_test.cpp)

add_library(lcdr_test_support STATIC support/src/process.cpp)
add_library(lcdr::test_support ALIAS lcdr_test_support)
target_include_directories(lcdr_test_support PUBLIC support/include)
target_compile_definitions(lcdr_test_support PRIVATE LCDR_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_compile_options(lcdr_test_support PRIVATE ${LCDR_WARNINGS})

lcdr_add_test(sim_process
  SOURCES sim_process_test.cpp
  DEPS lcdr::test_support lcdr::lcmio lcdr::config lcdr::model lcdr::tension)
add_dependencies(lcdr-test-sim_process lcdr-sim)
