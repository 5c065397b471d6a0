add_subdirectory(config)
add_subdirectory(core)
add_subdirectory(runtime)  # rooms under locks, the tick thread
