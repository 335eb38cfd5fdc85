#include "controller/control/obstacle.h"

#include <algorithm>
#include <limits>

namespace lvi::control {

ObstacleRows::ObstacleRows(const model::Model& model, const ObstacleSpec& spec)
    : model_(model), spec_(spec), data_(model) {
  sphere_.center = spec.center;
  sphere_.radius = spec.radius;
  for (const std::string& name : spec.points) {
    try {
      frames_.push_back(model.FrameId(name));
    } catch (const model::ModelError& e) {
      throw ScenarioError("obstacle.points: " + std::string(e.what()));
    }
  }
  J_.setZero(3, model.nq);
  Jp_.setZero(3, model.nq);
  q_tmp_.setZero(model.nq);
}

void ObstacleRows::JdotQd(int frame, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  constexpr double h = 1e-6;
  q_tmp_ = q;
  q_tmp_.noalias() += h * qd;
  model::ComputeKinematics(model_, data_, frame, q_tmp_);
  Jp_ = data_.J;
  q_tmp_ = q;
  q_tmp_.noalias() -= h * qd;
  model::ComputeKinematics(model_, data_, frame, q_tmp_);
  Jp_ -= data_.J;
  jdot_qd_.noalias() = Jp_ * qd;
  jdot_qd_ *= 1.0 / (2.0 * h);
}

void ObstacleRows::Build(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, bool velocity_level,
                         qp::QpProblem& qp, int offset) {
  for (int i = 0; i < rows(); ++i) {
    const int f = frames_[static_cast<size_t>(i)];
    if (!velocity_level) JdotQd(f, q, qd);
    model::ComputeKinematics(model_, data_, f, q);
    J_ = data_.J;
    const int row = offset + i;
    const double lo =
        velocity_level
            ? qp::VelocityDistanceRow(data_.p, J_, sphere_, spec_.margin, spec_.k, qp.A.row(row))
            : qp::AccelerationDistanceRow(data_.p, J_, jdot_qd_, qd, sphere_, spec_.margin,
                                          spec_.k1, spec_.k2, qp.A.row(row));
    qp.a_lower[row] = lo;
    qp.a_upper[row] = std::numeric_limits<double>::infinity();
  }
}

double ObstacleRows::Clearance(const Eigen::VectorXd& q) {
  double c = std::numeric_limits<double>::infinity();
  for (int f : frames_) {
    model::ComputeKinematics(model_, data_, f, q);
    c = std::min(c, (data_.p - sphere_.center).norm() - sphere_.radius);
  }
  return c;
}

}  // namespace lvi::control
