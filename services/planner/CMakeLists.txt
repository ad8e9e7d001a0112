# lcdr-planner: the mission planner process; the logic is in libs/planning.
lcdr_add_executable(planner SOURCES main.cpp DEPS lcdr::cli lcdr::planning lcdr::lcmio)
