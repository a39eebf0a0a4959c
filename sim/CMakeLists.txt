add_library(meridian_sim_core STATIC plant.cpp hardware_sim.cpp receiver.cpp)
target_include_directories(meridian_sim_core PUBLIC ${CMAKE_SOURCE_DIR}/libs ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(meridian_sim_core PUBLIC meridian_config meridian_proto meridian_time meridian_astro meridian_pointing meridian_truth)
meridian_warnings(meridian_sim_core)

add_executable(meridian-sim main.cpp sim_node.cpp)
target_link_libraries(meridian-sim PRIVATE meridian_sim_core meridian_hwlink meridian_node)
meridian_warnings(meridian-sim)
