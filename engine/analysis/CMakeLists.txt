# The segregation analysis (the paper's Section 3), the angle of repose
# (docs/calibration.md) and the bed readers:
# pure functions of a bed, used by the runner and by `segfill analyze/report`;
# the contact traces' summary (`segfill trace summarize`).
add_library(segfill_analysis STATIC
    bed_readers.cc
    json_report.cc
    line_fit.cc
    repose_angle.cc
    segregation.cc
    trace_summary.cc)
target_include_directories(segfill_analysis PUBLIC ${PROJECT_SOURCE_DIR}/engine ${PROJECT_SOURCE_DIR})
target_link_libraries(segfill_analysis PUBLIC segfill_proto PRIVATE segfill_warnings)
