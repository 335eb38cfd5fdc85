#pragma once
// The simulated robot of the examples (examples/embed_step.cc, examples/bridge/bridge.cc): the
// arm model's own rigid-body dynamics, NOT Bullet,
//     H(q) qdd = tau_joint - c(q, qd) - g(q)          (H with the rotor inertia, lvi::model)
// integrated with semi-implicit Euler at dt: qd += dt qdd, q += dt qd. The joint torque is the
// torque sent to the drives clamped at +-tau_max; a joint that leaves [q_min, q_max] is put back
// on the limit with qd = 0 (a hard stop). Its state is exact (no sensor noise, no delay).
//
// Drives that compensate gravity themselves (as Franka's and KUKA's do, docs/HARDWARE.md): with
// drive_gravity_comp the drive adds g(q) to what it is sent, tau_joint = clamp(sent + g(q)).
//
// Units SI (rad, rad/s, N*m, s). Heap-free after construction (Step, Gravity). Deterministic.
#include <cstdint>

#include <Eigen/Core>

#include "model/arm_model.h"

namespace example {

class SimRobot {
 public:
  SimRobot(const lvi::model::Model& model, const Eigen::VectorXd& q0, double dt,
           bool drive_gravity_comp = false)
      : model_(model), data_(model), dt_(dt), gravity_comp_(drive_gravity_comp), q_(q0),
        qd_(Eigen::VectorXd::Zero(model.nq)), tau_(Eigen::VectorXd::Zero(model.nq)),
        qdd_(Eigen::VectorXd::Zero(model.nq)) {
    lvi::model::CheckJointVector(model, q0, "q");
  }

  // One period with `sent` (N*m, nq finite values) held constant.
  void Step(const Eigen::VectorXd& sent) {
    tau_ = sent;
    if (gravity_comp_) tau_ += Gravity();
    tau_ = tau_.cwiseMax(-model_.tau_max).cwiseMin(model_.tau_max);
    lvi::model::ForwardDynamics(model_, data_, q_, qd_, tau_, qdd_);
    qd_ += dt_ * qdd_;
    q_ += dt_ * qd_;
    for (int i = 0; i < model_.nq; ++i) {
      if (q_[i] < model_.q_min[i] || q_[i] > model_.q_max[i]) {
        q_[i] = q_[i] < model_.q_min[i] ? model_.q_min[i] : model_.q_max[i];
        qd_[i] = 0.0;
      }
    }
    ++steps_;
  }

  // g(q) at the current position, N*m (what gravity-compensating drives add).
  const Eigen::VectorXd& Gravity() {
    lvi::model::ComputeGravity(model_, data_, q_);
    return data_.g;
  }

  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& qd() const { return qd_; }
  const Eigen::VectorXd& tau() const { return tau_; }  // joint torque of the last step, N*m
  int64_t steps() const { return steps_; }
  int64_t time_us() const { return steps_ * static_cast<int64_t>(dt_ * 1e6 + 0.5); }
  double dt() const { return dt_; }
  bool drive_gravity_comp() const { return gravity_comp_; }

 private:
  const lvi::model::Model& model_;
  lvi::model::Data data_;
  double dt_;
  bool gravity_comp_;
  Eigen::VectorXd q_, qd_, tau_, qdd_;
  int64_t steps_ = 0;
};

}  // namespace example
