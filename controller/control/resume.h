#pragma once
// Resuming a scenario's task from a measured configuration: what lvi_controller --resume and
// `lvi_fault resume-scenario` do after a controller restart (docs/RELIABILITY.md, kill/restart).
//
// The resumed scenario finishes the ORIGINAL line from where the arm is:
//   q0        = q_measured                                   (rad)
//   start     = fk(q_measured)          (line.start = "fk": the Controller computes it from q0)
//   end       = the original end point = start_0 + delta_0, start_0 = fk(original q0) when the
//               original line starts at "fk", else its explicit start     (m, base frame)
//   delta     = end - fk(q_measured)                         (m)
//   duration  = max(kMinResumeDuration, T_0 * |delta| / |delta_0|)   (s; T_0 = original
//               duration; kMinResumeDuration when the original line has zero length)
//   name      = original name + "_resumed" (once)
// Everything else (scheme, rate, hold, gains, bounds, limits, solver) is kept.
//
// Pure: no LCM, no clock; loads nothing in PlanResume (the caller passes the scenario's model,
// with its limit overrides applied, e.g. LoadScenarioModel).
//
// Errors (ScenarioError, one line naming the value): q_measured of the wrong size ("resume:
// measured q: expected 6 joints, got 7"), a NaN/Inf entry ("resume: measured q[2] is not
// finite (nan)"), an entry outside the model's joint limits, or an original scenario whose q0
// has the wrong size.

#include <Eigen/Core>

#include "controller/control/scenario.h"
#include "model/arm_model.h"

namespace lvi::control {

inline constexpr double kMinResumeDuration = 1.0;  // s

struct ResumePlan {
  Scenario scenario;                                    // the resumed scenario
  Eigen::Vector3d start = Eigen::Vector3d::Zero();      // fk(q_measured), m
  Eigen::Vector3d end = Eigen::Vector3d::Zero();        // the original end point, m
  double remaining_m = 0.0;                             // |end - start|, m
  double original_length_m = 0.0;                       // |delta_0|, m
};

// The plan with the scenario's model (limits applied). Throws ScenarioError (see above) and
// model::ModelError for an unknown frame.
ResumePlan PlanResume(const model::Model& model, const Scenario& original,
                      const Eigen::VectorXd& q_measured);

// Loads the scenario's model (LoadScenarioModel) and returns PlanResume(...).scenario.
Scenario ResumeScenario(const Scenario& original, const Eigen::VectorXd& q_measured);

}  // namespace lvi::control
