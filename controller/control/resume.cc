#include "controller/control/resume.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace lvi::control {
namespace {

constexpr const char* kSuffix = "_resumed";

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

void CheckMeasured(const model::Model& model, const Eigen::VectorXd& q) {
  const int n = model.nq;
  if (q.size() != n) {
    std::ostringstream os;
    os << "resume: measured q: expected " << n << " joints, got " << q.size();
    throw ScenarioError(os.str());
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(q[i])) {
      std::ostringstream os;
      os << "resume: measured q[" << i << "] is not finite (" << q[i] << ")";
      throw ScenarioError(os.str());
    }
    if (q[i] < model.q_min[i] || q[i] > model.q_max[i]) {
      std::ostringstream os;
      os.precision(17);
      os << "resume: measured q[" << i << "] = " << q[i] << " is outside the joint limits ["
         << model.q_min[i] << ", " << model.q_max[i] << "]";
      throw ScenarioError(os.str());
    }
  }
}

}  // namespace

ResumePlan PlanResume(const model::Model& model, const Scenario& original,
                      const Eigen::VectorXd& q_measured) {
  CheckMeasured(model, q_measured);
  if (original.path != Scenario::Path::kLine) {
    throw ScenarioError("resume: scenario " + original.name +
                        ": only a [line] task can be resumed (waypoints and circles cannot)");
  }
  Eigen::Vector3d start0;
  try {
    start0 = LineStart(model, original);
  } catch (const ScenarioError& e) {
    throw ScenarioError(std::string("resume: ") + e.what());
  }
  model::Data data(model);
  model::ComputeKinematics(model, data, model.FrameId(original.frame), q_measured);

  ResumePlan plan;
  plan.start = data.p;
  plan.end = start0 + original.line_delta;
  plan.original_length_m = original.line_delta.norm();
  const Eigen::Vector3d delta = plan.end - plan.start;
  plan.remaining_m = delta.norm();
  const double fraction = plan.original_length_m > 0.0 ? plan.remaining_m / plan.original_length_m : 0.0;

  Scenario& s = plan.scenario;
  s = original;
  s.q0.assign(q_measured.data(), q_measured.data() + q_measured.size());
  s.line_start_fk = true;
  s.line_start = Eigen::Vector3d::Zero();
  s.line_delta = delta;
  s.duration = std::max(kMinResumeDuration, original.duration * fraction);
  if (!EndsWith(s.name, kSuffix)) s.name += kSuffix;
  return plan;
}

Scenario ResumeScenario(const Scenario& original, const Eigen::VectorXd& q_measured) {
  const model::Model m = LoadScenarioModel(original);
  return PlanResume(m, original, q_measured).scenario;
}

}  // namespace lvi::control
