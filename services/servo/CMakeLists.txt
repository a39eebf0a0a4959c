add_library(meridian_servo_core STATIC servo_core.cpp)
target_include_directories(meridian_servo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_servo_core PUBLIC meridian_control meridian_config meridian_time)
meridian_warnings(meridian_servo_core)

add_executable(meridian-servo main.cpp servo_node.cpp)
target_link_libraries(meridian-servo PRIVATE meridian_servo_core meridian_node)
meridian_warnings(meridian-servo)
