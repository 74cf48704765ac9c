# The DEM engine and the segregation analysis: no gRPC, no SQLite.
add_subdirectory(analysis)

add_library(segfill_engine STATIC
    accuracy.cc
    admission.cc
    chute_packing.cc
    estimate.cc
    checkpoint.cc
    chunk_plan.cc
    contact_batch.cc
    contact_rebuild.cc
    energy_ledger.cc
    energy_measures.cc
    feed.cc
    force_stage.cc
    health.cc
    heap_reach.cc
    kick_drift.cc
    model.cc
    model_feed.cc
    neighbor_search.cc
    output.cc
    restitution.cc
    runner.cc
    scene_io.cc
    scene_schema.cc
    size_distribution.cc
    step.cc
    time_step.cc
    trace.cc
    validate.cc)
target_include_directories(segfill_engine PUBLIC ${PROJECT_SOURCE_DIR}/engine ${PROJECT_SOURCE_DIR})
target_link_libraries(segfill_engine
    PUBLIC segfill_proto segfill_analysis Eigen3::Eigen OpenMP::OpenMP_CXX
    PRIVATE segfill_warnings)
# The engine version (EngineVersion): the release and a hash of the engine's
# and the protocol's sources, regenerated at every build (engine_version.cmake)
set(SEGFILL_ENGINE_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/engine_version.h)
add_custom_target(segfill_engine_version
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DRELEASE=${PROJECT_VERSION}
            -DOUT=${SEGFILL_ENGINE_VERSION_HEADER} -P ${CMAKE_CURRENT_SOURCE_DIR}/engine_version.cmake
    BYPRODUCTS ${SEGFILL_ENGINE_VERSION_HEADER}
    COMMENT "Engine version from the sources")
add_dependencies(segfill_engine segfill_engine_version)
target_include_directories(segfill_engine PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# sqrt of a negative never reaches errno here: without errno std::sqrt is one
# instruction instead of a checked call (about 5 % of a step's instructions)
target_compile_options(segfill_engine PRIVATE -fno-math-errno)
# The contact law is vectorised over batches of contacts (contact_batch.cc):
# its selects compute both sides, which the compiler may do only when no
# floating-point operation is taken to trap (none is: no traps are enabled).
# No fused multiply-add contraction: the AVX2 and AVX-512 variants of the
# kernel then round exactly as the baseline one, and a run does not depend
# on the CPU (tests/engine/contact_batch_test.cc compares their bits). The
# kernel is compiled here only, so no caller builds it with other flags.
target_compile_options(segfill_engine PRIVATE -fno-trapping-math -ffp-contract=off)
