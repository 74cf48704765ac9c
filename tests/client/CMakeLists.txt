# The segfill CLI's service commands against a real segfilld (harness in
# tests/server).
add_executable(segfill_cli_service_tests cli_test.cc)
target_link_libraries(segfill_cli_service_tests PRIVATE segfill_test_daemon GTest::gtest_main
                      segfill_warnings)
gtest_discover_tests(segfill_cli_service_tests PROPERTIES TIMEOUT 180)

# The option parser every command shares (client/offline/cli.h).
add_executable(segfill_cli_args_tests args_test.cc)
target_link_libraries(segfill_cli_args_tests PRIVATE segfill_cli_args GTest::gtest_main
                      segfill_warnings)
gtest_discover_tests(segfill_cli_args_tests)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)  # the Python client (client/python) against a real segfilld
endif()
