// Must NOT compile: a decomposition module included before the inversion-free guard.
// Built only by ctest qp_inversion_free_guard_fires, which expects the guard's #error.
#include <Eigen/Cholesky>

#include "qp/inversion_free_check.h"

int main() { return 0; }
