# One folder and one target (lcdr::<name>) per library.
add_subdirectory(config)
add_subdirectory(model)
add_subdirectory(physics)
add_subdirectory(tension)
add_subdirectory(trajectory)
