# Unit tests mirror the sources: tests/unit/<lib>/<unit>_test.cpp.
function(meridian_unit_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main GTest::gmock)
  meridian_warnings(${name})
  meridian_test_code(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
endfunction()


meridian_unit_test(control_test control/compensator_test.cpp control/shaper_test.cpp control/step_metrics_test.cpp)
target_link_libraries(control_test PRIVATE meridian_control)

meridian_unit_test(config_test config/station_test.cpp)
target_link_libraries(config_test PRIVATE meridian_config)
target_compile_definitions(config_test PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

meridian_unit_test(time_test time/tai_test.cpp time/loop_stats_test.cpp)
target_link_libraries(time_test PRIVATE meridian_time)

meridian_unit_test(sim_test sim/plant_test.cpp sim/receiver_test.cpp sim/true_target_test.cpp)
target_link_libraries(sim_test PRIVATE meridian_sim_core meridian_diag)
target_compile_definitions(sim_test PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

meridian_unit_test(servo_test servo/servo_core_test.cpp servo/closed_loop_test.cpp servo/servo_program_test.cpp
                   servo/servo_fault_test.cpp)
target_link_libraries(servo_test PRIVATE meridian_servo_core meridian_sim_core)
target_include_directories(servo_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/servo)
target_compile_definitions(servo_test PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

meridian_unit_test(gateway_test gateway/gateway_core_test.cpp)
target_link_libraries(gateway_test PRIVATE meridian_gateway_core)

meridian_unit_test(hwlink_test hwlink/link_test.cpp)
target_link_libraries(hwlink_test PRIVATE meridian_hwlink)

meridian_unit_test(diag_test diag/burst_analysis_test.cpp diag/readiness_test.cpp)
target_link_libraries(diag_test PRIVATE meridian_diag)

meridian_unit_test(astro_test astro/star_trajectory_test.cpp astro/env_predict_test.cpp astro/elements_test.cpp astro/sgp4_test.cpp astro/topocentric_test.cpp astro/sky_test.cpp)
target_link_libraries(astro_test PRIVATE meridian_astro)
target_link_libraries(astro_test PRIVATE PkgConfig::ERFA)

meridian_unit_test(predict_test predict/predict_core_test.cpp)
target_link_libraries(predict_test PRIVATE meridian_predict_core)

meridian_unit_test(pointing_test pointing/pointing_test.cpp pointing/mount_test.cpp pointing/pass_plan_test.cpp pointing/pointing_core_test.cpp)
target_link_libraries(pointing_test PRIVATE meridian_pointing meridian_pointing_core meridian_astro)
target_compile_definitions(pointing_test PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

meridian_unit_test(autotrack_test autotrack/autotrack_core_test.cpp)
target_link_libraries(autotrack_test PRIVATE meridian_autotrack_core)

meridian_unit_test(augment_test augment/augment_core_test.cpp augment/estimator_test.cpp
                   augment/estimator_inputs_test.cpp)
target_link_libraries(augment_test PRIVATE meridian_augment_core)

meridian_unit_test(csv_test csv/csv_test.cpp)
target_link_libraries(csv_test PRIVATE meridian_csv)

meridian_unit_test(launch_test launch/launcher_test.cpp)
target_link_libraries(launch_test PRIVATE meridian_launch)

meridian_unit_test(node_test node/node_test.cpp)
target_link_libraries(node_test PRIVATE meridian_node meridian_launch)
target_compile_definitions(node_test PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

meridian_unit_test(catalogue_test dds/catalogue_test.cpp dds/repeats_test.cpp)
target_link_libraries(catalogue_test PRIVATE meridian_tool_json meridian_idl_json)
target_compile_definitions(catalogue_test PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

meridian_unit_test(monitor_test monitor/alarm_book_test.cpp monitor/alarm_store_test.cpp monitor/rules_test.cpp
                   monitor/clock_offsets_test.cpp monitor/readiness_run_test.cpp)
target_link_libraries(monitor_test PRIVATE meridian_monitor_core)
target_compile_definitions(monitor_test PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
meridian_unit_test(launcher_test launcher/supervisor_test.cpp)
target_link_libraries(launcher_test PRIVATE meridian_launcher_core meridian_dds)

meridian_unit_test(security_test security/security_test.cpp)
target_link_libraries(security_test PRIVATE meridian_security meridian_dds meridian_launch)
target_compile_definitions(security_test PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

meridian_unit_test(mcap_test mcap/mcap_test.cpp)
target_link_libraries(mcap_test PRIVATE meridian_mcap)

meridian_unit_test(web_test web/foxglove_test.cpp)
target_link_libraries(web_test PRIVATE meridian_web_core)

meridian_unit_test(recorder_test recorder/mcap_recorder_test.cpp)
target_link_libraries(recorder_test PRIVATE meridian_recorder_core meridian_launch)
target_compile_definitions(recorder_test PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
