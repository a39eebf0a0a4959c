# The scenario's true sky, shared by the sim (what the receiver sees) and the scenario runner (the predict
# error of a run).
add_library(meridian_truth STATIC true_target.cpp)
target_include_directories(meridian_truth PUBLIC ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_truth PUBLIC meridian_config meridian_proto meridian_time meridian_astro meridian_pointing PkgConfig::ERFA)
meridian_warnings(meridian_truth)
