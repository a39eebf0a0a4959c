# Unit tests mirror the sources: tests/unit/<lib>/<unit>_test.cpp.
function(meridian_unit_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main GTest::gmock)
  meridian_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
endfunction()
include(GoogleTest)

meridian_unit_test(control_test control/compensator_test.cpp control/shaper_test.cpp control/step_metrics_test.cpp)
target_link_libraries(control_test PRIVATE meridian_control)
