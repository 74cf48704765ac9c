# The Python client (client/python) as installed, against the real segfilld,
# and the deploy/ files (systemd units, example config, TLS + tokens, backup
# and restore). The fixture python_client.install makes a venv in the build
# tree with --system-site-packages (Debian's python3-grpcio, -protobuf,
# -pandas, -pytest) and pip-installs ./client/python into it, offline; the
# tests run pytest with that venv's python, with no PYTHONPATH. The examples
# need python3-scipy, -optuna, -matplotlib: scripts/install-python-deps.sh.
if(NOT TARGET segfill_python_stubs)
  message(WARNING "no protoc or grpc_python_plugin: Python client tests not added")
  return()
endif()
set(SEGFILL_PYTHON /usr/bin/python3 CACHE FILEPATH "Python that sees Debian's python3-grpcio")
execute_process(COMMAND ${SEGFILL_PYTHON} -c "import grpc, google.protobuf, setuptools, wheel, pip, pytest"
                RESULT_VARIABLE _py_ok OUTPUT_QUIET ERROR_QUIET)
if(NOT _py_ok EQUAL 0)
  message(WARNING "${SEGFILL_PYTHON} cannot import grpc, google.protobuf, setuptools, wheel, pip "
                  "or pytest (scripts/install-python-deps.sh): Python client tests not added")
  return()
endif()

set(_venv ${CMAKE_CURRENT_BINARY_DIR}/venv)
add_test(NAME python_client.install
         COMMAND sh -c "rm -rf \"$0\" && \"$1\" -m venv --system-site-packages --without-pip \"$0\" && \"$0/bin/python\" -m pip install --quiet --no-build-isolation --no-deps --no-index \"$2\""
                 ${_venv} ${SEGFILL_PYTHON} ${PROJECT_SOURCE_DIR}/client/python)
set_tests_properties(python_client.install PROPERTIES
  TIMEOUT 180
  LABELS "client;python"
  FIXTURES_SETUP segfill_python_venv
  ENVIRONMENT "SEGFILL_PROTOC=$<TARGET_FILE:protobuf::protoc>;SEGFILL_GRPC_PYTHON_PLUGIN=${SEGFILL_GRPC_PYTHON_PLUGIN};SEGFILL_PYTHON_BUILD_DIR=${CMAKE_CURRENT_BINARY_DIR}/package-build;PIP_DISABLE_PIP_VERSION_CHECK=1;PIP_NO_INPUT=1;PYTHONDONTWRITEBYTECODE=1")

set(_labels_test_package "client;python")
set(_labels_test_scene "client;python")
set(_labels_test_client "client;python")
set(_labels_test_remote "client;python")
set(_labels_test_deploy "deploy;python")
foreach(module test_package test_scene test_client test_remote test_deploy)
  add_test(NAME python_client.${module}
           # (through cmake -E env: the venv's python exists only once the fixture ran)
           COMMAND ${CMAKE_COMMAND} -E env ${_venv}/bin/python -m pytest -p no:cacheprovider -v
                   ${module}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python_client.${module} PROPERTIES
    TIMEOUT 300
    LABELS "${_labels_${module}}"
    FIXTURES_REQUIRED segfill_python_venv
    ENVIRONMENT "SEGFILLD=$<TARGET_FILE:segfilld>;SEGFILL_CLI=$<TARGET_FILE:segfill>;SEGFILL_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endforeach()
