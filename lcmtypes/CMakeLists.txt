# LCM message types of the LCDR (package lcdr), see docs/architecture.md "The LCM contract".
#
# Generated at build time by lcm-gen:
#   C++  ${CMAKE_BINARY_DIR}/generated/lcmtypes/cpp/lcdr/<type>.hpp, through the INTERFACE target
#        lcdr::lcmtypes (which also provides "lcdr/channels.h" from include/);
#   Java ${CMAKE_BINARY_DIR}/share/java/lcdr_lcmtypes.jar (for lcm-spy and lcm-logplayer-gui),
#        when a JDK and lcm.jar are found; its path is LCDR_LCMTYPES_JAR in the parent scope
#        and the JAR_FILE property of the target lcdr_lcmtypes_java.

# One struct per file, named like the file (lcm-gen names its outputs after the struct).
set(LCDR_LCM_TYPES
  cable_cmd_t
  cable_state_t
  control_mode_t
  controller_status_t
  heartbeat_t
  mission_request_t
  planner_status_t
  pose_estimate_t
  run_marker_t
  sim_disturbance_t
  sim_truth_t
  trajectory_segment_t
  trajectory_t
)

set(LCDR_LCMTYPES_CPP_DIR ${CMAKE_BINARY_DIR}/generated/lcmtypes/cpp)

# C++: one command per type, so editing one .lcm file regenerates (and recompiles the users of)
# that header only. --cpp-std=c++11 makes the int8 constants "static constexpr", hence inline in
# C++17 (no undefined reference when a constant is bound to a const&, as gtest's EXPECT_EQ does).
set(_lcm_files "")
set(_cpp_headers "")
foreach(_type IN LISTS LCDR_LCM_TYPES)
  set(_lcm ${CMAKE_CURRENT_SOURCE_DIR}/${_type}.lcm)
  set(_hpp ${LCDR_LCMTYPES_CPP_DIR}/lcdr/${_type}.hpp)
  add_custom_command(
    OUTPUT ${_hpp}
    COMMAND ${LCM_GEN_EXECUTABLE} --cpp --cpp-std=c++11 --cpp-hpath ${LCDR_LCMTYPES_CPP_DIR} ${_lcm}
    DEPENDS ${_lcm}
    COMMENT "lcm-gen --cpp ${_type}.lcm"
    VERBATIM)
  list(APPEND _lcm_files ${_lcm})
  list(APPEND _cpp_headers ${_hpp})
endforeach()
add_custom_target(lcdr_lcmtypes_cpp ALL DEPENDS ${_cpp_headers})

add_library(lcdr_lcmtypes INTERFACE)
add_library(lcdr::lcmtypes ALIAS lcdr_lcmtypes)
target_include_directories(lcdr_lcmtypes INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
# SYSTEM: the generated code trips -Wpedantic (void* vs function pointer in _computeHash), which
# would otherwise be reported in every file that includes a type with a nested type.
target_include_directories(lcdr_lcmtypes SYSTEM INTERFACE ${LCDR_LCMTYPES_CPP_DIR})
target_link_libraries(lcdr_lcmtypes INTERFACE PkgConfig::LCM)
target_compile_features(lcdr_lcmtypes INTERFACE cxx_std_17)
# Anything linking lcdr::lcmtypes builds after the headers are generated.
add_dependencies(lcdr_lcmtypes lcdr_lcmtypes_cpp)

# Java: classes in package lcdr, with the fingerprints lcm-spy matches messages against. The
# sources and classes are rebuilt from scratch so that a removed type leaves no stale class.
if(Java_FOUND AND Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND LCM_JAR)
  set(_java_dir ${CMAKE_BINARY_DIR}/generated/lcmtypes/java)
  set(_jar ${CMAKE_BINARY_DIR}/share/java/lcdr_lcmtypes.jar)
  set(_java_sources "")
  foreach(_type IN LISTS LCDR_LCM_TYPES)
    list(APPEND _java_sources ${_java_dir}/src/lcdr/${_type}.java)
  endforeach()
  # Class files for Java 11, so the jar runs on any JRE >= 11 (bookworm ships 17).
  if(Java_VERSION VERSION_GREATER_EQUAL 11)
    set(_javac_target --release 11)
  else()
    set(_javac_target "")
  endif()
  add_custom_command(
    OUTPUT ${_jar}
    BYPRODUCTS ${_java_sources}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${_java_dir}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_java_dir}/src ${_java_dir}/classes
            ${CMAKE_BINARY_DIR}/share/java
    COMMAND ${LCM_GEN_EXECUTABLE} --java --jpath ${_java_dir}/src ${_lcm_files}
    COMMAND ${Java_JAVAC_EXECUTABLE} ${_javac_target} -encoding UTF-8 -nowarn
            -cp ${LCM_JAR} -d ${_java_dir}/classes ${_java_sources}
    COMMAND ${Java_JAR_EXECUTABLE} cf ${_jar} -C ${_java_dir}/classes lcdr
    DEPENDS ${_lcm_files}
    COMMENT "lcm-gen --java, javac, jar: share/java/lcdr_lcmtypes.jar"
    VERBATIM)
  add_custom_target(lcdr_lcmtypes_java ALL DEPENDS ${_jar})
  set_target_properties(lcdr_lcmtypes_java PROPERTIES JAR_FILE ${_jar})
  set(LCDR_LCMTYPES_JAR ${_jar} PARENT_SCOPE)
else()
  message(STATUS "lcmtypes: no JDK or no lcm.jar, lcdr_lcmtypes.jar (for lcm-spy) is not built")
  set(LCDR_LCMTYPES_JAR "" PARENT_SCOPE)
endif()

lcdr_add_test(lcmtypes
  SOURCES test/lcmtypes_test.cpp
  DEPS lcdr::lcmtypes)
