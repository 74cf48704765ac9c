# segfill: the CLI. Offline commands (analyze, report) in offline/, service
# commands (submit, watch, ...) in service/; main.cc only dispatches.
add_subdirectory(offline)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/service/CMakeLists.txt)
  add_subdirectory(service)
endif()

add_executable(segfill main.cc)
target_link_libraries(segfill PRIVATE segfill_cli_offline segfill_warnings)
if(TARGET segfill_cli_service)
  target_link_libraries(segfill PRIVATE segfill_cli_service)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)  # Python stubs for client/python (segfill_client)
endif()
