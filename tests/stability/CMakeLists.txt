# Hard cases where DEM codes are known to break, each with a pass criterion;
# see docs/validation.md.
add_executable(stability_tests
    hard_cases_test.cc
    ${PROJECT_SOURCE_DIR}/tests/engine/test_scenes.cc)
target_include_directories(stability_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine
                                                   ${PROJECT_SOURCE_DIR}/tests/validation)
target_link_libraries(stability_tests PRIVATE segfill_engine segfill_warnings GTest::gtest_main)
target_compile_definitions(stability_tests PRIVATE SEGFILL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(stability_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS stability)
