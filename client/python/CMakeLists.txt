# The Python client (client/python, the package segfill-client). It is
# installed with pip (README.md there), whose build generates the gRPC stubs
# into the package as segfill.v1. Here: the same stubs in the build tree
# (BUILD/client/python/gen, target segfill_python_stubs), and a wheel made
# from them (target segfill_python_wheel, BUILD/client/python/dist) for
# machines without protoc. Never checked in.
find_program(SEGFILL_GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(NOT SEGFILL_GRPC_PYTHON_PLUGIN OR NOT TARGET protobuf::protoc)
  message(STATUS "grpc_python_plugin or protoc not found: no Python stubs "
                 "(apt-get install protobuf-compiler-grpc)")
  return()
endif()

set(_proto_root ${PROJECT_SOURCE_DIR}/proto)
# (not grpc/health: Python's `grpc` package would shadow a generated grpc/)
set(_protos segfill/v1/scene.proto segfill/v1/result.proto segfill/v1/service.proto)
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(_outputs "")
set(_inputs "")
foreach(p IN LISTS _protos)
  string(REGEX REPLACE "\\.proto$" "" _stem ${p})
  list(APPEND _outputs ${_gen}/${_stem}_pb2.py ${_gen}/${_stem}_pb2_grpc.py)
  list(APPEND _inputs ${_proto_root}/${p})
endforeach()

add_custom_command(
  OUTPUT ${_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen}
  COMMAND protobuf::protoc -I ${_proto_root} --python_out=${_gen} --grpc_out=${_gen}
          --plugin=protoc-gen-grpc=${SEGFILL_GRPC_PYTHON_PLUGIN} ${_protos}
  DEPENDS ${_inputs}
  WORKING_DIRECTORY ${_proto_root}
  COMMENT "Python stubs of proto/ (protoc + grpc_python_plugin)"
  VERBATIM)
add_custom_target(segfill_python_stubs ALL DEPENDS ${_outputs})

set(SEGFILL_PYTHON /usr/bin/python3 CACHE FILEPATH "Python that sees Debian's python3-grpcio")
add_custom_target(segfill_python_wheel
  COMMAND ${CMAKE_COMMAND} -E env SEGFILL_PYTHON_STUBS=${_gen}
          SEGFILL_PYTHON_BUILD_DIR=${CMAKE_CURRENT_BINARY_DIR}/package-build
          ${SEGFILL_PYTHON} -m pip wheel --quiet --no-build-isolation --no-deps --no-index
          --wheel-dir ${CMAKE_CURRENT_BINARY_DIR}/dist ${CMAKE_CURRENT_SOURCE_DIR}
  DEPENDS segfill_python_stubs
  COMMENT "segfill-client wheel in ${CMAKE_CURRENT_BINARY_DIR}/dist"
  VERBATIM)

set(SEGFILL_PYTHON_STUBS_DIR ${_gen} CACHE INTERNAL "generated Python stubs")
set(SEGFILL_PYTHON_CLIENT_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "segfill_client sources")
