# Command-line tools, one folder each.
foreach(tool lvi_model lvi_qp lvi_sim logger fault keygen)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}/CMakeLists.txt)
    add_subdirectory(${tool})
  endif()
endforeach()
