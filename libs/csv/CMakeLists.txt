add_library(meridian_csv STATIC csv.cpp)
target_include_directories(meridian_csv PUBLIC ${CMAKE_SOURCE_DIR}/libs)
meridian_warnings(meridian_csv)
