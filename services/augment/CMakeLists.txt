add_library(meridian_augment_core STATIC augment_core.cpp estimator.cpp estimator_inputs.cpp)
target_include_directories(meridian_augment_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
meridian_warnings(meridian_augment_core)

add_executable(meridian-augment main.cpp augment_node.cpp)
target_link_libraries(meridian-augment PRIVATE meridian_augment_core meridian_node)
meridian_warnings(meridian-augment)
