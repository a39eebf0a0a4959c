# Generated DDS types (fastddsgen) and protobuf messages (protoc), built into the tree, never committed.
set(GEN_DIR ${CMAKE_BINARY_DIR}/gen)
set(IDL_FILES clock common hardware servo system sim predict pointing track)
set(IDL_SOURCES)
foreach(name IN LISTS IDL_FILES)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl)
  set(out ${GEN_DIR}/meridian/idl/${name}.cxx ${GEN_DIR}/meridian/idl/${name}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${out} ${GEN_DIR}/meridian/idl/${name}.h ${GEN_DIR}/meridian/idl/${name}PubSubTypes.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_DIR}/meridian/idl
    COMMAND ${FASTDDSGEN} -replace -I ${CMAKE_CURRENT_SOURCE_DIR} -d ${GEN_DIR}/meridian/idl ${src} > /dev/null
    DEPENDS ${src} ${CMAKE_CURRENT_SOURCE_DIR}/common.idl
    COMMENT "fastddsgen ${name}.idl")
  list(APPEND IDL_SOURCES ${out})
endforeach()
add_library(meridian_idl STATIC ${IDL_SOURCES})
target_include_directories(meridian_idl PUBLIC ${GEN_DIR} ${GEN_DIR}/meridian/idl)
target_link_libraries(meridian_idl PUBLIC fastcdr fastrtps)
target_compile_options(meridian_idl PRIVATE -w)
set_target_properties(meridian_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(PROTO_FILES ${CMAKE_CURRENT_SOURCE_DIR}/hardware.proto ${CMAKE_CURRENT_SOURCE_DIR}/config.proto
    ${CMAKE_CURRENT_SOURCE_DIR}/scenario.proto)
file(MAKE_DIRECTORY ${GEN_DIR}/meridian/proto)
add_library(meridian_proto STATIC)
protobuf_generate(TARGET meridian_proto LANGUAGE cpp PROTOS ${PROTO_FILES}
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${GEN_DIR}/meridian/proto)
target_include_directories(meridian_proto PUBLIC ${GEN_DIR}/meridian/proto)
target_link_libraries(meridian_proto PUBLIC protobuf::libprotobuf)
target_compile_options(meridian_proto PRIVATE -w)
