#pragma once
// The unified QP of the paper (eqs. 23-25):
//   min 1/2 x'Wx + b'x   s.t.   J x = d,   xi_lower <= x <= xi_upper
// x is n joint accelerations (rad/s^2, acceleration-level schemes) or n joint
// velocities (rad/s, velocity-level schemes); J is m x n.
// Storage is sized once (Resize) and reused every tick.

#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace lvi::qp {

struct QpProblem {
  QpProblem() = default;
  QpProblem(int n, int m) { Resize(n, m); }
  void Resize(int n, int m) {
    W.setZero(n, n);
    b.setZero(n);
    J.setZero(m, n);
    d.setZero(m);
    xi_lower.setZero(n);
    xi_upper.setZero(n);
  }
  int n() const { return static_cast<int>(b.size()); }
  int m() const { return static_cast<int>(d.size()); }

  Eigen::MatrixXd W;         // n x n, symmetric positive definite
  Eigen::VectorXd b;         // n
  Eigen::MatrixXd J;         // m x n
  Eigen::VectorXd d;         // m
  Eigen::VectorXd xi_lower;  // n  (eq. 14 or 22)
  Eigen::VectorXd xi_upper;  // n
};

// The input check every solver applies before it iterates (LviSolver, PcSolver, LviNetwork):
// sizes (n, m); W, b, J, d finite; W's diagonal positive (W positive definite is assumed, its
// diagonal is checked); bounds not NaN, xi_lower != +inf and xi_upper != -inf (an infinite bound
// on its own side is allowed). Heap-free.
inline bool QpInputOk(const QpProblem& qp, int n, int m) {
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
    if (!(qp.W(i, i) > 0.0)) return false;
  }
  for (int k = 0; k < m; ++k) {
    if (!std::isfinite(qp.d[k])) return false;
    for (int j = 0; j < n; ++j)
      if (!std::isfinite(qp.J(k, j))) return false;
  }
  return true;
}

// The Jacobi scaling every solver runs in (LviSolver, PcSolver, LviNetwork; one definition):
// x = D xs with D = diag(W)^-1/2 (so the scaled W has a unit diagonal and the box stays a box),
// and each row k of J D scaled by R_k to unit norm (R_k = 1 for a zero row). enabled = false:
// D = R = 1. dscale has n entries, rscale m; heap-free. Assumes QpInputOk(qp).
inline void JacobiScaling(const QpProblem& qp, bool enabled, double* dscale, double* rscale) {
  const int n = qp.n(), m = qp.m();
  for (int i = 0; i < n; ++i) dscale[i] = enabled ? 1.0 / std::sqrt(qp.W(i, i)) : 1.0;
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
