#pragma once
// The unified QP of the paper (eqs. 23-25):
//   min 1/2 x'Wx + b'x   s.t.   J x = d,   xi_lower <= x <= xi_upper
// x is n joint accelerations (rad/s^2, acceleration-level schemes) or n joint
// velocities (rad/s, velocity-level schemes); J is m x n.
// Storage is sized once (Resize) and reused every tick.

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

}  // namespace lvi::qp
