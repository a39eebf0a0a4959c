# Fuzz targets for every parser. By default each links a bounded-time mutation driver and runs in ctest for
# a few seconds; with clang and -DMERIDIAN_LIBFUZZER=ON they link libFuzzer instead (run them by hand).
option(MERIDIAN_LIBFUZZER "build fuzz targets with clang's libFuzzer" OFF)
function(meridian_fuzzer name)
  add_executable(${name} ${ARGN})
  meridian_warnings(${name})
  if(MERIDIAN_LIBFUZZER)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address)
  else()
    target_sources(${name} PRIVATE fuzz_driver.cpp)
  endif()
endfunction()

meridian_fuzzer(station_fuzz station_fuzz.cpp)
target_link_libraries(station_fuzz PRIVATE meridian_config)
meridian_fuzzer(hardware_fuzz hardware_fuzz.cpp)
target_link_libraries(hardware_fuzz PRIVATE meridian_hwlink meridian_gateway_core meridian_sim_core)

if(NOT MERIDIAN_LIBFUZZER)
  add_test(NAME fuzz.station COMMAND station_fuzz --seconds=8 ${CMAKE_SOURCE_DIR}/deploy/stations)
  add_test(NAME fuzz.hardware COMMAND hardware_fuzz --seconds=8)
  set_tests_properties(fuzz.station fuzz.hardware PROPERTIES LABELS fuzz TIMEOUT 120)
endif()
