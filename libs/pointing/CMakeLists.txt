add_library(meridian_pointing STATIC spiral_scan.cpp position_program.cpp mount.cpp pass_plan.cpp)
target_include_directories(meridian_pointing PUBLIC ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_pointing PUBLIC meridian_time meridian_control)
meridian_warnings(meridian_pointing)
