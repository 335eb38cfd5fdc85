# lvi_qp_bench: PUMA560 straight-line QP sequences, solved by the LVI solver and (when installed,
# see setup_peers.sh) qpOASES (SQProblem hot start) and ProxQP (dense, warm start).
add_executable(lvi_qp_bench qp_bench.cc)
target_link_libraries(lvi_qp_bench PRIVATE lvi_qp lvi_model lvi_qp_test_support nlohmann_json::nlohmann_json lvi_warnings)
target_compile_definitions(lvi_qp_bench PRIVATE LVI_DEFAULT_URDF="${LVI_DEFAULT_URDF}")
# lvi_rows_bench: the Panda-sized QP with inequality rows (rows_bench.cc), vs qpOASES.
add_executable(lvi_rows_bench rows_bench.cc)
target_link_libraries(lvi_rows_bench PRIVATE lvi_qp CLI11::CLI11 nlohmann_json::nlohmann_json lvi_warnings)
find_package(qpOASES QUIET)
if(qpOASES_FOUND)
  foreach(t lvi_qp_bench lvi_rows_bench)
    target_include_directories(${t} SYSTEM PRIVATE ${qpOASES_INCLUDE_DIR})
    target_link_libraries(${t} PRIVATE ${qpOASES_LIBRARY})
    target_compile_definitions(${t} PRIVATE LVI_HAVE_QPOASES=1)
  endforeach()
  message(STATUS "lvi_qp_bench, lvi_rows_bench: qpOASES ${qpOASES_VERSION} found")
endif()
# ProxQP's dense solver is header-only. Its CMake config also requires cereal and simde
# (serialisation and the vectorized variant, both unused here), so take the headers directly.
find_path(LVI_PROXSUITE_INCLUDE proxsuite/proxqp/dense/dense.hpp)
if(LVI_PROXSUITE_INCLUDE)
  target_include_directories(lvi_qp_bench SYSTEM PRIVATE ${LVI_PROXSUITE_INCLUDE})
  target_compile_definitions(lvi_qp_bench PRIVATE LVI_HAVE_PROXSUITE=1)
  message(STATUS "lvi_qp_bench: proxsuite headers in ${LVI_PROXSUITE_INCLUDE}")
endif()
# lvi_pc_bench: the inversion-free projection method on generated QPs (docs/SOLVER.md).
add_executable(lvi_pc_bench pc_generated_bench.cc)
target_link_libraries(lvi_pc_bench PRIVATE lvi_qp lvi_qp_test_support lvi_warnings)
# lvi_kernel_bench: the KKT solve's dense kernels, hand-written vs Eigen LLT / ColPivHouseholderQR
# (docs/SOLVER.md, "Dense kernels"); heap use counted by the tests' malloc-level counter.
add_executable(lvi_kernel_bench kernel_bench.cc ${LVI_SOURCE_DIR}/tests/common/malloc_counter.cc)
target_link_libraries(lvi_kernel_bench PRIVATE lvi_qp nlohmann_json::nlohmann_json lvi_warnings)
