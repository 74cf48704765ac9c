# Results as JSON (proto_json.h) and their mean ± sd over groups
# (group_stats.h): shared by the CLI and segfilld's web page.
add_library(segfill_results STATIC group_stats.cc proto_json.cc)
target_include_directories(segfill_results PUBLIC ${PROJECT_SOURCE_DIR}/client ${PROJECT_SOURCE_DIR})
target_link_libraries(segfill_results PUBLIC segfill_grpc segfill_analysis segfill_figures PRIVATE segfill_warnings)

# The calibration test's scene, built into segfill calibrate as its default.
set(SEGFILL_CALIBRATION_SCENE ${PROJECT_SOURCE_DIR}/scenes/calibration-heap.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SEGFILL_CALIBRATION_SCENE})
file(READ ${SEGFILL_CALIBRATION_SCENE} SEGFILL_CALIBRATION_SCENE_JSON)
configure_file(calibration_scene.cc.in ${CMAKE_CURRENT_BINARY_DIR}/calibration_scene.cc @ONLY)

# The service commands of segfill (submit, watch, status, list, result,
# cancel, sweep, calibrate): a thin gRPC client of segfilld. client/main.cc
# dispatches.
add_library(segfill_cli_service STATIC
    ${CMAKE_CURRENT_BINARY_DIR}/calibration_scene.cc
    calibrate.cc
    client_info.cc
    connection.cc
    estimate.cc
    job_files.cc
    job_wait.cc
    jobs.cc
    present.cc
    records.cc
    remote_inputs.cc
    scene_input.cc
    scene_paths.cc
    submit.cc
    sweep.cc
    table.cc)
target_include_directories(segfill_cli_service PUBLIC ${PROJECT_SOURCE_DIR}/client ${PROJECT_SOURCE_DIR})
target_link_libraries(segfill_cli_service
    PUBLIC segfill_cli_offline segfill_results segfill_grpc
    PRIVATE segfill_engine segfill_sha256 segfill_warnings)
