# Benchmarks (Google Benchmark or small JSON-printing harnesses). Never run by ctest.
foreach(area model qp plant loop auth)
  add_subdirectory(${area})
endforeach()
