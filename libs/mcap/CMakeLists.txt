# Chunk compression (zstd, lz4) from Debian's libzstd-dev and liblz4-dev.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
add_library(meridian_mcap STATIC mcap.cpp)
target_include_directories(meridian_mcap PUBLIC ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_mcap PRIVATE PkgConfig::ZSTD PkgConfig::LZ4)
meridian_warnings(meridian_mcap)
