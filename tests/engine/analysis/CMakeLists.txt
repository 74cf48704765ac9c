# Tests of the segregation analysis (hand-computed beds), the angle of
# repose (synthetic heaps), the bed readers,
# the --json shape and the real `segfill analyze` / `segfill report` binary.
add_executable(test_analysis
    bed_readers_test.cc
    json_report_test.cc
    line_fit_test.cc
    repose_angle_test.cc
    segregation_test.cc)
target_link_libraries(test_analysis PRIVATE segfill_analysis segfill_warnings GTest::gtest_main)
gtest_discover_tests(test_analysis)

add_executable(test_analysis_cli cli_test.cc)
target_include_directories(test_analysis_cli PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # command_line.h
target_link_libraries(test_analysis_cli PRIVATE segfill_cli_offline segfill_warnings GTest::gtest_main)
target_compile_definitions(test_analysis_cli PRIVATE SEGFILL_BIN="$<TARGET_FILE:segfill>")
add_dependencies(test_analysis_cli segfill)
gtest_discover_tests(test_analysis_cli)
