# Test suites mirror the sources: engine/, engine/analysis/, server/, client/,
# plus validation/ (closed-form physics) and stability/ (hard cases).
include(GoogleTest)
foreach(dir engine engine/analysis server client validation stability)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
