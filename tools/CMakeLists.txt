add_library(meridian_tool_json STATIC tool_json.cpp recording.cpp pass_report.cpp)
target_include_directories(meridian_tool_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(meridian_tool_json PUBLIC meridian_dds meridian_idl_json meridian_mcap meridian_csv meridian_time)
meridian_warnings(meridian_tool_json)

add_executable(meridianctl meridianctl.cpp ctl_alarms.cpp ctl_security.cpp ctl_live.cpp)
target_link_libraries(meridianctl PRIVATE meridian_tool_json meridian_launcher_core meridian_node meridian_servo_core meridian_diag meridian_monitor_core
                      meridian_astro meridian_predict_wire meridian_security CLI11::CLI11 nlohmann_json::nlohmann_json)
meridian_warnings(meridianctl)

# The scenario runner: validation (plan), figures (metrics), recording, report, the run itself.
add_library(meridian_scenario_core STATIC scenario/metrics.cpp scenario/plan.cpp scenario/recorder.cpp
            scenario/report.cpp scenario/resources.cpp scenario/runner.cpp)
target_include_directories(meridian_scenario_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/scenario ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_scenario_core PUBLIC meridian_control meridian_node meridian_launch meridian_csv
                      meridian_truth meridian_idl_json meridian_tool_json meridian_servo_core meridian_predict_wire nlohmann_json::nlohmann_json spdlog::spdlog)
meridian_warnings(meridian_scenario_core)

add_executable(meridian-scenario scenario/main.cpp)
target_link_libraries(meridian-scenario PRIVATE meridian_scenario_core CLI11::CLI11)
meridian_warnings(meridian-scenario)

# The per-host launcher of a deployed station (./meridian up).
add_library(meridian_launcher_core STATIC launcher/supervisor.cpp launcher/systemd.cpp)
target_include_directories(meridian_launcher_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/launcher ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_launcher_core PUBLIC meridian_config meridian_dds)
meridian_warnings(meridian_launcher_core)

add_executable(meridian-launcher launcher/main.cpp)
target_link_libraries(meridian-launcher PRIVATE meridian_launcher_core meridian_node meridian_launch spdlog::spdlog)
meridian_warnings(meridian-launcher)

add_executable(meridian-discovery launcher/discovery.cpp)
target_link_libraries(meridian-discovery PRIVATE meridian_node spdlog::spdlog)
meridian_warnings(meridian-discovery)

# The MCAP recorder (tools/recorder/README.md).
add_library(meridian_recorder_core STATIC recorder/mcap_recorder.cpp)
target_include_directories(meridian_recorder_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/recorder ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_recorder_core PUBLIC meridian_dds meridian_mcap meridian_idl_json)
meridian_warnings(meridian_recorder_core)

add_executable(meridian-recorder recorder/main.cpp)
target_link_libraries(meridian-recorder PRIVATE meridian_recorder_core meridian_node spdlog::spdlog nlohmann_json::nlohmann_json)
meridian_warnings(meridian-recorder)
# The scenario runner starts a recorder for every run.
add_dependencies(meridian-scenario meridian-recorder)

# The operator console (tools/web/README.md). websocketpp 0.8 builds as C++17 only: its one translation
# unit is a library of its own behind a plain interface.
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)  # the console's TLS
add_library(meridian_ws_server STATIC web/ws_server.cpp)
set_target_properties(meridian_ws_server PROPERTIES CXX_STANDARD 17)
target_compile_definitions(meridian_ws_server PRIVATE ASIO_STANDALONE)
target_link_libraries(meridian_ws_server PUBLIC Threads::Threads PRIVATE OpenSSL::SSL OpenSSL::Crypto)
meridian_warnings(meridian_ws_server)

add_library(meridian_web_core STATIC web/foxglove.cpp web/bridge.cpp)
target_include_directories(meridian_web_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/web ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_web_core PUBLIC meridian_ws_server meridian_tool_json meridian_dds meridian_idl_json
                      nlohmann_json::nlohmann_json)
meridian_warnings(meridian_web_core)

add_executable(meridian-web web/main.cpp)
target_link_libraries(meridian-web PRIVATE meridian_web_core meridian_node spdlog::spdlog CLI11::CLI11)
meridian_warnings(meridian-web)

# The page's files, with the front-end libraries from npm (web/package.json), into share/meridian/web
# of the build: installed by the build, never vendored.
find_program(MERIDIAN_WEB_NPM npm REQUIRED)
set(MERIDIAN_WEB_NPM_DIR ${CMAKE_BINARY_DIR}/web-npm)
set(MERIDIAN_WEB_OUT ${CMAKE_BINARY_DIR}/share/meridian/web)
set(MERIDIAN_WEB_SOURCES ${CMAKE_SOURCE_DIR}/web/index.html ${CMAKE_SOURCE_DIR}/web/console.js
                         ${CMAKE_SOURCE_DIR}/web/console.css)
add_custom_command(
  OUTPUT ${MERIDIAN_WEB_NPM_DIR}/installed.stamp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MERIDIAN_WEB_NPM_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_SOURCE_DIR}/web/package.json ${MERIDIAN_WEB_NPM_DIR}/package.json
  COMMAND ${MERIDIAN_WEB_NPM} install --prefix ${MERIDIAN_WEB_NPM_DIR} --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${MERIDIAN_WEB_NPM_DIR}/installed.stamp
  DEPENDS ${CMAKE_SOURCE_DIR}/web/package.json
  COMMENT "npm install: the console's front-end libraries")
add_custom_command(
  OUTPUT ${MERIDIAN_WEB_OUT}/assets.stamp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MERIDIAN_WEB_OUT}
  COMMAND ${CMAKE_COMMAND} -E copy ${MERIDIAN_WEB_SOURCES} ${MERIDIAN_WEB_OUT}/
  COMMAND ${CMAKE_COMMAND} -E copy ${MERIDIAN_WEB_NPM_DIR}/node_modules/uplot/dist/uPlot.iife.min.js
          ${MERIDIAN_WEB_NPM_DIR}/node_modules/uplot/dist/uPlot.min.css ${MERIDIAN_WEB_OUT}/
  COMMAND ${CMAKE_COMMAND} -E touch ${MERIDIAN_WEB_OUT}/assets.stamp
  DEPENDS ${MERIDIAN_WEB_SOURCES} ${MERIDIAN_WEB_NPM_DIR}/installed.stamp
  COMMENT "the console's page and assets")
add_custom_target(meridian_web_assets ALL DEPENDS ${MERIDIAN_WEB_OUT}/assets.stamp)
add_dependencies(meridian-web meridian_web_assets)

# The fault matrix (docs/reliability.md): ./meridian faults.
add_executable(meridian-faults faults/main.cpp)
target_link_libraries(meridian-faults PRIVATE meridian_monitor_core meridian_config meridian_launch meridian_time
                      CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
meridian_warnings(meridian-faults)

# A day in the life (docs/reliability.md): ./meridian soak.
add_executable(meridian-soak soak/main.cpp)
target_link_libraries(meridian-soak PRIVATE meridian_astro meridian_config meridian_time CLI11::CLI11
                      nlohmann_json::nlohmann_json spdlog::spdlog)
meridian_warnings(meridian-soak)
add_dependencies(meridian-soak meridian-scenario)
