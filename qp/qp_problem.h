#pragma once
// The unified QP of the paper (eqs. 23-25), with optional general inequality rows:
//   min 1/2 x'Wx + b'x   s.t.   J x = d,   xi_lower <= x <= xi_upper,   a_lower <= A x <= a_upper
// x is n joint accelerations (rad/s^2, acceleration-level schemes) or n joint
// velocities (rad/s, velocity-level schemes); J is m x n; A is r x n (r = 0 by default: the
// paper's QP). A row may be one-sided (a_lower = -inf or a_upper = +inf). docs/SOLVER.md,
// "Inequality rows", derives the LVI these rows give and how the solvers treat them.
// Storage is sized once (Resize) and reused every tick.

#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace lvi::qp {

// One type for both roles of the QP's data:
//   the QP itself (QpProblem, the name the solvers take it by): QpData(n, m, r) or Resize;
//     rows start unconstrained (a_lower = -inf, a_upper = +inf);
//   its time derivative along the motion, for the exact sensitivity xdot of the solution
//     (Solver::Solve(qp, dqp)): QpData::Derivative(n, m, r) or ResizeDerivative; every entry
//     starts at zero (W = dW/dt, b = db/dt, J = dJ/dt = Jdot, d = dd/dt, xi_lower/xi_upper =
//     dxi-+/dt, A = dA/dt, a_lower/a_upper = da-+/dt). A derivative's rows may be left empty
//     (0 rows) for a QP with rows: they count as zero (rows fixed in time); entries of infinite
//     bounds are ignored.
struct QpData {
  enum class Role { kProblem, kDerivative };
  QpData() = default;
  QpData(int n, int m, int r = 0, Role role = Role::kProblem) { Resize(n, m, r, role); }
  static QpData Derivative(int n, int m, int r = 0) { return QpData(n, m, r, Role::kDerivative); }
  void Resize(int n, int m, int r = 0, Role role = Role::kProblem) {
    W.setZero(n, n);
    b.setZero(n);
    J.setZero(m, n);
    d.setZero(m);
    xi_lower.setZero(n);
    xi_upper.setZero(n);
    A.setZero(r, n);
    const double open = role == Role::kProblem ? std::numeric_limits<double>::infinity() : 0.0;
    a_lower.setConstant(r, -open);
    a_upper.setConstant(r, open);
  }
  void ResizeDerivative(int n, int m, int r = 0) { Resize(n, m, r, Role::kDerivative); }
  int n() const { return static_cast<int>(b.size()); }
  int m() const { return static_cast<int>(d.size()); }
  int r() const { return static_cast<int>(a_lower.size()); }

  Eigen::MatrixXd W;         // n x n, symmetric positive semidefinite
  Eigen::VectorXd b;         // n
  Eigen::MatrixXd J;         // m x n
  Eigen::VectorXd d;         // m
  Eigen::VectorXd xi_lower;  // n  (eq. 14 or 22)
  Eigen::VectorXd xi_upper;  // n
  Eigen::MatrixXd A;         // r x n  inequality rows (empty: none)
  Eigen::VectorXd a_lower;   // r      (-inf allowed: no lower side)
  Eigen::VectorXd a_upper;   // r      (+inf allowed: no upper side)
};

// The QP role's name (every solver's Solve(qp) takes one); the same type as a derivative.
using QpProblem = QpData;

// The input check every solver applies before it iterates (LviSolver, PcSolver, LviNetwork):
// sizes (n, m); W, b, J, d finite; W's diagonal >= 0 (W positive semidefinite is assumed, its
// diagonal is checked); bounds not NaN, xi_lower != +inf and xi_upper != -inf (an infinite bound
// on its own side is allowed). Rows: exactly r of them (r = 0: A has no rows, a_lower and
// a_upper are empty), A finite, a_lower/a_upper not NaN, a_lower != +inf, a_upper != -inf
// (a_lower > a_upper is allowed here: the solvers report it as infeasible). Heap-free.
inline bool QpInputOk(const QpProblem& qp, int n, int m, int r = 0) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (qp.W.rows() != n || qp.W.cols() != n || qp.b.size() != n || qp.J.rows() != m ||
      qp.J.cols() != n || qp.d.size() != m || qp.xi_lower.size() != n || qp.xi_upper.size() != n)
    return false;
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(qp.b[i]) || std::isnan(qp.xi_lower[i]) || std::isnan(qp.xi_upper[i]) ||
        qp.xi_lower[i] == kInf || qp.xi_upper[i] == -kInf)
      return false;
    for (int j = 0; j < n; ++j)
      if (!std::isfinite(qp.W(i, j))) return false;
    if (!(qp.W(i, i) >= 0.0)) return false;
  }
  for (int k = 0; k < m; ++k) {
    if (!std::isfinite(qp.d[k])) return false;
    for (int j = 0; j < n; ++j)
      if (!std::isfinite(qp.J(k, j))) return false;
  }
  if (qp.A.rows() != r || qp.a_lower.size() != r || qp.a_upper.size() != r) return false;
  if (r > 0 && qp.A.cols() != n) return false;
  for (int k = 0; k < r; ++k) {
    if (std::isnan(qp.a_lower[k]) || std::isnan(qp.a_upper[k]) || qp.a_lower[k] == kInf ||
        qp.a_upper[k] == -kInf)
      return false;
    for (int j = 0; j < n; ++j)
      if (!std::isfinite(qp.A(k, j))) return false;
  }
  return true;
}

// The Jacobi scaling every solver runs in (LviSolver, PcSolver, LviNetwork; one definition):
// x = D xs with D = diag(W)^-1/2 (D_i = 1 where W_ii = 0, semidefinite W; so the scaled W has a unit diagonal and the box stays a box),
// and each row k of J D scaled by R_k to unit norm (R_k = 1 for a zero row). enabled = false:
// D = R = 1. dscale has n entries, rscale m; heap-free. Assumes QpInputOk(qp).
inline void JacobiScaling(const QpProblem& qp, bool enabled, double* dscale, double* rscale) {
  const int n = qp.n(), m = qp.m();
  // (W_ii = 1, e.g. W = I: D_i = 1 / sqrt(1) = 1 exactly, without the square root and division.)
  for (int i = 0; i < n; ++i)
    dscale[i] = enabled && qp.W(i, i) > 0.0 && qp.W(i, i) != 1.0 ? 1.0 / std::sqrt(qp.W(i, i)) : 1.0;
  for (int k = 0; k < m; ++k) {
    double s = 0.0;
    for (int j = 0; j < n; ++j) {
      const double v = qp.J(k, j) * dscale[j];
      s += v * v;
    }
    rscale[k] = (enabled && s > 0.0) ? 1.0 / std::sqrt(s) : 1.0;
  }
}

}  // namespace lvi::qp
