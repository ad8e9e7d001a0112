add_subdirectory(bench)
add_subdirectory(model)
add_subdirectory(run)
