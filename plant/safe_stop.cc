#include "plant/safe_stop.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace lvi::plant {
namespace {

void Require(bool ok, const std::string& what, double value) {
  if (!ok) throw std::invalid_argument("safe_stop: expected " + what + ", got " + std::to_string(value));
}

}  // namespace

void ValidateSafeStopSettings(const SafeStopSettings& s) {
  Require(s.decel_scale > 0.0 && s.decel_scale <= 1.0, "decel_scale in (0, 1]", s.decel_scale);
  Require(s.kp >= 0.0 && std::isfinite(s.kp), "kp >= 0", s.kp);
  Require(s.kd >= 0.0 && std::isfinite(s.kd), "kd >= 0", s.kd);
  Require(s.standstill_velocity > 0.0 && std::isfinite(s.standstill_velocity),
          "standstill_velocity > 0", s.standstill_velocity);
  Require(s.standstill_time >= 0.0 && std::isfinite(s.standstill_time), "standstill_time >= 0",
          s.standstill_time);
}

const char* ToString(StopPhase p) {
  switch (p) {
    case StopPhase::kOff: return "off";
    case StopPhase::kBraking: return "braking";
    case StopPhase::kHolding: return "holding";
  }
  return "unknown";
}

SafeStop::SafeStop(const model::Model& model, double dt, const SafeStopSettings& settings)
    : model_(model), data_(model), dt_(dt), settings_(settings), n_(model.nq) {
  ValidateSafeStopSettings(settings);
  Require(dt > 0.0 && std::isfinite(dt), "dt > 0 s", dt);
  for (int i = 0; i < n_; ++i) {
    Require(model.tau_max[i] > 0.0, "tau_max > 0 for joint " + std::to_string(i + 1), model.tau_max[i]);
    Require(model.qdd_max[i] > 0.0, "qdd_max > 0 for joint " + std::to_string(i + 1), model.qdd_max[i]);
  }
  // Steps the band must hold (standstill_time 0 = one step).
  dwell_steps_ = std::max<int64_t>(1, static_cast<int64_t>(std::llround(settings.standstill_time / dt)));
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(n_);
  q0_ = z; qd0_ = z; qr_ = z; vr_ = z; ar_ = z; decel_ = z; qdd_lim_ = z; lo_ = z; hi_ = z;
  qdd_cmd_ = z; tau_ = z;
}

void SafeStop::Engage(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  model::CheckJointVector(model_, q, "q");
  model::CheckJointVector(model_, qd, "qd");
  q0_ = q;
  qd0_ = qd;
  qr_ = q;
  vr_ = qd;
  ar_.setZero();
  // Braking deceleration per joint: the URDF's acceleration limit, or, without one, half of
  // what the effort limit gives on the diagonal of H at the engage pose.
  bool need_h = false;
  for (int i = 0; i < n_; ++i) need_h |= !std::isfinite(model_.qdd_max[i]);
  if (need_h) model::ComputeMassMatrix(model_, data_, q);
  for (int i = 0; i < n_; ++i) {
    const double lim = std::isfinite(model_.qdd_max[i]) ? model_.qdd_max[i]
                                                        : 0.5 * model_.tau_max[i] / data_.H(i, i);
    qdd_lim_[i] = lim;
    decel_[i] = settings_.decel_scale * lim;
  }
  if (settings_.synchronized) {
    double t_stop = 0.0;
    for (int i = 0; i < n_; ++i) t_stop = std::max(t_stop, std::fabs(qd[i]) / decel_[i]);
    if (t_stop > 0.0) {
      for (int i = 0; i < n_; ++i) decel_[i] = std::fabs(qd[i]) / t_stop;  // <= a_i
    }
  }
  for (int i = 0; i < n_; ++i) {
    lo_[i] = std::min(model_.q_min[i], q[i]);
    hi_[i] = std::max(model_.q_max[i], q[i]);
  }
  phase_ = vr_.cwiseAbs().maxCoeff() > 0.0 ? StopPhase::kBraking : StopPhase::kHolding;
  standstill_ = false;
  steps_ = 0;
  braking_steps_ = 0;
  standstill_after_ = -1;
  in_band_ = 0;
  ++engagements_;
}

void SafeStop::Release() {
  phase_ = StopPhase::kOff;
  standstill_ = false;
  in_band_ = 0;
}

bool SafeStop::Step(Mode mode, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  if (mode == Mode::kRunning) {
    if (phase_ != StopPhase::kOff) Release();
    return false;
  }
  Torque(q, qd);
  return true;
}

const Eigen::VectorXd& SafeStop::Torque(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  if (phase_ == StopPhase::kOff) Engage(q, qd);

  // Standstill monitor on the state this step starts from.
  bool in_band = phase_ == StopPhase::kHolding;
  for (int i = 0; i < n_ && in_band; ++i) {
    in_band = std::fabs(qd[i]) <= settings_.standstill_velocity;
  }
  in_band_ = in_band ? in_band_ + 1 : 0;
  standstill_ = in_band_ >= dwell_steps_;
  if (standstill_ && standstill_after_ < 0) standstill_after_ = steps_;

  // Reference acceleration of this step: brake at a_i, landing exactly on vr = 0.
  for (int i = 0; i < n_; ++i) {
    const double v = vr_[i];
    const double a = std::min(decel_[i], std::fabs(v) / dt_);
    ar_[i] = v > 0.0 ? -a : (v < 0.0 ? a : 0.0);
  }
  // Computed torque on the arm model, acceleration within its limit, torque within effort.
  for (int i = 0; i < n_; ++i) {
    const double cmd = ar_[i] + settings_.kp * (qr_[i] - q[i]) + settings_.kd * (vr_[i] - qd[i]);
    qdd_cmd_[i] = std::clamp(cmd, -qdd_lim_[i], qdd_lim_[i]);
  }
  model::ComputeDynamics(model_, data_, q, qd);
  tau_.noalias() = data_.H * qdd_cmd_;
  tau_ += data_.c;
  tau_ += data_.g;
  bool clamped = false, nonfinite = false;
  for (int i = 0; i < n_; ++i) {
    if (!std::isfinite(tau_[i])) {
      tau_[i] = 0.0;
      nonfinite = true;
    }
    const double t = std::clamp(tau_[i], -model_.tau_max[i], model_.tau_max[i]);
    clamped |= t != tau_[i];
    tau_[i] = t;
  }
  clamped_steps_ += clamped;
  nonfinite_steps_ += nonfinite;

  // Advance the reference by one plant step (the plant's semi-implicit Euler).
  bool moving = false;
  for (int i = 0; i < n_; ++i) {
    vr_[i] += dt_ * ar_[i];
    if (std::fabs(vr_[i]) < 1e-12 * std::max(1.0, std::fabs(qd0_[i]))) vr_[i] = 0.0;
    qr_[i] += dt_ * vr_[i];
    if (qr_[i] < lo_[i] || qr_[i] > hi_[i]) {
      qr_[i] = std::clamp(qr_[i], lo_[i], hi_[i]);
      vr_[i] = 0.0;
    }
    moving |= vr_[i] != 0.0;
  }
  ++steps_;
  if (phase_ == StopPhase::kBraking) {
    ++braking_steps_;
    if (!moving) phase_ = StopPhase::kHolding;
  }
  return tau_;
}

}  // namespace lvi::plant
