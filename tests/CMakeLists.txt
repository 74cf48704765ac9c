# Test suites mirror the sources: engine/, engine/analysis/, server/, client/,
# plus validation/ (closed-form physics), stability/ (hard cases) and slurm/
# (the slurm executor on a real single-node cluster) and web/ (the web page
# in a real browser).
include(GoogleTest)
foreach(dir engine engine/analysis server client validation stability slurm web)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
