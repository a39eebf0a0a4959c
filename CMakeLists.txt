# Meridian: station middleware for steerable antennas.
cmake_minimum_required(VERSION 3.22)
project(meridian VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ERFA REQUIRED IMPORTED_TARGET erfa)
find_program(FASTDDSGEN fastddsgen REQUIRED)

# ./meridian test --sanitize thread|address: the whole tree instrumented (generated code included).
set(MERIDIAN_SANITIZE "" CACHE STRING "thread, address (with undefined) or empty")
if(MERIDIAN_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -g -O1)
  add_link_options(-fsanitize=thread)
elseif(MERIDIAN_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g -O1)
  add_link_options(-fsanitize=address,undefined)
elseif(NOT MERIDIAN_SANITIZE STREQUAL "")
  message(FATAL_ERROR "MERIDIAN_SANITIZE must be thread, address or empty")
endif()

# ./meridian fuzz: the fuzz targets with clang's libFuzzer (build-fuzz/). Every library is instrumented for
# coverage, AddressSanitizer and UBSan (a report stops the run as a finding); only the fuzz targets are
# built in such a tree (tests/fuzz).
option(MERIDIAN_LIBFUZZER "build the fuzz targets with clang's libFuzzer" OFF)
if(MERIDIAN_LIBFUZZER)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MERIDIAN_LIBFUZZER needs clang (CC=clang CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Our own code: warnings are errors. Generated code is compiled without our warning set.
set(MERIDIAN_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Werror)
if(MERIDIAN_SANITIZE STREQUAL "address")
  # GCC 12 warns maybe-uninitialized inside std::regex and std::function under ASan: false positives.
  list(APPEND MERIDIAN_WARNINGS -Wno-maybe-uninitialized)
endif()
if(MERIDIAN_LIBFUZZER)
  list(REMOVE_ITEM MERIDIAN_WARNINGS -Werror)  # another compiler's warnings are read, not fatal, there
endif()
function(meridian_warnings target)
  target_compile_options(${target} PRIVATE ${MERIDIAN_WARNINGS})
endfunction()

enable_testing()

add_subdirectory(idl)
add_subdirectory(libs)
add_subdirectory(sim)
add_subdirectory(gateway)
add_subdirectory(services)
add_subdirectory(tools)
add_subdirectory(tests)
add_subdirectory(bench)
