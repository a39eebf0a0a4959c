add_library(meridian_config STATIC text_proto.cpp station.cpp)
target_include_directories(meridian_config PUBLIC ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_config PUBLIC meridian_proto meridian_control)
meridian_warnings(meridian_config)
