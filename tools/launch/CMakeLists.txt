# lcdr-launch: starts and supervises a deployment manifest (deploy/*.yaml). The logic is
# libs/launch (lcdr::launch); its process tests run build/bin/lcdr-launch.
lcdr_add_executable(launch
  SOURCES
    main.cpp
  DEPS
    lcdr::launch
    CLI11::CLI11)
target_compile_definitions(lcdr-launch PRIVATE LCDR_LCM_LOGGER="${LCM_LOGGER_EXECUTABLE}")
