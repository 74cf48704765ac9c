# The option parser (CLI11) and exit codes every command of segfill and
# segfilld shares (cli.h).
add_library(segfill_cli_args STATIC cli.cc)
target_include_directories(segfill_cli_args PUBLIC ${PROJECT_SOURCE_DIR}/client
                           PRIVATE ${PROJECT_SOURCE_DIR})  # engine/edit_distance.h
target_link_libraries(segfill_cli_args PRIVATE CLI11::CLI11 segfill_warnings)

# The paper's figures as SVG (report_figures.h, svg.h): one copy that
# segfill report and segfilld's web page (server/web.cc) both link.
add_library(segfill_figures STATIC report_figures.cc run_statistics.cc svg.cc)
target_include_directories(segfill_figures PUBLIC ${PROJECT_SOURCE_DIR}/client)
target_link_libraries(segfill_figures PUBLIC segfill_analysis PRIVATE segfill_warnings)

# Offline commands (no server): segfill analyze, segfill report, segfill trace.
add_library(segfill_cli_offline STATIC
    analysis_options.cc
    analyze.cc
    calibration_figure.cc
    calibration_search.cc
    report.cc
    trace.cc)
target_include_directories(segfill_cli_offline PUBLIC ${PROJECT_SOURCE_DIR}/client)
target_link_libraries(segfill_cli_offline PUBLIC segfill_cli_args segfill_analysis segfill_figures
                      PRIVATE segfill_warnings)
