add_subdirectory(servo)
