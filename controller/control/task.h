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

#include <string>

#include <Eigen/Core>

#include "qp/schemes.h"
#include "model/arm_model.h"

namespace lvi::control {

// What the task constrains ([task] type in a scenario): the frame's position (3 rows, the
// paper's task), its orientation (3 rows) or both (6 rows: position rows, then orientation).
enum class TaskType { kPosition, kOrientation, kPose };
const char* ToString(TaskType type);  // "position", "orientation", "pose"
// Throws std::invalid_argument("unknown task type 'x'; expected position, orientation or pose").
TaskType ParseTaskType(const std::string& name);
int TaskRows(TaskType type);  // m: 3, 3, 6

// SO(3) maps. Exp: rotation vector (rad, axis * angle) -> rotation matrix (Rodrigues).
// Log: rotation matrix -> rotation vector with angle in [0, pi] (stable near 0 and near pi).
Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& w);
Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R);
// Orientation error on SO(3) in the base frame: e_o = Log(R_d R^T), the rotation vector that
// turns R into R_d (R_d = Exp(e_o) R). Not a difference of Euler angles. For small errors
// de_o/dt = w_d - w (w = J_w qd), which is what the feedback uses.
Eigen::Vector3d OrientationError(const Eigen::Matrix3d& R_d, const Eigen::Matrix3d& R);

// Reference position, velocity and acceleration at one instant (m, m/s, m/s^2): the schemes'
// qp::TaskReference (r, rd, rdd; defined once in qp/schemes.h) plus the path coordinate.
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

// Orientation reference at one instant: R_d, its angular velocity and acceleration (base frame,
// rad/s, rad/s^2).
struct OrientationReference {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  Eigen::Vector3d wd = Eigen::Vector3d::Zero();
};

// A rest-to-rest rotation about a fixed base-frame axis (a slerp from start to
// Exp(rotation) start) with the same profile as LineTask:
//   R_d(t) = Exp(u phi(t)) start,  phi(t) = theta (t/T - sin(2 pi t/T) / (2 pi)),  theta = |rotation|
// rotation = 0 (the default) is a constant orientation. Evaluation allocates nothing.
// Throws std::invalid_argument on a non-finite or non-orthonormal start, a non-finite rotation
// or a duration that is not a finite positive number.
class OrientationTask {
 public:
  OrientationTask() = default;
  OrientationTask(const Eigen::Matrix3d& start, const Eigen::Vector3d& rotation, double duration);
  OrientationReference At(double t) const;
  const Eigen::Matrix3d& start() const { return start_; }

 private:
  Eigen::Matrix3d start_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d unit_ = Eigen::Vector3d::Zero();
  double angle_ = 0.0;
  double duration_ = 1.0;
};

// The m task rows of the QP (J x = d) for a task of `type` from the model terms in `data`
// (ComputeAll at q, qd: p, J, Jdot_qd, R, J_pose, Jdot_qd_pose), written into J (m x n) and
// d (m), already sized. Position rows exactly as qp::BuildQp writes them; orientation rows
// with e_o = OrientationError(R_d, R) and w = J_w qd:
//   acceleration level: d_o = wd_d + kd (w_d - w) + kp e_o - Jdot_w qd
//   velocity level:     d_o = w_d + kp e_o
// Allocation-free.
void FillTaskRows(TaskType type, bool velocity_level, double kp, double kd,
                  const model::Data& data, const Eigen::VectorXd& qd, const TaskReference& pos,
                  const OrientationReference& rot, Eigen::MatrixXd& J, Eigen::VectorXd& d);
// Velocity level, the rows' time derivatives for the solution's sensitivity (qp::QpData):
// dJ = Jdot (m x n, from model::PoseJacobianDerivative's 6 x n Jdot_pose) and
//   dd_p = rdd_d + kp (rd_d - J_v qd),  dd_o = wd_d + kp (w_d - J_w qd).
void FillTaskRowsDerivative(TaskType type, double kp, const model::Data& data,
                            const Eigen::MatrixXd& Jdot_pose, const Eigen::VectorXd& qd,
                            const TaskReference& pos, const OrientationReference& rot,
                            Eigen::MatrixXd& dJ, Eigen::VectorXd& dd);

}  // namespace lvi::control
