# lvi_qp: the unified QP of the schemes (schemes.*), the discrete-time LVI solver (lvi_solver.*),
# the inversion-free projection method (pc_solver.*), the network (lvi_network.*), the
# one class per method (solver.h: active_set_solver, projection_solver, network_solver), the
# controller's facade (qp_solver.*), and the soft-task relaxation on top (soft_task.*).
add_library(lvi_qp status.cc certificate.cc solver.cc active_set_solver.cc lvi_solver.cc row_lift.cc distance_rows.cc schemes.cc pc_solver.cc lvi_network.cc qp_solver.cc soft_task.cc)
target_include_directories(lvi_qp PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_qp PUBLIC Eigen3::Eigen lvi_model PRIVATE lvi_warnings)
