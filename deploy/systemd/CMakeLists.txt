# systemd units for a robot computer (see README.md here): the template lcdr@.service (one
# instance per process: lcdr@sim, lcdr@estimator, ...), lcdr.target (the control chain) and
# lcdr-sim.target (the chain + the simulator). Also the project's install rules, so that
# `cmake --install` puts the binaries, the config, the env files and the units in place.
#
# Two generated variants of the units and env file:
#   build/deploy/systemd/installed/   for `cmake --install` (binaries in the install prefix,
#                                     env and config in LCDR_SYSCONF_DIR, default /etc/lcdr)
#   build/deploy/systemd/build-tree/  running build/bin with config/lcdr.yaml, for
#                                     `systemd-analyze verify` in the tests and for trying the
#                                     units on a development machine.
include(GNUInstallDirs)

set(LCDR_SYSCONF_DIR /etc/lcdr CACHE PATH
    "where the installed units read lcdr.env, NAME.env and lcdr.yaml (absolute)")
set(LCDR_SYSTEMD_UNIT_DIR ${CMAKE_INSTALL_PREFIX}/lib/systemd/system CACHE PATH
    "where `cmake --install` puts the systemd units (/usr/local/lib/systemd/system is on systemd's path)")

# lcdr-robot-sim, lcdr-robot-hardware, lcdr-control: one target per host role of a multi-host
# deployment (docs/multihost.md).
set(_units lcdr@.service lcdr.target lcdr-sim.target lcdr-hardware.target
    lcdr-robot-sim.target lcdr-robot-hardware.target lcdr-control.target)
set(_static_units lcdr.target lcdr-sim.target lcdr-hardware.target
    lcdr-robot-sim.target lcdr-robot-hardware.target lcdr-control.target)
set(_env_files lcdr.env sim.env drive-gateway.env)
# The loop's processes: a drop-in each with their real-time settings (SCHED_FIFO, memory lock).
set(_realtime_units sim controller estimator)

function(lcdr_generate_units dir bindir sysconfdir config docdir)
  set(LCDR_UNIT_BINDIR ${bindir})
  set(LCDR_UNIT_SYSCONFDIR ${sysconfdir})
  set(LCDR_UNIT_CONFIG ${config})
  set(LCDR_UNIT_DOCDIR ${docdir})
  configure_file(lcdr@.service.in ${dir}/lcdr@.service @ONLY)
  configure_file(lcdr.env.in ${dir}/lcdr.env @ONLY)
  foreach(_f IN LISTS _static_units ITEMS sim.env drive-gateway.env)
    configure_file(${_f} ${dir}/${_f} COPYONLY)
  endforeach()
  configure_file(lcdr@drive-gateway.service.d/robot.conf ${dir}/lcdr@drive-gateway.service.d/robot.conf COPYONLY)
  foreach(_p IN LISTS _realtime_units)
    configure_file(lcdr@${_p}.service.d/realtime.conf ${dir}/lcdr@${_p}.service.d/realtime.conf COPYONLY)
  endforeach()
endfunction()

set(LCDR_UNITS_INSTALLED_DIR ${CMAKE_CURRENT_BINARY_DIR}/installed)
set(LCDR_UNITS_BUILD_TREE_DIR ${CMAKE_CURRENT_BINARY_DIR}/build-tree)
lcdr_generate_units(${LCDR_UNITS_INSTALLED_DIR}
  ${CMAKE_INSTALL_FULL_BINDIR} ${LCDR_SYSCONF_DIR} ${LCDR_SYSCONF_DIR}/lcdr.yaml
  ${CMAKE_INSTALL_FULL_DOCDIR})
lcdr_generate_units(${LCDR_UNITS_BUILD_TREE_DIR}
  ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${LCDR_UNITS_BUILD_TREE_DIR} ${LCDR_DEFAULT_CONFIG}
  ${CMAKE_CURRENT_SOURCE_DIR})
set(LCDR_UNITS_BUILD_TREE_DIR ${LCDR_UNITS_BUILD_TREE_DIR} PARENT_SCOPE)

# --- install ---
# The processes the units run, and the operator's tools.
set(_programs lcdr-sim lcdr-estimator lcdr-controller lcdr-planner lcdr-drive-gateway lcdr-dds-bridge lcdr-launch lcdr-record lcdr-mission lcdr-run lcdr-report lcdr-replay lcdr-model lcdr-bench-latency)
if(TARGET lcdr-spy)
  list(APPEND _programs lcdr-spy)
  install(FILES ${LCDR_LCMTYPES_JAR} ${CMAKE_BINARY_DIR}/share/java/lcdr_spy_check.jar
          DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
endif()
install(TARGETS ${_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lcdr/deploy
        FILES_MATCHING PATTERN "*.yaml" PATTERN "systemd" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/scenarios DESTINATION ${CMAKE_INSTALL_DATADIR}/lcdr)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
foreach(_u IN LISTS _units)
  install(FILES ${LCDR_UNITS_INSTALLED_DIR}/${_u} DESTINATION ${LCDR_SYSTEMD_UNIT_DIR})
endforeach()
install(FILES ${LCDR_UNITS_INSTALLED_DIR}/lcdr@drive-gateway.service.d/robot.conf
        DESTINATION ${LCDR_SYSTEMD_UNIT_DIR}/lcdr@drive-gateway.service.d)
foreach(_p IN LISTS _realtime_units)
  install(FILES ${LCDR_UNITS_INSTALLED_DIR}/lcdr@${_p}.service.d/realtime.conf
          DESTINATION ${LCDR_SYSTEMD_UNIT_DIR}/lcdr@${_p}.service.d)
endforeach()
# The config and env files are the operator's once installed: an existing one is kept (the new
# one is put beside it as NAME.new).
foreach(_f IN ITEMS lcdr.env sim.env drive-gateway.env lcdr.yaml)
  if(_f STREQUAL "lcdr.yaml")
    set(_src ${LCDR_DEFAULT_CONFIG})
  else()
    set(_src ${LCDR_UNITS_INSTALLED_DIR}/${_f})
  endif()
  install(CODE "
    set(_dst \"\$ENV{DESTDIR}${LCDR_SYSCONF_DIR}/${_f}\")
    if(EXISTS \"\${_dst}\")
      message(STATUS \"Keeping: \${_dst} (the new one: \${_dst}.new)\")
      file(MAKE_DIRECTORY \"\$ENV{DESTDIR}${LCDR_SYSCONF_DIR}\")
      configure_file(\"${_src}\" \"\${_dst}.new\" COPYONLY)
    else()
      file(INSTALL DESTINATION \"${LCDR_SYSCONF_DIR}\" TYPE FILE FILES \"${_src}\")
    endif()")
endforeach()
