cmake_minimum_required(VERSION 3.25)
project(segfill VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(SEGFILL_WERROR "Treat warnings as errors" OFF)
option(SEGFILL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SEGFILL_BUILD_BENCH "Build the benchmarks" ON)
option(SEGFILL_NATIVE "Optimise for this CPU (-march=native)" OFF)

find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)  # libcrypto: SHA-256
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)
find_package(CLI11 CONFIG REQUIRED)  # header-only flag parsing (libcli11-dev)

# Warnings for our own targets only (generated protobuf code is exempt).
add_library(segfill_warnings INTERFACE)
target_compile_options(segfill_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wunused
                       -Woverloaded-virtual)
if(SEGFILL_WERROR)
  target_compile_options(segfill_warnings INTERFACE -Werror)
endif()
if(SEGFILL_NATIVE)
  add_compile_options(-march=native)
endif()

add_subdirectory(proto)
add_subdirectory(engine)
add_subdirectory(server)
add_subdirectory(client)
if(SEGFILL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SEGFILL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
