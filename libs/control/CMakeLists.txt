add_library(meridian_control STATIC compensator.cpp shaper.cpp step_metrics.cpp)
target_include_directories(meridian_control PUBLIC ${CMAKE_SOURCE_DIR}/libs)
meridian_warnings(meridian_control)
