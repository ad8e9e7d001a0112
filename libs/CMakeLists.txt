# One folder and one target (lcdr::<name>) per library.
add_subdirectory(actuator)
add_subdirectory(config)
add_subdirectory(lcmio)
add_subdirectory(model)
add_subdirectory(physics)
add_subdirectory(tension)
add_subdirectory(trajectory)
