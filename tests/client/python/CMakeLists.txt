# The Python client (client/python) against the real segfilld, and the deploy/
# files (systemd units, example config, TLS + tokens, backup and restore):
# unittest modules run by Debian's /usr/bin/python3 (python3-grpcio,
# python3-protobuf; the examples need python3-scipy, -optuna, -matplotlib:
# scripts/install-python-deps.sh).
if(NOT TARGET segfill_python_stubs)
  message(WARNING "no segfill_python_stubs target: Python client tests not added")
  return()
endif()
set(SEGFILL_PYTHON /usr/bin/python3 CACHE FILEPATH "Python that sees Debian's python3-grpcio")
execute_process(COMMAND ${SEGFILL_PYTHON} -c "import grpc, google.protobuf"
                RESULT_VARIABLE _py_ok OUTPUT_QUIET ERROR_QUIET)
if(NOT _py_ok EQUAL 0)
  message(WARNING "${SEGFILL_PYTHON} cannot import grpc/google.protobuf "
                  "(scripts/install-python-deps.sh): Python client tests not added")
  return()
endif()

set(_labels_test_scene "client;python")
set(_labels_test_client "client;python")
set(_labels_test_deploy "deploy;python")
foreach(module test_scene test_client test_deploy)
  add_test(NAME python_client.${module}
           COMMAND ${SEGFILL_PYTHON} -m unittest -v ${module}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python_client.${module} PROPERTIES
    TIMEOUT 240
    LABELS "${_labels_${module}}"
    ENVIRONMENT "SEGFILLD=$<TARGET_FILE:segfilld>;SEGFILL_CLI=$<TARGET_FILE:segfill>;SEGFILL_PYTHON_STUBS=${SEGFILL_PYTHON_STUBS_DIR};SEGFILL_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endforeach()
