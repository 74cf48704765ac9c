# segfilld: `run` (one scene locally), `serve` (the gRPC daemon), `backup`.
# Layers: store (SQLite) <- core (queue, workers) <- service (gRPC) <- serve.
# SHA-256 of files and strings (OpenSSL EVP), shared with the CLI.
add_library(segfill_sha256 STATIC sha256.cc)
target_include_directories(segfill_sha256 PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(segfill_sha256 PRIVATE OpenSSL::Crypto segfill_warnings)

add_library(segfill_store STATIC artifacts.cc store.cc store_estimates.cc store_jobs.cc store_results.cc
            store_schema.cc store_slurm.cc store_web.cc)
target_include_directories(segfill_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(segfill_store PUBLIC segfill_grpc segfill_sha256 SQLite::SQLite3
                      PRIVATE segfill_warnings)

# The core and the service see the engine through EnginePort (engine_port.h);
# only segfill_engine_port and segfilld link the engine itself.
add_library(segfill_server_core STATIC auth.cc daemon_guard.cc grpc_status.cc job_estimates.cc
            job_artifacts.cc job_figures.cc job_manager.cc log.cc service.cc)
target_link_libraries(segfill_server_core PUBLIC segfill_store Threads::Threads
                      PRIVATE segfill_figures segfill_warnings)
target_compile_definitions(segfill_server_core PRIVATE SEGFILL_VERSION="${PROJECT_VERSION}")

# The web page (web.h): cpp-httplib (Debian's libcpp-httplib-dev, built with
# OpenSSL) over the core, with the figures of segfill report and the CLI's JSON.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
add_library(segfill_web STATIC web.cc web_assets.cc)
target_link_libraries(segfill_web PUBLIC segfill_server_core
                      PRIVATE segfill_figures segfill_results PkgConfig::HTTPLIB OpenSSL::SSL
                      segfill_warnings)

add_library(segfill_engine_port STATIC engine_port.cc)
target_link_libraries(segfill_engine_port PUBLIC segfill_server_core segfill_engine
                      PRIVATE segfill_warnings)

add_executable(segfilld segfilld_main.cc run_command.cc serve.cc config.cc)
target_link_libraries(segfilld PRIVATE segfill_engine_port segfill_engine segfill_cli_args segfill_web
                      gRPC::grpc++_reflection segfill_warnings)

# The executors that run `segfilld run` as a process (process_executor.h: a
# local child; slurm_executor.h: a Slurm job) and the runner's status file.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/gen/server)
add_library(segfill_runner_status STATIC runner_status.proto)
target_link_libraries(segfill_runner_status PUBLIC segfill_grpc)
target_include_directories(segfill_runner_status PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen)
protobuf_generate(TARGET segfill_runner_status LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/proto
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen/server)

add_library(segfill_slurm STATIC process_executor.cc runner_files.cc slurm.cc slurm_executor.cc
            subprocess.cc)
target_link_libraries(segfill_slurm PUBLIC segfill_server_core segfill_runner_status
                      PRIVATE segfill_warnings)
target_link_libraries(segfilld PRIVATE segfill_slurm)
