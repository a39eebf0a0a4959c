# Benchmarks: figures, not pass/fail timings. ./meridian bench runs them and stores bench/results/.
add_executable(dds_pingpong dds_pingpong.cpp)
target_link_libraries(dds_pingpong PRIVATE meridian_node meridian_config CLI11::CLI11)
meridian_warnings(dds_pingpong)

add_executable(loop_margins loop_margins.cpp)
target_link_libraries(loop_margins PRIVATE meridian_servo_core meridian_sim_core)
target_include_directories(loop_margins PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit/servo)
target_compile_definitions(loop_margins PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
meridian_warnings(loop_margins)

add_executable(core_bench core_bench.cpp)
target_link_libraries(core_bench PRIVATE meridian_servo_core meridian_sim_core meridian_astro meridian_pointing_core meridian_augment_core benchmark::benchmark)
target_include_directories(core_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit/servo)
target_compile_definitions(core_bench PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
meridian_warnings(core_bench)

add_executable(sgp4_batch sgp4_batch.cpp)
target_link_libraries(sgp4_batch PRIVATE meridian_astro meridian_predict_core CLI11::CLI11)
meridian_warnings(sgp4_batch)

add_executable(participant_startup participant_startup.cpp)
target_link_libraries(participant_startup PRIVATE meridian_dds meridian_security CLI11::CLI11)
meridian_warnings(participant_startup)

add_executable(late_join late_join.cpp)
target_link_libraries(late_join PRIVATE meridian_dds CLI11::CLI11)
meridian_warnings(late_join)
