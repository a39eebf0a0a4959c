add_library(meridian_pointing_core STATIC pointing_core.cpp)
target_include_directories(meridian_pointing_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_pointing_core PUBLIC meridian_pointing meridian_config PkgConfig::ERFA)
meridian_warnings(meridian_pointing_core)

add_executable(meridian-pointing main.cpp pointing_node.cpp)
target_link_libraries(meridian-pointing PRIVATE meridian_pointing_core meridian_node)
meridian_warnings(meridian-pointing)
