add_library(meridian_diag STATIC burst_analysis.cpp readiness.cpp)
target_include_directories(meridian_diag PUBLIC ${CMAKE_SOURCE_DIR}/libs)
meridian_warnings(meridian_diag)
