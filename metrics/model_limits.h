// The run metrics' joint limits (metrics/run_metrics.h, Limits) from an arm model: the one
// conversion the logger, lvi_sim and the tests use. Header-only; the caller links lvi_model.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "metrics/run_metrics.h"
#include "model/arm_model.h"

namespace lvi::tools {

inline Limits LimitsOf(const model::Model& m) {
  auto vec = [](const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  Limits l;
  l.q_min = vec(m.q_min);
  l.q_max = vec(m.q_max);
  l.qd_max = vec(m.qd_max);
  l.qdd_max = vec(m.qdd_max);
  l.tau_max = vec(m.tau_max);
  for (const model::JointType t : m.joint_type) {
    l.prismatic.push_back(t == model::JointType::kPrismatic);
  }
  return l;
}

}  // namespace lvi::tools
