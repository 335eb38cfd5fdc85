# lvi_qp: the unified QP of the schemes (schemes.*), the discrete-time LVI solver (lvi_solver.*),
# the inversion-free projection method (pc_solver.*), the network (lvi_network.*), and the
# controller's method switch (qp_solver.*).
add_library(lvi_qp lvi_solver.cc schemes.cc pc_solver.cc lvi_network.cc qp_solver.cc)
target_include_directories(lvi_qp PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_qp PUBLIC Eigen3::Eigen lvi_model PRIVATE lvi_warnings)
