# Generated C++ for the contract in proto/segfill/v1. Messages only here;
# the gRPC service stubs are in segfill_grpc (server/ and client/ use them).
set(SEGFILL_MESSAGE_PROTOS
    ${CMAKE_CURRENT_SOURCE_DIR}/segfill/v1/scene.proto
    ${CMAKE_CURRENT_SOURCE_DIR}/segfill/v1/result.proto)

add_library(segfill_proto STATIC ${SEGFILL_MESSAGE_PROTOS})
target_link_libraries(segfill_proto PUBLIC protobuf::libprotobuf)
target_include_directories(segfill_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET segfill_proto LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/segfill/v1/service.proto)
  include(${CMAKE_CURRENT_SOURCE_DIR}/service.cmake)
endif()
