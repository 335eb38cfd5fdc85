#pragma once
// Test and bench helper: the controller killed at the moment of highest joint speed, in process.
//
// The controller core (control::Controller) runs a scenario against the Bullet plant core with
// the plant's own command checks and watchdog (CommandFilter) and its stop law (SafeStop), in
// the order the plant's real-time loop uses them each step (plant/plant_loop.cc): offer the
// command received, filter.Update(t), SafeStop::Step(mode, q, qd) or the command in force, one
// BulletPlant::Step. Time is plant time (step count * dt), so the run is deterministic and needs
// no network or clock. At step `cut` the controller falls silent (a SIGKILL): the last accepted
// command stays in force until the watchdog fires, then the plant's hold takes over.
//
// RunKillStop() runs the scenario once to find the step of highest max_i |qd_i| (unless a cut
// time is given), then again, identical up to that step, and records the stop that follows.
// It measures; the bounds live in the test (tests/plant/safe_stop_kill_test.cc).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "model/arm_model.h"
#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/safe_stop.h"

namespace lvi::plant::testing {

enum class HoldLaw {
  kSafeStop,  // the plant's SafeStop (what the loop uses)
  kDamping,   // the previous hold law, tau = clamp(g(q) - 10 qd), for comparison only
};

struct KillStopSettings {
  std::string scheme;                  // "" = the scenario's
  double cut_time = -1.0;              // s of plant time; < 0 = the step of highest joint speed
  double observe_after_standstill = 10.0;  // s recorded after standstill (drift)
  double max_stop_time = 5.0;          // s after the trip: give up waiting for standstill
  HoldLaw law = HoldLaw::kSafeStop;
  SafeStopSettings stop;
  FilterSettings filter;
};

struct KillStopResult {
  int n = 0;
  double dt = 0.0;
  int64_t cut_step = -1;               // first step without a controller answer
  int peak_joint = -1;                 // joint of the highest speed at the cut (0-based)
  Eigen::VectorXd q_cut, qd_cut;       // plant state at the cut
  int64_t trip_step = -1;              // step at which the watchdog's kSafe first applied
  Eigen::VectorXd q_engage, qd_engage; // state the hold started from
  // Standstill: SafeStop::standstill() (kDamping: the same band test, done here).
  int64_t standstill_step = -1;        // first step with standstill (-1: none within max_stop_time)
  int64_t settled_step = -1;           // first step after which every |qd_i| <= the band for good
  Eigen::VectorXd q_standstill;
  Eigen::VectorXd stop_distance;       // |q at standstill - q_engage| per joint, rad
  Eigen::VectorXd max_excursion;       // max over the stop of |q - q_engage| per joint, rad
  Eigen::VectorXd drift;               // max over observe_after_standstill of |q - q_standstill|, rad
  Eigen::VectorXd qd_end;              // velocity at the end of the run
  double max_tau_ratio = 0.0;          // max over steps after the trip and joints of |tau|/tau_max
  double max_qdd_ratio = 0.0;          // same for the plant's |qdd|/qdd_max
  int64_t nonfinite = 0;               // steps with a non-finite torque or state
  int64_t standstill_lost_steps = 0;   // steps after standstill_step without standstill
  int64_t braking_steps = 0;           // SafeStop reference braking time
  int64_t clamped_steps = 0;           // SafeStop steps with a torque clamped
  std::vector<double> trace_t;         // plant time of every step from the cut (s)
  std::vector<Eigen::VectorXd> trace_q;  // q at those times
};

namespace detail {

struct RunOut {
  int64_t peak_step = -1;
  double peak_speed = -1.0;
};

inline KillStopResult RunOnce(const control::Scenario& scenario, const model::Model& plant_model,
                              const KillStopSettings& s, int64_t cut_step, RunOut* peak) {
  control::Scenario sc = scenario;
  if (!s.scheme.empty()) sc.scheme = s.scheme;
  control::Controller ctl(sc);
  PlantSettings ps;
  ps.dt = 1.0 / sc.rate_hz;
  BulletPlant plant(plant_model, ps);
  const int n = plant_model.nq;
  plant.Reset(Eigen::Map<const Eigen::VectorXd>(sc.q0.data(), n), Eigen::VectorXd::Zero(n));
  CommandFilter filter(n, s.filter);
  SafeStop stop(plant_model, ps.dt, s.stop);
  model::Data data(plant_model);
  Eigen::VectorXd damping_tau = Eigen::VectorXd::Zero(n);

  KillStopResult r;
  r.n = n;
  r.dt = ps.dt;
  r.cut_step = cut_step;
  const int64_t task_steps = static_cast<int64_t>(std::llround(sc.total_time() * sc.rate_hz));
  const int64_t stop_steps = static_cast<int64_t>(std::llround(s.max_stop_time / ps.dt));
  const int64_t observe_steps = static_cast<int64_t>(std::llround(s.observe_after_standstill / ps.dt));
  const int64_t dwell = std::max<int64_t>(1, std::llround(s.stop.standstill_time / ps.dt));
  control::JointState st;
  int64_t in_band = 0;
  int64_t end_step = cut_step < 0 ? task_steps : std::numeric_limits<int64_t>::max();
  for (int64_t k = 0; k < end_step; ++k) {
    const double t = static_cast<double>(k) * ps.dt;
    const Eigen::VectorXd& q = plant.q();
    const Eigen::VectorXd& qd = plant.qd();
    if (peak) {
      const double v = qd.cwiseAbs().maxCoeff();
      if (v > peak->peak_speed) {
        peak->peak_speed = v;
        peak->peak_step = k;
      }
    }
    if (k == cut_step) {
      r.q_cut = q;
      r.qd_cut = qd;
      qd.cwiseAbs().maxCoeff(&r.peak_joint);
    }
    if (cut_step < 0 || k < cut_step) {
      st.t = t;
      st.seq = k;
      st.q = q;
      st.qd = qd;
      const control::Command& cmd = ctl.Step(st, t);
      wire::JointCommandView cv;
      cv.seq = k;
      cv.state_seq = k;
      cv.session_id = 1;
      cv.num_joints = static_cast<int32_t>(cmd.tau.size());
      cv.tau_nm = cmd.tau.data();
      filter.Offer(cv, t);
    }
    const Mode mode = filter.Update(t);
    const Eigen::VectorXd* tau = &filter.tau();
    bool holding = false;
    if (s.law == HoldLaw::kSafeStop) {
      holding = stop.Step(mode, q, qd);
      if (holding) tau = &stop.tau();
    } else if (mode != Mode::kRunning) {
      holding = true;
      model::ComputeGravity(plant_model, data, q);
      damping_tau.noalias() = data.g - 10.0 * qd;
      for (int i = 0; i < n; ++i) {
        damping_tau[i] = std::clamp(damping_tau[i], -plant_model.tau_max[i], plant_model.tau_max[i]);
      }
      tau = &damping_tau;
    }
    if (holding && r.trip_step < 0) {
      r.trip_step = k;
      r.q_engage = q;
      r.qd_engage = qd;
      r.max_excursion = Eigen::VectorXd::Zero(n);
      end_step = k + stop_steps;
    }
    // Standstill as the band test: the stop's own monitor, or the same test here (kDamping:
    // around the engage position is meaningless, so around the position dwell steps ago).
    bool ss = false;
    if (holding) {
      if (s.law == HoldLaw::kSafeStop) {
        ss = stop.standstill();
      } else {
        bool band = true;
        for (int i = 0; i < n; ++i) band &= std::fabs(qd[i]) <= s.stop.standstill_velocity;
        in_band = band ? in_band + 1 : 0;
        ss = in_band >= dwell;
      }
      if (ss && r.standstill_step < 0) {
        r.standstill_step = k;
        r.q_standstill = q;
        r.drift = Eigen::VectorXd::Zero(n);
        end_step = k + observe_steps + 1;
      }
      if (r.standstill_step >= 0 && !ss) ++r.standstill_lost_steps;
    }
    if (!tau->allFinite() || !q.allFinite() || !qd.allFinite()) ++r.nonfinite;
    const StepInfo& info = plant.Step(*tau);
    (void)info;
    if (r.trip_step >= 0) {
      const Eigen::VectorXd& qn = plant.q();
      bool settled = true;
      for (int i = 0; i < n; ++i) {
        r.max_tau_ratio = std::max(r.max_tau_ratio, std::fabs(plant.applied_tau()[i]) / plant_model.tau_max[i]);
        r.max_tau_ratio = std::max(r.max_tau_ratio, std::fabs((*tau)[i]) / plant_model.tau_max[i]);
        r.max_qdd_ratio = std::max(r.max_qdd_ratio, std::fabs(plant.qdd()[i]) / plant_model.qdd_max[i]);
        r.max_excursion[i] = std::max(r.max_excursion[i], std::fabs(qn[i] - r.q_engage[i]));
        if (r.standstill_step >= 0) r.drift[i] = std::max(r.drift[i], std::fabs(qn[i] - r.q_standstill[i]));
        settled &= std::fabs(plant.qd()[i]) <= s.stop.standstill_velocity;
      }
      if (!settled) r.settled_step = -1;
      else if (r.settled_step < 0) r.settled_step = k + 1;
    }
    if (cut_step >= 0 && k >= cut_step) {
      r.trace_t.push_back(plant.time());
      r.trace_q.push_back(plant.q());
    }
  }
  r.qd_end = plant.qd();
  if (r.standstill_step >= 0) r.stop_distance = (r.q_standstill - r.q_engage).cwiseAbs();
  r.braking_steps = stop.braking_steps();
  r.clamped_steps = stop.clamped_steps();
  return r;
}

}  // namespace detail

// Throws (ScenarioError, ModelError, std::invalid_argument) on a bad scenario or setting.
inline KillStopResult RunKillStop(const control::Scenario& scenario, const KillStopSettings& s) {
  const model::Model plant_model = model::LoadUrdfFile(scenario.urdf);  // the physical arm
  int64_t cut = -1;
  if (s.cut_time >= 0.0) {
    cut = static_cast<int64_t>(std::llround(s.cut_time * scenario.rate_hz));
  } else {
    detail::RunOut peak;
    detail::RunOnce(scenario, plant_model, s, -1, &peak);
    cut = peak.peak_step;
  }
  return detail::RunOnce(scenario, plant_model, s, cut, nullptr);
}

}  // namespace lvi::plant::testing
