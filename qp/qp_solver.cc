#include "qp/qp_solver.h"

namespace lvi::qp {

QpSolver::QpSolver(int n, int m, const Settings& settings) : QpSolver(n, m, 0, settings) {}

QpSolver::QpSolver(int n, int m, int r, const Settings& settings)
    : settings_(settings), solver_(MakeSolver(n, m, r, settings)) {}

}  // namespace lvi::qp
