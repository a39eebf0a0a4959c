# Fuzz targets for every parser and decoder, each with a committed seed corpus in corpus/<target>/ (the
# station and scenario targets seed from the shipped files in deploy/ as well). By
# default each links a bounded-time mutation driver (fuzz_driver.cpp) and runs in ctest for a few
# seconds; in a clang tree with -DMERIDIAN_LIBFUZZER=ON (top level) they link libFuzzer instead:
# `./meridian fuzz --seconds N` or `--runs N` builds that tree and runs them all (tests/fuzz/run.sh).
set(MERIDIAN_FUZZ_TARGETS "" CACHE INTERNAL "")
function(meridian_fuzzer name)
  add_executable(${name} ${ARGN})
  meridian_warnings(${name})
  if(MERIDIAN_LIBFUZZER)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${name} PRIVATE fuzz_driver.cpp)
  endif()
  set(MERIDIAN_FUZZ_TARGETS ${MERIDIAN_FUZZ_TARGETS} ${name} CACHE INTERNAL "")
endfunction()
# fuzz_test(name [extra seed paths...]): the target for 8 s in ctest on its corpus and the extra seeds.
function(meridian_fuzz_test name)
  if(NOT MERIDIAN_LIBFUZZER)
    string(REPLACE "_fuzz" "" short ${name})
    set(seeds ${ARGN})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
      list(PREPEND seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    endif()
    add_test(NAME fuzz.${short} COMMAND ${name} --seconds=8 ${seeds})
    set_tests_properties(fuzz.${short} PROPERTIES LABELS fuzz TIMEOUT 120)
  endif()
endfunction()

meridian_fuzzer(station_fuzz station_fuzz.cpp)
target_link_libraries(station_fuzz PRIVATE meridian_config)
meridian_fuzz_test(station_fuzz ${CMAKE_SOURCE_DIR}/deploy/stations)

meridian_fuzzer(hardware_fuzz hardware_fuzz.cpp)
target_link_libraries(hardware_fuzz PRIVATE meridian_hwlink meridian_gateway_core meridian_sim_core)
meridian_fuzz_test(hardware_fuzz)

meridian_fuzzer(env_fuzz env_fuzz.cpp)
target_link_libraries(env_fuzz PRIVATE meridian_astro)
meridian_fuzz_test(env_fuzz)

meridian_fuzzer(tle_fuzz tle_fuzz.cpp)
target_link_libraries(tle_fuzz PRIVATE meridian_astro)
meridian_fuzz_test(tle_fuzz /usr/lib/python3/dist-packages/sgp4/SGP4-VER.TLE)

meridian_fuzzer(pointing_fuzz pointing_fuzz.cpp)
target_link_libraries(pointing_fuzz PRIVATE meridian_pointing_core)
target_compile_definitions(pointing_fuzz PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
meridian_fuzz_test(pointing_fuzz)

meridian_fuzzer(scenario_fuzz scenario_fuzz.cpp)
target_link_libraries(scenario_fuzz PRIVATE meridian_scenario_core)
target_compile_definitions(scenario_fuzz PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
meridian_fuzz_test(scenario_fuzz ${CMAKE_SOURCE_DIR}/deploy/scenarios)

meridian_fuzzer(mcap_fuzz mcap_fuzz.cpp)
target_link_libraries(mcap_fuzz PRIVATE meridian_mcap)
meridian_fuzz_test(mcap_fuzz)

meridian_fuzzer(command_fuzz command_fuzz.cpp)
target_link_libraries(command_fuzz PRIVATE meridian_idl meridian_servo_core meridian_predict_core meridian_predict_wire
                      meridian_pointing_core meridian_monitor_core meridian_sim_core meridian_config)
target_compile_definitions(command_fuzz PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
meridian_fuzz_test(command_fuzz)
