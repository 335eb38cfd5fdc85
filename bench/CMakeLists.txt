# Benchmarks (Google Benchmark or small JSON-printing harnesses). Never run by ctest.
foreach(area model qp plant loop auth)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
