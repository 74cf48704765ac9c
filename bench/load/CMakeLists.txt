# Load benchmark of segfilld: submit latency, ListJobs time and the web page's
# answers with 10,000 jobs in the database. Run: bench_load [--jobs N]
add_executable(bench_load load_bench.cc)
target_link_libraries(bench_load PRIVATE segfill_grpc PkgConfig::HTTPLIB segfill_warnings)
target_compile_definitions(bench_load PRIVATE SEGFILLD_PATH="$<TARGET_FILE:segfilld>")
add_dependencies(bench_load segfilld)
