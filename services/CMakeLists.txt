add_subdirectory(servo)
add_subdirectory(predict)
