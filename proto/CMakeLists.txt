# Generated C++ for every schema: the wire protocol and the data files share one definition.
set(AVSPEECH_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/avspeech/v1/data.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/avspeech/v1/face.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/avspeech/v1/timeline.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/avspeech/v1/protocol.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/avspeech/v1/fleet.proto)

add_library(avspeech_proto STATIC)
# protoc gives every generated file the same file-local names: they cannot share a unity source.
set_target_properties(avspeech_proto PROPERTIES UNITY_BUILD OFF)
protobuf_generate(TARGET avspeech_proto
  PROTOS ${AVSPEECH_PROTOS}
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_sources(avspeech_proto PRIVATE ${AVSPEECH_PROTOS})
target_include_directories(avspeech_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(avspeech_proto PUBLIC protobuf::libprotobuf)
