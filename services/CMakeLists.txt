add_subdirectory(servo)
add_subdirectory(predict)
add_subdirectory(pointing)
