add_library(meridian_dds STATIC participant.cpp service.cpp)
target_include_directories(meridian_dds PUBLIC ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_dds PUBLIC meridian_idl meridian_time fastrtps fastcdr)
meridian_warnings(meridian_dds)
