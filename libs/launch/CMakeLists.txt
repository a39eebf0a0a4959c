add_library(meridian_launch STATIC launcher.cpp lease.cpp)
target_include_directories(meridian_launch PUBLIC ${CMAKE_SOURCE_DIR}/libs)
meridian_warnings(meridian_launch)
