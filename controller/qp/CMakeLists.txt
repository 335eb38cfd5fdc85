# lvi_qp: the unified QP of the schemes (schemes.*) and the discrete-time LVI solver.
add_library(lvi_qp lvi_solver.cc schemes.cc)
target_include_directories(lvi_qp PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_qp PUBLIC Eigen3::Eigen lvi_model PRIVATE lvi_warnings)
