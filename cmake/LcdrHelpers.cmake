# Small helpers so that each library, tool and test is one line in CMake.

set(LCDR_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)

# lcdr_add_library(<name> SOURCES ... [DEPS ...])
#   Library target lcdr_<name> with alias lcdr::<name>; public headers in
#   libs/<name>/include/lcdr/<name>/.
function(lcdr_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(lcdr_${name} STATIC ${ARG_SOURCES})
  add_library(lcdr::${name} ALIAS lcdr_${name})
  target_include_directories(lcdr_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(lcdr_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_options(lcdr_${name} PRIVATE ${LCDR_WARNINGS})
  set_target_properties(lcdr_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# lcdr_add_executable(<name> SOURCES ... [DEPS ...]): build/bin/lcdr-<name>.
function(lcdr_add_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(lcdr-${name} ${ARG_SOURCES})
  target_link_libraries(lcdr-${name} PRIVATE ${ARG_DEPS})
  target_compile_options(lcdr-${name} PRIVATE ${LCDR_WARNINGS})
  target_compile_definitions(lcdr-${name} PRIVATE
    LCDR_DEFAULT_CONFIG="${LCDR_DEFAULT_CONFIG}")
endfunction()

# lcdr_add_test(<name> SOURCES ... [DEPS ...] [LABELS ...] [TIMEOUT s] [CASES ... [OTHERS]])
#   A GoogleTest binary build/bin/lcdr-test-<name>, registered with ctest as
#   one test named <name> (so ctest -j runs whole binaries in parallel), or, with
#   CASES, as one ctest test <name>.<case> per listed GoogleTest name (e.g. the slow
#   end-to-end runs, so that they too run in parallel). OTHERS adds <name>.others: every
#   case of the binary not listed, so that a case added later is never left out.
function(lcdr_add_test name)
  cmake_parse_arguments(ARG "OTHERS" "TIMEOUT" "SOURCES;DEPS;LABELS;CASES" ${ARGN})
  add_executable(lcdr-test-${name} ${ARG_SOURCES})
  target_link_libraries(lcdr-test-${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_options(lcdr-test-${name} PRIVATE ${LCDR_WARNINGS})
  target_compile_definitions(lcdr-test-${name} PRIVATE
    LCDR_DEFAULT_CONFIG="${LCDR_DEFAULT_CONFIG}"
    LCDR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    LCDR_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set(_tests "")
  if(ARG_CASES)
    foreach(_case IN LISTS ARG_CASES)
      add_test(NAME ${name}.${_case} COMMAND lcdr-test-${name} --gtest_filter=${_case})
      # A case renamed in its source would otherwise match nothing and pass without running.
      set_tests_properties(${name}.${_case} PROPERTIES FAIL_REGULAR_EXPRESSION "\\[==========\\] 0 tests from")
      list(APPEND _tests ${name}.${_case})
    endforeach()
    if(NOT ARG_OTHERS)
      # Without OTHERS only the listed cases run: a case added to a source and not listed would
      # never run, so configuring fails instead.
      foreach(_src IN LISTS ARG_SOURCES)
        file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/${_src} _defs REGEX "^TEST(_F)?\\([A-Za-z0-9_]+, *[A-Za-z0-9_]+\\)")
        foreach(_def IN LISTS _defs)
          string(REGEX REPLACE "^TEST(_F)?\\(([A-Za-z0-9_]+), *([A-Za-z0-9_]+)\\).*" "\\2.\\3" _defined "${_def}")
          if(NOT _defined IN_LIST ARG_CASES)
            message(FATAL_ERROR "lcdr_add_test(${name}): ${_src} defines ${_defined}, which is not in CASES (add it, or OTHERS)")
          endif()
        endforeach()
      endforeach()
    endif()
    if(ARG_OTHERS)
      list(JOIN ARG_CASES ":" _listed)
      add_test(NAME ${name}.others COMMAND lcdr-test-${name} --gtest_filter=-${_listed})
      list(APPEND _tests ${name}.others)
    endif()
  else()
    add_test(NAME ${name} COMMAND lcdr-test-${name})
    set(_tests ${name})
  endif()
  set_tests_properties(${_tests} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  if(ARG_LABELS)
    set_tests_properties(${_tests} PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()
