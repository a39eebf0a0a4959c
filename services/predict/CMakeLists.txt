add_library(meridian_predict_core STATIC predict_core.cpp)
target_include_directories(meridian_predict_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_predict_core PUBLIC meridian_astro)
meridian_warnings(meridian_predict_core)

# The request's mapping to and from the wire, shared with meridianctl and the scenario runner.
add_library(meridian_predict_wire STATIC predict_wire.cpp)
target_link_libraries(meridian_predict_wire PUBLIC meridian_predict_core meridian_idl)
meridian_warnings(meridian_predict_wire)

add_executable(meridian-predict main.cpp predict_node.cpp)
target_link_libraries(meridian-predict PRIVATE meridian_predict_wire meridian_node)
meridian_warnings(meridian-predict)
