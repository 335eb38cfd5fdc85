#pragma once
// The end-effector task: a straight-line Cartesian path with a smooth rest-to-rest profile.
//
//   r_d(t)  = start + u s(t),                u = delta / |delta|, L = |delta|
//   s(t)    = L (t/T - sin(2 pi t/T) / (2 pi))            (docs/PUMA560.md, "a feasible version")
//   s'(t)   = (L/T) (1 - cos(2 pi t/T))
//   s''(t)  = (2 pi L / T^2) sin(2 pi t/T)
//
// Units: m, s, base frame. For t <= 0 the reference is the start at rest; for t >= T it is
// the end point at rest (the "hold" phase). Speed and acceleration are zero at both ends, so
// the reference starts and stops at rest. Evaluation allocates nothing.
//
// Errors: the constructor throws std::invalid_argument on a non-finite start/delta or a
// duration that is not a finite positive number ("duration must be > 0 s, got -1").

#include <Eigen/Core>

#include "controller/qp/schemes.h"

namespace lvi::control {

// Reference position, velocity and acceleration at one instant (m, m/s, m/s^2): the schemes'
// qp::TaskReference (r, rd, rdd; defined once in controller/qp/schemes.h) plus the path coordinate.
struct TaskReference : qp::TaskReference {
  double s = 0.0, sd = 0.0, sdd = 0.0;  // path coordinate and its derivatives
};

class LineTask {
 public:
  LineTask() = default;  // a zero-length task of 1 s at the origin
  LineTask(const Eigen::Vector3d& start, const Eigen::Vector3d& delta, double duration);

  // The reference at task time t (s). Any finite t is valid; a non-finite t gives the start.
  TaskReference At(double t) const;

  const Eigen::Vector3d& start() const { return start_; }
  Eigen::Vector3d end() const { return start_ + delta_; }
  const Eigen::Vector3d& delta() const { return delta_; }
  double length() const { return length_; }      // L = |delta|, m
  double duration() const { return duration_; }  // T, s

 private:
  Eigen::Vector3d start_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d delta_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d unit_ = Eigen::Vector3d::Zero();  // delta / L (zero for L = 0)
  double length_ = 0.0;
  double duration_ = 1.0;
};

}  // namespace lvi::control
