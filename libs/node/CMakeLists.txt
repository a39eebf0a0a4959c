add_library(meridian_node STATIC stop.cpp waiter.cpp loop_clock.cpp realtime.cpp node.cpp freeze_watch.cpp)
target_include_directories(meridian_node PUBLIC ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_node PUBLIC meridian_dds meridian_config meridian_security meridian_time CLI11::CLI11 spdlog::spdlog Threads::Threads)
meridian_warnings(meridian_node)
