# The segfill CLI's service commands against a real segfilld (harness in
# tests/server).
add_executable(segfill_cli_service_tests cli_test.cc)
target_link_libraries(segfill_cli_service_tests PRIVATE segfill_test_daemon GTest::gtest_main
                      segfill_warnings)
gtest_discover_tests(segfill_cli_service_tests PROPERTIES TIMEOUT 180)

# A second user against a real segfilld: files over the API, submissions as
# records, remote analyze/report, resubmit, grouped tables (reads the VTK with
# the engine tests' expat reader).
find_package(EXPAT REQUIRED)
add_executable(segfill_remote_tests remote_commands_test.cc
               ${PROJECT_SOURCE_DIR}/tests/engine/vtk_xml.cc)
target_include_directories(segfill_remote_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine)
target_link_libraries(segfill_remote_tests PRIVATE segfill_test_daemon segfill_sha256
                      EXPAT::EXPAT GTest::gtest_main segfill_warnings)
gtest_discover_tests(segfill_remote_tests PROPERTIES TIMEOUT 300)

# The search and the figure of segfill calibrate on synthetic curves.
add_executable(segfill_calibration_tests calibration_search_test.cc)
target_link_libraries(segfill_calibration_tests PRIVATE segfill_cli_offline GTest::gtest_main
                      segfill_warnings)
gtest_discover_tests(segfill_calibration_tests)

# segfill calibrate against a real segfilld: labelled runs, the cache, alpha fitted.
add_executable(segfill_calibrate_tests calibrate_command_test.cc)
target_link_libraries(segfill_calibrate_tests PRIVATE segfill_test_daemon segfill_engine
                      GTest::gtest_main segfill_warnings)
target_compile_definitions(segfill_calibrate_tests PRIVATE SEGFILL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(segfill_calibrate_tests PROPERTIES TIMEOUT 300)

# Repeated runs merged into one material (client/offline/run_statistics.h).
add_executable(segfill_run_statistics_tests run_statistics_test.cc)
target_link_libraries(segfill_run_statistics_tests PRIVATE segfill_figures GTest::gtest_main
                      segfill_warnings)
gtest_discover_tests(segfill_run_statistics_tests)

# The option parser every command shares (client/offline/cli.h).
add_executable(segfill_cli_args_tests args_test.cc)
target_link_libraries(segfill_cli_args_tests PRIVATE segfill_cli_args GTest::gtest_main
                      segfill_warnings)
gtest_discover_tests(segfill_cli_args_tests)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)  # the Python client (client/python) against a real segfilld
endif()

# The real `segfill trace summarize` on traces the engine writes (the
# engine tests' scenes).
add_executable(segfill_trace_cli_tests trace_cli_test.cc
               ${PROJECT_SOURCE_DIR}/tests/engine/test_scenes.cc)
target_include_directories(segfill_trace_cli_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine
                           ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(segfill_trace_cli_tests PRIVATE segfill_engine GTest::gtest_main
                      segfill_warnings)
target_compile_definitions(segfill_trace_cli_tests PRIVATE SEGFILL_BIN="$<TARGET_FILE:segfill>")
add_dependencies(segfill_trace_cli_tests segfill)
gtest_discover_tests(segfill_trace_cli_tests)
