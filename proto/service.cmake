# The gRPC service (segfill.v1.FillingService): messages and stubs, on top of
# segfill_proto. Included by proto/CMakeLists.txt when service.proto exists.
add_library(segfill_grpc STATIC ${CMAKE_CURRENT_SOURCE_DIR}/segfill/v1/service.proto)
target_link_libraries(segfill_grpc PUBLIC segfill_proto gRPC::grpc++)
target_include_directories(segfill_grpc PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET segfill_grpc LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET segfill_grpc LANGUAGE grpc
                  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                  PLUGIN protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})

# The standard health service, for clients and tests (the server uses gRPC's
# built-in one).
add_library(segfill_health_grpc STATIC ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto)
target_link_libraries(segfill_health_grpc PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(segfill_health_grpc PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET segfill_health_grpc LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET segfill_health_grpc LANGUAGE grpc
                  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                  PLUGIN protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
