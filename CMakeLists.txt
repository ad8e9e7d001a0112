cmake_minimum_required(VERSION 3.22)
project(lcdr VERSION 0.1.0 LANGUAGES CXX)

# LCDR cable robot control stack. See README.md for the layout and docs/ for the model and
# the process contract.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Every executable lands in build/bin and is named lcdr-*.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# ccache, where installed (scripts/setup installs it): a rebuild after a branch switch or in a
# second work tree of the same repository is then mostly cache hits. CCACHE_BASEDIR makes the
# cached paths relative to this source tree, so work trees share one cache.
find_program(LCDR_CCACHE ccache)
if(LCDR_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} ${LCDR_CCACHE})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(LcdrDependencies)
include(LcdrHelpers)

enable_testing()

# Absolute path of the default config, compiled into tools and tests so they
# run from any working directory.
set(LCDR_DEFAULT_CONFIG ${CMAKE_CURRENT_SOURCE_DIR}/config/lcdr.yaml)

add_subdirectory(lcmtypes)
add_subdirectory(libs)
add_subdirectory(services)
add_subdirectory(sim)
add_subdirectory(tools)
add_subdirectory(deploy/systemd)   # after the executables: its install rules name them
add_subdirectory(tests)
