lvi_add_gtest(lvi_solver_test SOURCES lvi_solver_test.cc LIBS lvi_qp)
