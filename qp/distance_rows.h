#pragma once
// Inequality rows that keep a point of the arm outside a sphere (the obstacle scenario), for
// QpProblem::A / a_lower / a_upper (one row per point and sphere; a_upper = +inf).
//
// A point p_i(theta) with translational Jacobian J_i (3 x n), a sphere (centre c, radius R)
// and a margin:
//   distance   d   = |p - c| - R - margin          (m; the row keeps d >= 0 in the limit)
//   normal     n   = (p - c) / |p - c|              (unit; e_z when |p - c| = 0)
//   rate       dd  = n' pdot = n' J thetadot        (d |p - c| / dt = n' pdot)
//   second     ddd = n' pddot + |(I - n n') pdot|^2 / |p - c|,   pddot = J thetaddot + Jdot thetadot
// Velocity level (x = thetadot):      n' J x >= -k d             (the distance may shrink at most
//   at the rate k d: d(t) >= d(0) exp(-k t) > 0, never crossing the margin).
// Acceleration level (x = thetaddot): n' J x >= -k1 dd - k2 d - n' Jdot thetadot, i.e.
//   n' pddot >= -k1 dd - k2 d. Since ddd = n' pddot + (a square) >= n' pddot, this gives
//   ddd + k1 dd + k2 d >= 0. With k1^2 >= 4 k2 (critically or over-damped) the impulse
//   response of that operator is >= 0, so d(t) >= e(t), e the free response from (d, dd);
//   e stays >= 0 from d >= 0 and dd >= -s d, s the slower root (docs/SOLVER.md, "Distance rows").
//   The curvature term is dropped on purpose: it is >= 0, so the row is conservative (never
//   weaker than the exact ddd form) and linear in x.
// Pure, heap-free (writes into the caller's row).

#include <Eigen/Core>

namespace lvi::qp {

// A row of QpProblem::A (column-major: strided) or any row vector.
using RowRef = Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>>;

struct Sphere {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // m, base frame
  double radius = 0.0;                               // m
};

struct DistanceTerms {
  double distance = 0.0;  // d, m
  double rate = 0.0;      // dd = n' J thetadot, m/s
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

// d, n and dd (thetadot may be empty: dd = 0).
DistanceTerms Distance(const Eigen::Vector3d& p, const Eigen::MatrixXd& J,
                       const Eigen::VectorXd& thetadot, const Sphere& sphere, double margin);

// Velocity-level row: a = n' J (size n, written into `a`), returns the lower bound -k d.
double VelocityDistanceRow(const Eigen::Vector3d& p, const Eigen::MatrixXd& J,
                           const Sphere& sphere, double margin, double k,
                           RowRef a);

// Acceleration-level row: a = n' J, returns -k1 dd - k2 d - n' Jdot_qd (Jdot_qd = Jdot thetadot,
// m/s^2, as model::Data::Jdot_qd).
double AccelerationDistanceRow(const Eigen::Vector3d& p, const Eigen::MatrixXd& J,
                               const Eigen::Vector3d& Jdot_qd, const Eigen::VectorXd& thetadot,
                               const Sphere& sphere, double margin, double k1, double k2,
                               RowRef a);

}  // namespace lvi::qp
