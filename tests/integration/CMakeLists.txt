# Integration tests: real processes on localhost, a unique DDS domain per test, lockstep sim unless named.
# Instrumented (sanitizer) builds run several times slower: their bound grows with them.
if(MERIDIAN_SANITIZE)
  set(MERIDIAN_IT_TIMEOUT 1800)
else()
  set(MERIDIAN_IT_TIMEOUT 300)
endif()
add_executable(integration_test station_test.cpp tracking_test.cpp receiver_test.cpp safety_test.cpp monitor_test.cpp
               deploy_test.cpp security_test.cpp recorder_test.cpp public_api_test.cpp
               live_tools_test.cpp web_test.cpp hostile_test.cpp faults_test.cpp realtime_test.cpp)
target_link_libraries(integration_test PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json meridian_csv meridian_launch meridian_dds meridian_config
                      meridian_hwlink meridian_time meridian_proto meridian_security)
target_compile_definitions(integration_test PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}" MERIDIAN_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                           MERIDIAN_JS_DIR="${MERIDIAN_JS_DIR}" MERIDIAN_NODE="${MERIDIAN_NODE}"
                           MERIDIAN_BUILD_DIR="${CMAKE_BINARY_DIR}" MERIDIAN_SANITIZED="${MERIDIAN_SANITIZE}")
meridian_warnings(integration_test)
meridian_test_code(integration_test)
# The multi-host tests' link with latency where the kernel has no netem qdisc.
add_executable(meridian-delay-link delay_link.cpp)
meridian_warnings(meridian-delay-link)
add_dependencies(integration_test meridian-delay-link meridian-sim meridian-gateway meridian-servo meridian-predict meridian-pointing meridian-autotrack meridian-augment meridian-monitor meridian-scenario meridianctl meridian-launcher meridian-discovery meridian-recorder meridian-web meridian-faults meridian-soak meridian_js_tools)
# The real-time readiness verification drives the plant through its structural mode for a minute a run; a
# neighbour test's load on a 2-core machine has twice made the servo refuse its encoder mid-run (the
# servo's staleness and plausibility rules, acting as they should): it runs alone, and so do the
# real-time passes across hosts (their tracking bounds are one host's). The other readiness tests are
# lockstep and run beside the rest.
#
# Order: a clean build has no timings of earlier runs, and ctest then starts tests as listed, the longest
# last, where a test that runs alone first waits for the others to end with one core idle. COST puts the
# tests that run alone first, then the longest (over a minute; then over 25 s on a 2-core machine), so
# that the short ones fill in beside them.
set(MERIDIAN_IT_SERIAL "Monitor.TheReadinessVerificationIdentifiesThePlant*:DeployPass.*")
set(MERIDIAN_IT_LONGEST "Receiver.ErrorBudget*:Web.ThePredictErrorCard*:Faults.*:Web.TheConsoleOfASecureStation*")
set(MERIDIAN_IT_LONG "Hostile.AHardwarePeerThatMisbehaves*:Security.ProgramTrackInRealTime*:Tracking.ProgramTrackInRealTime:Monitor.AnAlarmIsRaised*:Deploy.TwoAntennasOfASecure*:Deploy.TheLauncherStarts*:Tracking.StarCase2*:Receiver.ALossOfSignalMidPassKeeps*:Web.TheLiveDemo*:Security.TheReferencePassWithSecurity*")
gtest_discover_tests(integration_test DISCOVERY_TIMEOUT 30
                     TEST_FILTER "-${MERIDIAN_IT_SERIAL}:${MERIDIAN_IT_LONGEST}:${MERIDIAN_IT_LONG}:Soak.*"
                     PROPERTIES LABELS integration TIMEOUT ${MERIDIAN_IT_TIMEOUT})
gtest_discover_tests(integration_test DISCOVERY_TIMEOUT 30 TEST_FILTER "${MERIDIAN_IT_LONGEST}"
                     PROPERTIES LABELS integration TIMEOUT ${MERIDIAN_IT_TIMEOUT} COST 300)
# The two-hour soak is the longest of all (about 3 minutes beside the others): first, with room to spare.
if(MERIDIAN_SANITIZE)
  set(MERIDIAN_SOAK_TIMEOUT 3600)
else()
  set(MERIDIAN_SOAK_TIMEOUT 900)
endif()
gtest_discover_tests(integration_test DISCOVERY_TIMEOUT 30 TEST_FILTER "Soak.*"
                     PROPERTIES LABELS integration TIMEOUT ${MERIDIAN_SOAK_TIMEOUT} COST 400)
gtest_discover_tests(integration_test DISCOVERY_TIMEOUT 30 TEST_FILTER "${MERIDIAN_IT_LONG}"
                     PROPERTIES LABELS integration TIMEOUT ${MERIDIAN_IT_TIMEOUT} COST 100)
gtest_discover_tests(integration_test DISCOVERY_TIMEOUT 30 TEST_FILTER "${MERIDIAN_IT_SERIAL}"
                     PROPERTIES LABELS integration TIMEOUT ${MERIDIAN_IT_TIMEOUT} RUN_SERIAL TRUE COST 1000)

# The saturated-machine run: alone, so that its busy processes slow nothing else.
add_executable(integration_load_test load_test.cpp)
target_link_libraries(integration_load_test PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json meridian_csv meridian_launch)
target_compile_definitions(integration_load_test PRIVATE MERIDIAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}" MERIDIAN_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
meridian_warnings(integration_load_test)
meridian_test_code(integration_load_test)
add_dependencies(integration_load_test meridian-sim meridian-gateway meridian-servo meridian-predict meridian-pointing meridian-autotrack meridian-augment meridian-scenario)
gtest_discover_tests(integration_load_test DISCOVERY_TIMEOUT 30 PROPERTIES LABELS integration TIMEOUT ${MERIDIAN_IT_TIMEOUT} RUN_SERIAL TRUE
                     COST 1000)
