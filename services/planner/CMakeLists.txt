# lcdr-planner: the mission planner process; the logic is in libs/planning.
lcdr_add_executable(planner SOURCES main.cpp DEPS lcdr::planning lcdr::config lcdr::lcmio CLI11::CLI11)
