// Compile-time proof that a translation unit is inversion-free: include this header LAST in
// the .cc file. It fails the build if any Eigen decomposition / linear-solver module was
// included before it, directly or through another header (<Eigen/Dense> pulls in all of them).
// Used by pc_solver.cc and lvi_network.cc; tests/qp/inversion_free_negative.cc includes
// <Eigen/Cholesky> first and ctest qp_inversion_free_guard_fires checks that this then fails.
// (No include guard on purpose: each inclusion re-checks.)
#if defined(EIGEN_CHOLESKY_MODULE_H) || defined(EIGEN_LU_MODULE_H) || defined(EIGEN_QR_MODULE_H) || \
    defined(EIGEN_SVD_MODULE_H) || defined(EIGEN_EIGENVALUES_MODULE_H) ||                          \
    defined(EIGEN_SPARSECHOLESKY_MODULE_H) || defined(EIGEN_SPARSELU_MODULE_H) ||                  \
    defined(EIGEN_SPARSEQR_MODULE_H) || defined(EIGEN_ITERATIVELINEARSOLVERS_MODULE_H) ||          \
    defined(EIGEN_CHOLMODSUPPORT_MODULE_H) || defined(EIGEN_HOUSEHOLDER_MODULE_H) ||               \
    defined(EIGEN_JACOBI_MODULE_H)
#error "lvi: inversion-free translation unit includes an Eigen decomposition module"
#endif
