add_executable(meridianctl meridianctl.cpp)
target_link_libraries(meridianctl PRIVATE meridian_dds meridian_config meridian_servo_core meridian_diag meridian_astro CLI11::CLI11 nlohmann_json::nlohmann_json)
meridian_warnings(meridianctl)

add_library(meridian_scenario_core STATIC scenario_metrics.cpp)
target_include_directories(meridian_scenario_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_scenario_core PUBLIC meridian_control nlohmann_json::nlohmann_json)
meridian_warnings(meridian_scenario_core)

add_executable(meridian-scenario scenario.cpp)
target_link_libraries(meridian-scenario PRIVATE meridian_scenario_core meridian_dds meridian_config meridian_servo_core meridian_sim_core
                      CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
meridian_warnings(meridian-scenario)
