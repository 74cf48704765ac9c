# Validation against closed-form theory (Hertz, Hertz-Mindlin oblique impact
# limits, rolling) and the energy balance; see docs/validation.md.
add_executable(validation_tests
    energy_balance_test.cc
    impact_cycle_test.cc
    oblique_impact_test.cc
    normal_impact_test.cc
    rolling_test.cc
    ${PROJECT_SOURCE_DIR}/tests/engine/test_scenes.cc)
target_include_directories(validation_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine ${PROJECT_SOURCE_DIR}/tests/validation)
target_link_libraries(validation_tests PRIVATE segfill_engine segfill_warnings GTest::gtest_main)
target_compile_definitions(validation_tests PRIVATE SEGFILL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(validation_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS validation)
