add_library(meridian_time STATIC tai.cpp clock.cpp)
target_include_directories(meridian_time PUBLIC ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_time PUBLIC PkgConfig::ERFA Threads::Threads)
meridian_warnings(meridian_time)
