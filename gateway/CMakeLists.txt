add_library(meridian_gateway_core STATIC gateway_core.cpp)
target_include_directories(meridian_gateway_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_gateway_core PUBLIC meridian_proto meridian_idl meridian_config)
meridian_warnings(meridian_gateway_core)

add_executable(meridian-gateway main.cpp)
target_link_libraries(meridian-gateway PRIVATE meridian_gateway_core meridian_hwlink meridian_dds CLI11::CLI11 spdlog::spdlog)
meridian_warnings(meridian-gateway)
