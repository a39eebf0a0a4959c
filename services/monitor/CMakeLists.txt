find_package(SQLite3 REQUIRED)
add_library(meridian_monitor_core STATIC alarm_catalogue.cpp alarm_book.cpp alarm_store.cpp rules.cpp readiness.cpp clock_offsets.cpp)
target_include_directories(meridian_monitor_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_monitor_core PUBLIC meridian_config meridian_time meridian_diag meridian_pointing SQLite::SQLite3
                      nlohmann_json::nlohmann_json PRIVATE spdlog::spdlog)
meridian_warnings(meridian_monitor_core)

add_executable(meridian-monitor main.cpp monitor_node.cpp)
target_link_libraries(meridian-monitor PRIVATE meridian_monitor_core meridian_node meridian_idl_json)
meridian_warnings(meridian-monitor)
