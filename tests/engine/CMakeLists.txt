# Engine tests, one file per engine source; small scenes are inline JSON.
set(SEGFILL_ENGINE_TESTS
    accuracy_preset_test.cc
    admission_test.cc
    block_queues_test.cc
    chute_packing_test.cc
    contact_batch_test.cc
    checkpoint_test.cc
    contact_laws_test.cc
    contact_rebuild_test.cc
    estimate_test.cc
    feed_test.cc
    force_stage_test.cc
    health_test.cc
    heap_reach_test.cc
    impact_cycle_test.cc
    impact_test.cc
    neighbor_search_test.cc
    output_test.cc
    refill_test.cc
    restitution_test.cc
    runner_test.cc
    scene_fuzz_test.cc
    scene_schema_test.cc
    size_distribution_test.cc
    step_test.cc
    time_step_test.cc
    trace_test.cc
    validate_test.cc)
# output and runner tests read the VTK files with a real XML parser (expat)
find_package(EXPAT REQUIRED)
add_executable(engine_tests ${SEGFILL_ENGINE_TESTS} pile.cc test_scenes.cc vtk_xml.cc)
target_link_libraries(engine_tests PRIVATE segfill_engine segfill_warnings GTest::gtest_main
                                           EXPAT::EXPAT)
target_compile_definitions(engine_tests PRIVATE SEGFILL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS engine)
