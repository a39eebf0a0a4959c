# catalogue.cpp is compiled into meridian_idl (the installed types carry the catalogue).
add_library(meridian_dds STATIC participant.cpp raw.cpp)
target_include_directories(meridian_dds PUBLIC ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_dds PUBLIC meridian_idl meridian_time fastrtps fastcdr PRIVATE spdlog::spdlog)
meridian_warnings(meridian_dds)
