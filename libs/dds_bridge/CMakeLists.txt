# The DDS bridge's logic (validation, decimation, rate limit, LCM <-> DDS mapping: no processes
# needed to test it) and its Fast DDS endpoint, behind services/dds_bridge (lcdr-dds-bridge) and
# tools/dds_supervisor (lcdr-dds-supervisor).
#
# The DDS types come from services/dds_bridge/idl/lcdr_dds.idl, generated here at build time by
# fastddsgen -typeros2 (ROS 2 wire type names) into build/generated/dds; not committed. Fast DDS
# and the generated code are compiled in three translation units: the two generated .cxx files
# (target lcdr_dds_types) and src/dds_endpoint.cpp.
set(_idl ${PROJECT_SOURCE_DIR}/services/dds_bridge/idl/lcdr_dds.idl)
set(_gen ${CMAKE_BINARY_DIR}/generated/dds)
set(_gen_files ${_gen}/lcdr_dds.h ${_gen}/lcdr_dds.cxx ${_gen}/lcdr_ddsPubSubTypes.h ${_gen}/lcdr_ddsPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${_gen_files}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen}
  COMMAND ${FASTDDSGEN_EXECUTABLE} -typeros2 -replace -d ${_gen} ${_idl}
  DEPENDS ${_idl}
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
  COMMENT "fastddsgen -typeros2 lcdr_dds.idl"
  VERBATIM)
add_library(lcdr_dds_types STATIC ${_gen}/lcdr_dds.cxx ${_gen}/lcdr_ddsPubSubTypes.cxx)
target_include_directories(lcdr_dds_types SYSTEM PUBLIC ${_gen})
target_link_libraries(lcdr_dds_types PUBLIC fastrtps fastcdr)
set_target_properties(lcdr_dds_types PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The checks of commands without DDS (logic.h), a library of their own so that tools that only
# need the checks (lcdr-mission mode) do not link Fast DDS.
lcdr_add_library(dds_logic
  SOURCES
    src/logic.cpp
  DEPS
    lcdr::config
    lcdr::planning
    Eigen3::Eigen)

lcdr_add_library(dds_bridge
  SOURCES
    src/bridge_core.cpp
    src/bridge_node.cpp
    src/dds_endpoint.cpp
  DEPS
    lcdr::dds_logic
    lcdr::config
    lcdr::contract
    lcdr::lcmio
    lcdr::lcmtypes
    lcdr::planning
    Eigen3::Eigen
  PRIVATE_DEPS
    lcdr_dds_types)

lcdr_add_test(dds_bridge
  SOURCES
    test/bridge_core_test.cpp
    test/dds_config_test.cpp
    test/logic_test.cpp
  DEPS
    lcdr::dds_bridge
    lcdr::test_messages)
