add_library(meridian_mcap STATIC mcap.cpp)
target_include_directories(meridian_mcap PUBLIC ${CMAKE_SOURCE_DIR}/libs)
meridian_warnings(meridian_mcap)
