add_library(meridian_hwlink STATIC link.cpp)
target_include_directories(meridian_hwlink PUBLIC ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_hwlink PUBLIC meridian_proto)
meridian_warnings(meridian_hwlink)
