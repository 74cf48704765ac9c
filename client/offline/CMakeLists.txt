# Offline commands (no server): segfill analyze, segfill report; plus the
# option parser and exit codes every command shares (cli.h).
add_library(segfill_cli_offline STATIC
    analysis_options.cc
    analyze.cc
    cli.cc
    report.cc
    report_figures.cc
    svg.cc)
target_include_directories(segfill_cli_offline PUBLIC ${PROJECT_SOURCE_DIR}/client)
target_link_libraries(segfill_cli_offline PUBLIC segfill_analysis PRIVATE segfill_warnings)
