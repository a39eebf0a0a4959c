add_library(meridian_autotrack_core STATIC autotrack_core.cpp)
target_include_directories(meridian_autotrack_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_autotrack_core PUBLIC meridian_config meridian_time)
meridian_warnings(meridian_autotrack_core)

add_executable(meridian-autotrack main.cpp)
target_link_libraries(meridian-autotrack PRIVATE meridian_autotrack_core meridian_pointing meridian_dds CLI11::CLI11 spdlog::spdlog)
meridian_warnings(meridian-autotrack)
