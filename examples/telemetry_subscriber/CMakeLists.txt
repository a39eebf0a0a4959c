# An outside project: subscribes to a Meridian station's servo status and encoder telemetry, built
# against an installed Meridian (cmake --install), nothing from the Meridian source tree.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/meridian/install && cmake --build build
#   build/telemetry_subscriber --domain 0 --count 20
cmake_minimum_required(VERSION 3.22)
project(telemetry_subscriber LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Meridian 0.1 REQUIRED)

add_executable(telemetry_subscriber main.cpp)
target_link_libraries(telemetry_subscriber PRIVATE meridian::idl)
# The profiles file that came with this Meridian; --profiles overrides it at run time.
target_compile_definitions(telemetry_subscriber PRIVATE MERIDIAN_PROFILES="${Meridian_PROFILES}")
