# Server tests: unit tests of the store, auth and core (a scripted engine),
# and integration tests that start the real segfilld.
add_library(segfill_test_daemon STATIC daemon_harness.cc)
target_include_directories(segfill_test_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(segfill_test_daemon PUBLIC segfill_grpc PRIVATE segfill_engine segfill_warnings)
target_compile_definitions(segfill_test_daemon PUBLIC
    SEGFILLD_PATH="$<TARGET_FILE:segfilld>" SEGFILL_CLI_PATH="$<TARGET_FILE:segfill>")
add_dependencies(segfill_test_daemon segfilld segfill)

add_executable(segfill_server_unit_tests store_test.cc auth_test.cc job_manager_test.cc
               sha256_test.cc daemon_guard_test.cc loopback_test.cc artifacts_test.cc
               store_web_test.cc)
target_link_libraries(segfill_server_unit_tests PRIVATE segfill_server_core GTest::gtest_main
                      segfill_warnings)
gtest_discover_tests(segfill_server_unit_tests PROPERTIES TIMEOUT 60)

add_executable(segfill_server_integration_tests daemon_test.cc estimate_daemon_test.cc
               admission_corpus_test.cc flags_test.cc process_executor_test.cc)
target_link_libraries(segfill_server_integration_tests PRIVATE segfill_test_daemon
                      segfill_server_core segfill_health_grpc GTest::gtest_main segfill_warnings)
target_compile_definitions(segfill_server_integration_tests PRIVATE
                           SEGFILL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(segfill_server_integration_tests PROPERTIES TIMEOUT 300)
