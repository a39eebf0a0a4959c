add_library(meridian_astro STATIC star_trajectory.cpp env_predict.cpp elements.cpp sgp4.cpp topocentric.cpp sky.cpp circular_orbit.cpp)
target_include_directories(meridian_astro PUBLIC ${CMAKE_SOURCE_DIR}/libs)
meridian_warnings(meridian_astro)
target_link_libraries(meridian_astro PUBLIC meridian_time PkgConfig::ERFA)
