include(GoogleTest)

# Test code is compiled at -O1: what it tests (the libraries and services) keeps the build type's
# optimisation, and a test's own code (fixtures, assertions, parsing of the runs' files) builds about a
# third faster. x86-64 floating point is the same at either level (no fast-math, no FMA contraction).
function(meridian_test_code target)
  if(NOT MERIDIAN_SANITIZE AND CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo)$")
    target_compile_options(${target} PRIVATE -O1)
  endif()
endfunction()

# The independent readers the tests check Meridian's files with (@mcap/core, @foxglove/omgidl-*), installed
# from the npm registry by the build into build/js, never vendored.
find_program(MERIDIAN_NODE node REQUIRED)
find_program(MERIDIAN_NPM npm REQUIRED)
set(MERIDIAN_JS_DIR ${CMAKE_BINARY_DIR}/js)
add_custom_command(
  OUTPUT ${MERIDIAN_JS_DIR}/installed.stamp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MERIDIAN_JS_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/js/package.json ${MERIDIAN_JS_DIR}/package.json
  COMMAND ${MERIDIAN_NPM} install --prefix ${MERIDIAN_JS_DIR} --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${MERIDIAN_JS_DIR}/installed.stamp
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/js/package.json
  COMMENT "npm install: the tests' independent MCAP and CDR readers")
add_custom_target(meridian_js_tools ALL DEPENDS ${MERIDIAN_JS_DIR}/installed.stamp)
add_subdirectory(unit)
add_subdirectory(integration)
add_subdirectory(fuzz)
