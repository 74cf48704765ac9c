# The web page (segfilld serve --http) in a real browser: chromium headless
# through chromedriver and python3-selenium (scripts/install-python-deps.sh),
# with the Python client's venv (tests/client/python) to submit real jobs.
# The tests skip, saying why, where chromium or selenium is missing; the
# screenshots they take (docs/web-*.png) land in the build tree.
if(NOT TARGET segfill_python_stubs OR NOT EXISTS ${PROJECT_SOURCE_DIR}/tests/client/python/CMakeLists.txt)
  message(WARNING "no Python client tests (tests/client/python): web tests not added")
  return()
endif()
set(_venv ${PROJECT_BINARY_DIR}/tests/client/python/venv)
add_test(NAME web.browser
         COMMAND ${CMAKE_COMMAND} -E env ${_venv}/bin/python -m pytest -p no:cacheprovider -v
                 -rs test_web.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(web.browser PROPERTIES
  TIMEOUT 600
  LABELS "web;python"
  FIXTURES_REQUIRED segfill_python_venv
  ENVIRONMENT "SEGFILLD=$<TARGET_FILE:segfilld>;SEGFILL_CLI=$<TARGET_FILE:segfill>;SEGFILL_SOURCE_DIR=${PROJECT_SOURCE_DIR};SEGFILL_WEB_SCREENSHOTS=${CMAKE_CURRENT_BINARY_DIR}/screenshots;PYTHONDONTWRITEBYTECODE=1")
