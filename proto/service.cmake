# The gRPC service (segfill.v1.FillingService): messages and stubs, on top of
# segfill_proto. Included by proto/CMakeLists.txt when service.proto exists.

# A static library of the C++ messages and gRPC stubs of one proto file.
function(segfill_grpc_library target proto)
  add_library(${target} STATIC ${CMAKE_CURRENT_SOURCE_DIR}/${proto})
  target_include_directories(${target} PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
  protobuf_generate(TARGET ${target} LANGUAGE cpp
                    IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                    PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
  protobuf_generate(TARGET ${target} LANGUAGE grpc
                    GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                    PLUGIN protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
                    IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                    PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

segfill_grpc_library(segfill_grpc segfill/v1/service.proto)
target_link_libraries(segfill_grpc PUBLIC segfill_proto gRPC::grpc++)

# The standard health service, for clients and tests (the server answers it
# with gRPC's built-in implementation).
segfill_grpc_library(segfill_health_grpc grpc/health/v1/health.proto)
target_link_libraries(segfill_health_grpc PUBLIC protobuf::libprotobuf gRPC::grpc++)
