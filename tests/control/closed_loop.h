#pragma once
// Test helper: the controller in closed loop with an exact integration of the project model's
// dynamics, qdd = H^-1 (tau - c - g), RK4 with the torque held over each tick (zero-order hold).

#include <algorithm>
#include <cmath>
#include <string>

#include "controller/control/controller.h"
#include "model/arm_model.h"

namespace lvi::control::testing {

struct LoopResult {
  double max_ee_error = 0.0;     // m
  double max_ee_error_task = 0.0;  // m, t <= duration
  double final_ee_error = 0.0;   // m
  int position_violations = 0;   // ticks with q outside [q_min, q_max]
  int velocity_violations = 0;   // ticks with |qd| > qd_max
  double max_velocity_excess = 0.0;  // rad/s, max over ticks and joints of |qd| - qd_max (>= 0)
  int accel_violations = 0;      // ticks with |qdd| > qdd_max (qdd of the plant at the tick start)
  int torque_clamped_ticks = 0;
  int fallbacks = 0;
  int not_solved = 0;
  int relaxed = 0;               // ticks commanded from a task_relaxed solution
  double first_relaxed_t = -1.0; // s, task time of the first relaxed tick (-1: none)
  int nonfinite = 0;
  int ticks = 0;
  int max_iterations = 0;
  double max_abs_qd = 0.0, max_abs_qdd = 0.0;
  std::string first_failure;     // description of the first fallback, if any
};

class ExactPlant {
 public:
  explicit ExactPlant(const model::Model& m) : model_(m), data_(m) {
    const int n = m.nq;
    k1q_.setZero(n); k2q_.setZero(n); k3q_.setZero(n); k4q_.setZero(n);
    k1v_.setZero(n); k2v_.setZero(n); k3v_.setZero(n); k4v_.setZero(n);
    qt_.setZero(n); vt_.setZero(n); qdd_.setZero(n);
  }
  // Advances (q, qd) by dt with constant tau (RK4).
  void Step(Eigen::VectorXd& q, Eigen::VectorXd& qd, const Eigen::VectorXd& tau, double dt) {
    model::ForwardDynamics(model_, data_, q, qd, tau, k1v_);
    k1q_ = qd;
    qt_ = q + 0.5 * dt * k1q_; vt_ = qd + 0.5 * dt * k1v_;
    model::ForwardDynamics(model_, data_, qt_, vt_, tau, k2v_);
    k2q_ = vt_;
    qt_ = q + 0.5 * dt * k2q_; vt_ = qd + 0.5 * dt * k2v_;
    model::ForwardDynamics(model_, data_, qt_, vt_, tau, k3v_);
    k3q_ = vt_;
    qt_ = q + dt * k3q_; vt_ = qd + dt * k3v_;
    model::ForwardDynamics(model_, data_, qt_, vt_, tau, k4v_);
    k4q_ = vt_;
    q += (dt / 6.0) * (k1q_ + 2.0 * k2q_ + 2.0 * k3q_ + k4q_);
    qd += (dt / 6.0) * (k1v_ + 2.0 * k2v_ + 2.0 * k3v_ + k4v_);
  }
  const Eigen::VectorXd& Accel(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                               const Eigen::VectorXd& tau) {
    model::ForwardDynamics(model_, data_, q, qd, tau, qdd_);
    return qdd_;
  }

 private:
  const model::Model& model_;
  model::Data data_;
  Eigen::VectorXd k1q_, k2q_, k3q_, k4q_, k1v_, k2v_, k3v_, k4v_, qt_, vt_, qdd_;
};

// Runs the whole scenario (duration + hold) at the scenario's rate from q0 at rest.
// `limits` is the model whose limits are checked (normally the controller's own).
inline LoopResult RunClosedLoop(Controller& ctl, double until = -1.0) {
  const model::Model& m = ctl.model();
  const Scenario& s = ctl.scenario();
  ExactPlant plant(m);
  const int n = m.nq;
  JointState st;
  st.q = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), n);
  st.qd = Eigen::VectorXd::Zero(n);
  const double dt = 1.0 / s.rate_hz;
  const double t_end = until > 0 ? until : s.total_time();
  const int steps = static_cast<int>(std::llround(t_end / dt));
  LoopResult r;
  const double tol = 1e-9;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    st.t = t;
    st.seq = k;
    const Command& c = ctl.Step(st, t);
    ++r.ticks;
    const ControlStatus& cs = c.status;
    r.max_ee_error = std::max(r.max_ee_error, cs.ee_error);
    if (t <= s.duration) r.max_ee_error_task = std::max(r.max_ee_error_task, cs.ee_error);
    r.final_ee_error = cs.ee_error;
    if (cs.fallback) {
      if (r.fallbacks == 0) {
        r.first_failure = "t=" + std::to_string(t) + " reason=" + ToString(cs.fallback_reason) +
                          " solver=" + cs.solver_status_name;
      }
      ++r.fallbacks;
    }
    if (cs.solver_used && cs.solver_status != qp::Status::kSolved) ++r.not_solved;
    if (cs.task_relaxed && !cs.fallback) {
      if (r.relaxed == 0) r.first_relaxed_t = t;
      ++r.relaxed;
    }
    if (cs.clamped_joints > 0) ++r.torque_clamped_ticks;
    if (!c.tau.allFinite()) ++r.nonfinite;
    r.max_iterations = std::max(r.max_iterations, cs.iterations);
    const Eigen::VectorXd& qdd = plant.Accel(st.q, st.qd, c.tau);
    bool pv = false, vv = false, av = false;
    for (int i = 0; i < n; ++i) {
      pv |= st.q[i] < m.q_min[i] - tol || st.q[i] > m.q_max[i] + tol;
      vv |= std::fabs(st.qd[i]) > m.qd_max[i] + tol;
      r.max_velocity_excess = std::max(r.max_velocity_excess, std::fabs(st.qd[i]) - m.qd_max[i]);
      av |= std::fabs(qdd[i]) > m.qdd_max[i] + 1e-6;
      r.max_abs_qd = std::max(r.max_abs_qd, std::fabs(st.qd[i]));
      r.max_abs_qdd = std::max(r.max_abs_qdd, std::fabs(qdd[i]));
    }
    r.position_violations += pv;
    r.velocity_violations += vv;
    r.accel_violations += av;
    if (k < steps) plant.Step(st.q, st.qd, c.tau, dt);
  }
  return r;
}

}  // namespace lvi::control::testing
