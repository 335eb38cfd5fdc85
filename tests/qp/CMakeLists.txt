lvi_add_gtest(lvi_solver_test SOURCES lvi_solver_test.cc LIBS lvi_qp lvi_qp_test_support)
lvi_add_gtest(lvi_solver_hard_test SOURCES lvi_solver_hard_test.cc LIBS lvi_qp lvi_qp_test_support)
lvi_add_alloc_gtest(lvi_solver_alloc_test SOURCES lvi_solver_alloc_test.cc LIBS lvi_qp lvi_qp_test_support)
lvi_add_gtest(schemes_test SOURCES schemes_test.cc LIBS lvi_qp lvi_model)
lvi_add_alloc_gtest(pc_solver_test SOURCES pc_solver_test.cc LIBS lvi_qp lvi_qp_test_support)
lvi_add_gtest(lvi_network_test SOURCES lvi_network_test.cc LIBS lvi_qp lvi_qp_test_support)
# Negative compile test of qp/inversion_free_check.h: a translation unit that
# includes <Eigen/Cholesky> before the guard must fail with the guard's message.
add_executable(qp_inversion_free_negative EXCLUDE_FROM_ALL inversion_free_negative.cc)
target_link_libraries(qp_inversion_free_negative PRIVATE Eigen3::Eigen)
target_include_directories(qp_inversion_free_negative PRIVATE ${LVI_SOURCE_DIR})
add_test(NAME qp_inversion_free_guard_fires
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target qp_inversion_free_negative)
set_tests_properties(qp_inversion_free_guard_fires PROPERTIES
  PASS_REGULAR_EXPRESSION "lvi: inversion-free translation unit includes an Eigen decomposition module"
  TIMEOUT 120)
lvi_add_gtest(lvi_qp_cli_test SOURCES lvi_qp_cli_test.cc LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(lvi_qp_cli_test PRIVATE LVI_QP_BIN="$<TARGET_FILE:lvi_qp_tool>")
add_dependencies(lvi_qp_cli_test lvi_qp_tool)
lvi_add_gtest(inequality_rows_test SOURCES inequality_rows_test.cc LIBS lvi_qp lvi_qp_test_support)
lvi_add_gtest(torque_distance_rows_test SOURCES torque_distance_rows_test.cc LIBS lvi_qp lvi_model)
# The projection method's Farkas infeasibility test on generated infeasible and feasible QPs.
lvi_add_gtest(pc_infeasible_test SOURCES pc_infeasible_test.cc LIBS lvi_qp lvi_qp_test_support)
lvi_add_gtest(qp_property_test SOURCES qp_property_test.cc LIBS lvi_qp lvi_qp_test_support)
# The projection method's infeasibility certificate with one-sided rows; the one status rule.
lvi_add_gtest(projection_rows_infeasible_test SOURCES projection_rows_infeasible_test.cc LIBS lvi_qp)
# The projection method's Anderson acceleration on badly conditioned QPs (known solutions).
lvi_add_gtest(projection_anderson_test SOURCES projection_anderson_test.cc LIBS lvi_qp lvi_qp_test_support)
# The compile-time-size kernel paths against the runtime-size path (padded QPs), and AllFinite.
lvi_add_gtest(fixed_size_kernels_test SOURCES fixed_size_kernels_test.cc LIBS lvi_qp lvi_qp_test_support)
# The projection method's per-tick iteration budget in the soft task (capped ticks relaxed);
# heap calls counted at malloc level.
lvi_add_alloc_gtest(projection_budget_test SOURCES projection_budget_test.cc LIBS lvi_qp lvi_qp_test_support)
# The diagonal-W KKT kernels against the general ones (bits) and in whole solves (-0 pattern).
lvi_add_gtest(diagonal_kernels_test SOURCES diagonal_kernels_test.cc LIBS lvi_qp lvi_qp_test_support)
