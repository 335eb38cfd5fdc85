#pragma once
// The scenario's [obstacle] as QP rows: one distance row per listed point (qp::distance_rows.h),
// velocity level (x = qd: n'J x >= -k d) or acceleration level (x = qdd: n'J x >= -k1 dd - k2 d
// - n' Jdot qd). The point positions and Jacobians come from the model's frames
// (model::ComputeKinematics on a scratch Data of this object's own); Jdot qd by a central
// difference of J along qd, (J(q + h qd) - J(q - h qd)) qd / 2h, h = 1e-6 s. Pure code, no allocation in Build/Clearance after construction.

#include <vector>

#include <Eigen/Core>

#include "controller/control/scenario.h"
#include "qp/distance_rows.h"
#include "qp/qp_problem.h"
#include "model/arm_model.h"

namespace lvi::control {

class ObstacleRows {
 public:
  // Throws ScenarioError naming an unknown point frame.
  ObstacleRows(const model::Model& model, const ObstacleSpec& spec);
  int rows() const { return static_cast<int>(frames_.size()); }
  // Writes rows [offset, offset + rows()) of qp.A / a_lower / a_upper (a_upper = +inf).
  void Build(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, bool velocity_level,
             qp::QpProblem& qp, int offset);
  // min over the points of |p - c| - R (m; no margin): >= 0 = every point outside the sphere.
  double Clearance(const Eigen::VectorXd& q);
  const qp::Sphere& sphere() const { return sphere_; }

 private:
  void JdotQd(int frame, const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  const model::Model& model_;
  ObstacleSpec spec_;
  qp::Sphere sphere_;
  std::vector<int> frames_;
  model::Data data_;
  Eigen::MatrixXd J_, Jp_;
  Eigen::Vector3d jdot_qd_ = Eigen::Vector3d::Zero();
  Eigen::VectorXd q_tmp_;
};

}  // namespace lvi::control
