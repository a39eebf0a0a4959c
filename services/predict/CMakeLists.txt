add_library(meridian_predict_core STATIC predict_core.cpp)
target_include_directories(meridian_predict_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_predict_core PUBLIC meridian_astro)
meridian_warnings(meridian_predict_core)

add_executable(meridian-predict main.cpp predict_node.cpp)
target_link_libraries(meridian-predict PRIVATE meridian_predict_core meridian_node)
meridian_warnings(meridian-predict)
