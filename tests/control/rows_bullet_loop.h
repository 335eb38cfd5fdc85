#pragma once
// Test helper (issue 14): the Controller in closed loop with the Bullet plant in-process
// (plant::BulletPlant, lockstep, one plant step per tick), recording what the torque-row and
// obstacle tests check: the torque before the clamp, the obstacle clearance of every tick from
// the model's own forward kinematics (independent of the rows), the EE error and the URDF limits.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "controller/control/controller.h"
#include "model/arm_model.h"
#include "plant/bullet_plant.h"

namespace lvi::control::testing {

struct RowsLoopResult {
  int ticks = 0;
  double ee_max = 0.0, ee_rms = 0.0;       // m, over every tick
  double rot_max = 0.0, rot_rms = 0.0;     // rad, orientation error (orientation/pose tasks)
  double max_tau_ratio = 0.0;              // max |tau_i| / tau_max_i before the clamp
  int tau_over_ticks = 0;                  // ticks with a ratio > 1 + 1e-9
  int limit_violation_ticks = 0;           // q outside [q_min, q_max] or |qd| > qd_max (measured)
  double min_clearance = std::numeric_limits<double>::infinity();  // m, FK of `points`
  int relaxed = 0, fallbacks = 0;
  std::vector<double> solve_us;            // per tick (solver's own timing)
};

// points: frames whose distance |p - center| - radius is recorded (m).
inline RowsLoopResult RunRowsBullet(const Scenario& s, const std::vector<std::string>& points = {},
                                    const Eigen::Vector3d& center = Eigen::Vector3d::Zero(),
                                    double radius = 0.0) {
  Controller ctl(s);
  const model::Model& m = ctl.model();
  model::Data fk(m);
  std::vector<int> ids;
  for (const auto& p : points) ids.push_back(m.FrameId(p));
  plant::PlantSettings ps;
  ps.dt = 1.0 / s.rate_hz;
  plant::BulletPlant plant(m, ps);
  const int n = m.nq;
  JointState st;
  st.q = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), n);
  st.qd = Eigen::VectorXd::Zero(n);
  plant.Reset(st.q, st.qd);
  RowsLoopResult r;
  const int steps = static_cast<int>(std::llround(s.total_time() * s.rate_hz));
  double sq = 0.0, sq_rot = 0.0;
  for (int k = 0; k < steps; ++k) {
    const double t = k / s.rate_hz;
    st.q = plant.q();
    st.qd = plant.qd();
    st.seq = k;
    for (int f : ids) {
      model::ComputeKinematics(m, fk, f, st.q);
      r.min_clearance = std::min(r.min_clearance, (fk.p - center).norm() - radius);
    }
    for (int i = 0; i < n; ++i) {
      if (st.q[i] < m.q_min[i] - 1e-9 || st.q[i] > m.q_max[i] + 1e-9 ||
          std::abs(st.qd[i]) > m.qd_max[i] + 1e-9) {
        ++r.limit_violation_ticks;
        break;
      }
    }
    const Command& c = ctl.Step(st, t);
    r.max_tau_ratio = std::max(r.max_tau_ratio, c.status.tau_ratio);
    if (c.status.tau_ratio > 1.0 + 1e-9) ++r.tau_over_ticks;  // rounding at the bound
    r.ee_max = std::max(r.ee_max, c.status.ee_error);
    sq += c.status.ee_error * c.status.ee_error;
    r.rot_max = std::max(r.rot_max, c.status.orientation_error);
    sq_rot += c.status.orientation_error * c.status.orientation_error;
    if (c.status.task_relaxed) ++r.relaxed;
    if (c.status.fallback) ++r.fallbacks;
    r.solve_us.push_back(c.status.solve_us);
    plant.Step(c.tau);
    ++r.ticks;
  }
  r.ee_rms = r.ticks > 0 ? std::sqrt(sq / r.ticks) : 0.0;
  r.rot_rms = r.ticks > 0 ? std::sqrt(sq_rot / r.ticks) : 0.0;
  return r;
}

}  // namespace lvi::control::testing
