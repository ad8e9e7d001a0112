# The control stack's processes; each main() is thin, the logic is in libs/.
add_subdirectory(controller)
add_subdirectory(dds_bridge)
add_subdirectory(estimator)
add_subdirectory(planner)
add_subdirectory(drive_gateway)
