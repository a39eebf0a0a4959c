# Generated DDS types (fastddsgen) and protobuf messages (protoc), built into the tree, never committed.
set(GEN_DIR ${CMAKE_BINARY_DIR}/gen)
set(IDL_FILES clock common hardware servo system sim predict pointing track monitor)
set(IDL_SOURCES)
foreach(name IN LISTS IDL_FILES)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl)
  set(out ${GEN_DIR}/meridian/idl/${name}.cxx ${GEN_DIR}/meridian/idl/${name}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${out} ${GEN_DIR}/meridian/idl/${name}.h ${GEN_DIR}/meridian/idl/${name}PubSubTypes.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_DIR}/meridian/idl
    COMMAND ${FASTDDSGEN} -replace -I ${CMAKE_CURRENT_SOURCE_DIR} -d ${GEN_DIR}/meridian/idl ${src} > /dev/null
    DEPENDS ${src} ${CMAKE_CURRENT_SOURCE_DIR}/common.idl ${CMAKE_CURRENT_SOURCE_DIR}/servo.idl
            ${CMAKE_CURRENT_SOURCE_DIR}/predict.idl
    COMMENT "fastddsgen ${name}.idl")
  list(APPEND IDL_SOURCES ${out})
endforeach()
# The topic catalogue's tables (libs/dds/catalogue.cpp) go with the types: an outside program that links
# meridian::idl has the topic names, types and QoS classes too.
add_library(meridian_idl STATIC ${IDL_SOURCES} ${CMAKE_SOURCE_DIR}/libs/dds/catalogue.cpp)
target_include_directories(meridian_idl PUBLIC $<BUILD_INTERFACE:${GEN_DIR}> $<BUILD_INTERFACE:${GEN_DIR}/meridian/idl>
                                              $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/libs>
                                              $<INSTALL_INTERFACE:include/meridian> $<INSTALL_INTERFACE:include/meridian/idl>)
target_link_libraries(meridian_idl PUBLIC fastcdr fastrtps)
target_compile_options(meridian_idl PRIVATE -w)
set_target_properties(meridian_idl PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME idl)

# cmake --install: the public API an outside project builds against with find_package(Meridian)
# (docs/telemetry.md, examples/telemetry_subscriber): the IDL, the generated type headers and library
# (meridian::idl), the catalogue header, the QoS profiles and the package config.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS meridian_idl EXPORT MeridianTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${GEN_DIR}/meridian/idl/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/meridian/idl
        FILES_MATCHING PATTERN "*.h")
install(FILES ${CMAKE_SOURCE_DIR}/libs/dds/catalogue.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/meridian/dds)
foreach(name IN LISTS IDL_FILES)
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl DESTINATION ${CMAKE_INSTALL_DATADIR}/meridian/idl)
endforeach()
install(FILES ${CMAKE_SOURCE_DIR}/deploy/profiles/meridian.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/meridian/profiles)
install(EXPORT MeridianTargets NAMESPACE meridian:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Meridian)
configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/MeridianConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/MeridianConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Meridian
                              PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/MeridianConfigVersion.cmake VERSION ${PROJECT_VERSION}
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/MeridianConfig.cmake ${CMAKE_BINARY_DIR}/MeridianConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Meridian)

# JSON both ways and the type tables, generated from the same IDL (idlgen.py): every field of every
# topic, with nothing written by hand that could drop one.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(IDL_PATHS)
foreach(name IN LISTS IDL_FILES)
  list(APPEND IDL_PATHS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl)
endforeach()
set(JSON_GEN ${GEN_DIR}/meridian/json/idl_json.hpp ${GEN_DIR}/meridian/json/idl_json.cpp
    ${GEN_DIR}/meridian/json/idl_types.cpp)
add_custom_command(
  OUTPUT ${JSON_GEN}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/idlgen.py --out ${GEN_DIR}/meridian/json ${IDL_PATHS}
  DEPENDS ${IDL_PATHS} ${CMAKE_CURRENT_SOURCE_DIR}/idlgen.py
  COMMENT "idlgen: JSON and type tables from the IDL")
add_library(meridian_idl_json STATIC ${GEN_DIR}/meridian/json/idl_json.cpp ${GEN_DIR}/meridian/json/idl_types.cpp
            ${CMAKE_SOURCE_DIR}/libs/idl/type_info.cpp ${CMAKE_SOURCE_DIR}/libs/idl/json_support.cpp)
target_include_directories(meridian_idl_json PUBLIC ${GEN_DIR}/meridian/json ${CMAKE_SOURCE_DIR}/libs)
target_link_libraries(meridian_idl_json PUBLIC meridian_idl nlohmann_json::nlohmann_json)

set(PROTO_FILES ${CMAKE_CURRENT_SOURCE_DIR}/hardware.proto ${CMAKE_CURRENT_SOURCE_DIR}/config.proto
    ${CMAKE_CURRENT_SOURCE_DIR}/scenario.proto)
file(MAKE_DIRECTORY ${GEN_DIR}/meridian/proto)
add_library(meridian_proto STATIC)
protobuf_generate(TARGET meridian_proto LANGUAGE cpp PROTOS ${PROTO_FILES}
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${GEN_DIR}/meridian/proto)
target_include_directories(meridian_proto PUBLIC ${GEN_DIR}/meridian/proto)
target_link_libraries(meridian_proto PUBLIC protobuf::libprotobuf)
target_compile_options(meridian_proto PRIVATE -w)
