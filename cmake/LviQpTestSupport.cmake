# lvi_qp_test_support: the hard-QP generators (tests/qp/qp_generators.*), the independent judge
# (tests/qp/qp_judge.*) and the known-solution QPs (tests/qp/qp_test_util.*), compiled once and
# linked by the qp tests and the qp benchmarks. As header-only code they were compiled again in
# every test that included them (the generators alone cost a test source about as much as the
# rest of it: the Eigen decompositions they instantiate).
add_library(lvi_qp_test_support STATIC
  ${LVI_SOURCE_DIR}/tests/qp/qp_generators.cc
  ${LVI_SOURCE_DIR}/tests/qp/qp_judge.cc
  ${LVI_SOURCE_DIR}/tests/qp/qp_test_util.cc)
target_include_directories(lvi_qp_test_support PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_qp_test_support PUBLIC Eigen3::Eigen PRIVATE lvi_warnings)
# At -O1 in Release like the tests' own sources (tests/CMakeLists.txt), which compiled this code
# before; no allocation test measures it (QPs are built before the heap is forbidden).
target_compile_options(lvi_qp_test_support PRIVATE $<$<CONFIG:Release>:-O1>)
