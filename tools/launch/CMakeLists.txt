# lcdr-launch: starts and supervises a deployment manifest (deploy/*.yaml). The logic is
# libs/launch (lcdr::launch); its process tests run build/bin/lcdr-launch.
lcdr_add_executable(launch
  SOURCES
    main.cpp
  DEPS
    lcdr::launch
    lcdr::lcmio
    CLI11::CLI11)

# lcdr-record: the recorder behind lcdr-launch --record and lcdr-run (libs/launch/record.h).
lcdr_add_executable(record
  SOURCES
    record_main.cpp
  DEPS
    lcdr::launch
    CLI11::CLI11)
add_dependencies(lcdr-launch lcdr-record)
