add_subdirectory(bench)
add_subdirectory(launch)
add_subdirectory(model)
add_subdirectory(run)
