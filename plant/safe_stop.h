#pragma once
// The plant's controlled stop: what the arm does in kWaiting and kSafe (no controller in charge).
//
// Pure code (no LCM, no clock): time advances by one plant step dt per Step() call.
//
// On entry into a hold mode (kWaiting at start-up, kSafe when the watchdog fires) the stop is
// engaged from the measured state (q0, qd0) and runs in two phases:
//
//   1. Braking: a reference (qr, vr) that decelerates each joint to standstill at its
//      acceleration limit a_i = decel_scale * qdd_max_i (URDF <lvictl:limits acceleration>),
//      i.e. the time-optimal per-joint profile, stopping time |qd0_i| / a_i, distance
//      qd0_i^2 / (2 a_i). With `synchronized`, every joint decelerates at the constant rate that
//      makes it stop together with the slowest one (T = max_i |qd0_i| / a_i): a straight line in
//      joint space, each joint's distance |qd0_i| T / 2. The reference is generated in discrete
//      time with the plant's own step (vr += dt ar; qr += dt vr, ar_i = -sign(vr_i)
//      min(a_i, |vr_i| / dt)), so it reaches vr = 0 exactly, on a step.
//   2. Holding: qr stays at the stopped position, vr = ar = 0.
//
// Both phases use the same computed-torque law on the plant's arm model (model: H with
// the rotor inertia, c, g; the plant is built from the same URDF):
//     qdd_cmd = clamp(ar + kp (qr - q) + kd (vr - qd), +-qdd_lim)
//     tau     = clamp(H(q) qdd_cmd + c(q, qd) + g(q), +-tau_max)
// so in the hold phase it is gravity compensation plus a stiff PD around the stopped position
// (stiffness H kp, damping H kd). qdd_lim is qdd_max (the commanded acceleration never exceeds
// the limit). A joint without an acceleration limit (qdd_max = inf) brakes at
// 0.5 tau_max_i / H_ii(q0); one with neither limit (the URDF gives none) stops in one step. qr is kept inside the position limits (widened to include q0 if the
// arm was engaged outside them: the stop never drives a joint back from past its limit).
//
// Standstill is monitored, not assumed: standstill() is true once, in the hold phase, every
// joint has had |qd_i| <= standstill_velocity for standstill_time without a break; it turns
// false again as soon as a joint leaves that band.
//
// Never a NaN (a non-finite torque is replaced by zero, counted in nonfinite_steps()), never a
// torque beyond +-tau_max, no heap allocation after construction, deterministic.

#include <cstdint>

#include <Eigen/Core>

#include "model/arm_model.h"
#include "plant/command_filter.h"

namespace lvi::plant {

// Every default in one place (config/plant.toml [safe_stop]).
struct SafeStopSettings {
  bool synchronized = false;          // all joints stop together (see above); false = each at its limit
  double decel_scale = 1.0;           // fraction of qdd_max used for braking, (0, 1]
  double kp = 400.0;                  // 1/s^2, position gain (natural frequency 20 rad/s)
  double kd = 40.0;                   // 1/s, velocity gain (damping ratio 1 with kp = 400)
  double standstill_velocity = 1e-3;  // rad/s, every joint
  double standstill_time = 0.05;      // s the band must hold before standstill() is true
};

// Throws std::invalid_argument naming the setting if one is out of range.
void ValidateSafeStopSettings(const SafeStopSettings& s);

enum class StopPhase : int { kOff = 0, kBraking = 1, kHolding = 2 };
const char* ToString(StopPhase p);  // "off", "braking", "holding"

class SafeStop {
 public:
  // `model` (kept by reference: it must outlive this) is the plant's arm; dt the plant step (s).
  // Throws std::invalid_argument on a bad setting or dt, or a model with a tau_max or qdd_max
  // that is not > 0 (+inf, no limit, is allowed).
  SafeStop(const model::Model& model, double dt, const SafeStopSettings& settings = SafeStopSettings());

  // Once per plant step, before the step, with the state the step starts from: in kRunning the
  // stop is released (returns false: the controller's torque applies); in kWaiting/kSafe it is
  // engaged from (q, qd) if it was off, and tau() is the torque for this step (returns true).
  bool Step(Mode mode, const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

  // The same by hand: Engage() starts a stop from (q, qd); Torque() computes this step's torque
  // and advances the reference by dt (engages first if off); Release() turns the stop off.
  void Engage(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  const Eigen::VectorXd& Torque(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  void Release();

  const Eigen::VectorXd& tau() const { return tau_; }            // N*m, within +-tau_max
  StopPhase phase() const { return phase_; }
  bool engaged() const { return phase_ != StopPhase::kOff; }
  bool standstill() const { return standstill_; }
  // Reference: position (the hold position once braking is over) and velocity.
  const Eigen::VectorXd& reference_position() const { return qr_; }
  const Eigen::VectorXd& reference_velocity() const { return vr_; }
  const Eigen::VectorXd& deceleration() const { return decel_; }  // a_i of the current stop, rad/s^2
  const Eigen::VectorXd& engage_position() const { return q0_; }
  const Eigen::VectorXd& engage_velocity() const { return qd0_; }
  // Steps since the last Engage(); steps of braking (until vr = 0); steps until standstill()
  // first became true in this stop (-1 while not yet).
  int64_t steps_since_engage() const { return steps_; }
  int64_t braking_steps() const { return braking_steps_; }
  int64_t standstill_after_steps() const { return standstill_after_; }
  int64_t engagements() const { return engagements_; }
  int64_t clamped_steps() const { return clamped_steps_; }        // steps with a torque clamped
  int64_t nonfinite_steps() const { return nonfinite_steps_; }
  double dt() const { return dt_; }
  const SafeStopSettings& settings() const { return settings_; }

 private:
  const model::Model& model_;
  model::Data data_;
  double dt_;
  SafeStopSettings settings_;
  int n_;
  int64_t dwell_steps_;               // standstill_time in steps (>= 1)
  StopPhase phase_ = StopPhase::kOff;
  bool standstill_ = false;
  Eigen::VectorXd q0_, qd0_, qr_, vr_, ar_, decel_, qdd_lim_, lo_, hi_, qdd_cmd_, tau_;
  int64_t steps_ = 0, braking_steps_ = 0, standstill_after_ = -1, in_band_ = 0;
  int64_t engagements_ = 0, clamped_steps_ = 0, nonfinite_steps_ = 0;
};

}  // namespace lvi::plant
