#pragma once
// The pure controller core: one Step per control tick, no clock, no LCM, no allocation.
//
// Per tick (paper, Fig. 1):
//   1. model terms at the measured state: H, c, g, p, J, Jdot qd            (eq. 3)
//   2. reference r_d, rd_d, rdd_d from the task at time t (and R_d, w_d, wd_d: orientation and
//      pose tasks, [task] type; m = 3 or 6 task rows, control::FillTaskRows)
//   3. the scheme's QP: W, b, J, d, xi-, xi+                                  (eqs. 11-14, 19-22)
//      acceleration level: d = rdd_d + Kd (rd_d - J qd) + Kp (r_d - p) - Jdot qd   (eq. 2 + feedback)
//      velocity level:     d = rd_d + Kp (r_d - p)                                 (eq. 1 + feedback)
//   4. the QP solver, [solver] method (qp::QpSolver): x (+ xdot for the velocity level) (26-30)
//   5. the torque law tau = H qdd_cmd + c + g                                 (eq. 3), with
//      acceleration level: qdd_cmd = x + Kd_j (qd_ref - qd) + Kp_j (q_ref - q),
//                          qd_ref, q_ref integrated from x (semi-implicit Euler, tick dt)
//      velocity level:     qdd_cmd = xdot + Kd_j (x - qd) + Kp_j (q_ref - q), q_ref = integral of x
//      Zero gains give the paper's law exactly.
//   4a. hard limits, soft task (qp::SoftTaskSolver): when J x = d cannot be met inside the box,
//      x is the box-constrained least-squares approximation of the task with the scheme's
//      objective in the freedom left (status "task_relaxed"); the command follows it as usual.
//      Relaxed ticks at the acceleration level also keep the damped (cascaded) form of the
//      position limits, mu_v (clamp(mu_p (crit -+ q), +-qd_max) - qd), whatever the scenario's
//      conversion. Velocity level: x is also kept within kVelocityLevelAccelFraction qdd_max / rate
//      of the previous x, and xdot within +-kVelocityLevelAccelFraction qdd_max (eq. 22 alone has
//      no acceleration limit). QP schemes: qdd_cmd never takes a joint past qd_max in one tick
//      (GuardVelocityLimit).
//   4b. rows (opt-in, QP schemes only): [bounds] torque_rows adds -tau_max - (c + g) <= H qdd
//      <= tau_max - (c + g) (MTN/IWT/MAN; qp::SchemeSettings::torque_rows), [obstacle] one
//      distance row per listed point (obstacle.h; velocity level for MKE/MVN, acceleration
//      level for MTN/IWT/MAN). The solver is sized for them once; the relaxation keeps them hard.
//      The torque rows bound H x + c + g; the joint-space feedback in qdd_cmd is on top of x and
//      not bounded by them (measured on scenarios/puma_torque.toml: |tau| within 1e-9 relative
//      of tau_max before the clamp on every tick; tests/control/torque_rows_scenario_test.cc).
//   6. safety: fallback (hold with gravity compensation, qdd_cmd = -hold_kd qd saturated at
//      kHoldAccelFraction qdd_max per joint: a ramp to rest inside the acceleration limits) when
//      the solver fails (iteration cap, invalid input, a relaxation that did not solve) or
//      returns a non-finite x; torques clamped at +-tau_max; never a NaN.
//
// Time: t is task time in seconds (0 at the task's start), supplied by the caller; the tick
// length dt is the difference between successive t (the first tick uses 1/rate_hz).
// The first Step after construction or Reset() initialises the joint references from the
// measured state (q_ref = q, qd_ref = qd), so the first command has no jump.
//
// Bad input: a state with the wrong size or NaN/Inf entries is not an exception in Step
// (the adapter rejects them first); the core answers it with the fallback computed at the
// last valid configuration (zero torque if there was none) and status.fallback = true,
// reason kBadState. Non-monotonic t is treated as dt = 0 (no integration).
//
// Determinism: the same sequence of (state, t) gives bit-identical commands (tau, x, qdd).
// status.solve_us is the solver's own timing and is the only field that is not.

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "controller/control/scenario.h"
#include "controller/control/target.h"
#include "controller/control/task.h"
#include "model/arm_model.h"
#include "qp/lvi_solver.h"

namespace lvi::control {

// The fallback hold brakes each joint at no more than this fraction of its acceleration limit
// (the margin covers the plant's departure from the model's H, c, g).
inline constexpr double kHoldAccelFraction = 0.9;
// Velocity-level schemes: x may change by at most this fraction of qdd_max per second
// (Controller's acceleration band; eq. 22 alone has no acceleration limit).
inline constexpr double kVelocityLevelAccelFraction = 0.8;
// QP schemes: qdd_cmd is lowered where one tick of it would take a joint beyond
// (1 - kVelocityGuardMargin) qd_max (GuardVelocityLimit in safety.h).
inline constexpr double kVelocityGuardMargin = 0.0;

// Measured joint state. Units: s, rad, rad/s.
struct JointState {
  double t = 0.0;        // plant time, s (informational; Step takes task time separately)
  int64_t seq = 0;       // the state's sequence number, echoed in the command
  Eigen::VectorXd q;     // n
  Eigen::VectorXd qd;    // n
};

enum class FallbackReason {
  kNone = 0,
  kSolverFailed,    // solver status max_iterations / invalid_input, or infeasible and not relaxed
  kNonFinite,       // x, xdot or tau came out non-finite
  kBadState,        // state of the wrong size or with NaN/Inf
};
const char* ToString(FallbackReason reason);  // "none", "solver_failed", "non_finite", "bad_state"

struct ControlStatus {
  const char* scheme = "";          // points into the controller (stable for its lifetime)
  bool solver_used = false;         // false for the conventional (pseudoinverse) schemes
  qp::Status solver_status = qp::Status::kInvalidInput;
  // qp::ToString(...), qp::kTaskRelaxedName ("task_relaxed") or "none".
  const char* solver_status_name = "none";
  bool task_relaxed = false;        // x from the soft-task relaxation (solver_status: infeasible)
  double task_residual = 0.0;       // |J x - d| of the commanded x, units of d (0 unless relaxed)
  int iterations = 0;
  double kkt_residual = 0.0;
  double solve_us = 0.0;            // from the solver's Info (not deterministic)
  bool fallback = false;
  FallbackReason fallback_reason = FallbackReason::kNone;
  int clamped_joints = 0;           // joints whose torque hit +-tau_max this tick
  double tau_ratio = 0.0;           // max_i |tau_i| / tau_max_i before the clamp (> 1: clamped)
  // [obstacle]: min over its points of |p - c| - R at the measured q (m; no margin), else +inf.
  double clearance = std::numeric_limits<double>::infinity();
  Eigen::Vector3d ee_position = Eigen::Vector3d::Zero();   // m, from the measured q
  Eigen::Vector3d ee_reference = Eigen::Vector3d::Zero();  // m, r_d(t)
  double ee_error = 0.0;            // |r_d - p|, m
  double orientation_error = 0.0;   // |Log(R_d R^T)|, rad (R_d: the orientation reference)
  // [targets]: the current target's seq (-1: none yet), state and |target - p| (m; 0: none).
  int64_t target_seq = -1;
  TargetState target_state = TargetState::kNone;
  double target_distance = 0.0;
  // |Log(R_target R^T)| (rad; 0: none yet); a position task: to the held start orientation.
  double target_angle = 0.0;
  Eigen::VectorXd x;                // QP solution (rad/s^2 or rad/s), n
  Eigen::VectorXd qdd;              // qdd_cmd used in the torque law, rad/s^2, n
};

struct Command {
  double t = 0.0;          // task time of the command, s
  int64_t state_seq = -1;  // seq of the state answered
  Eigen::VectorXd tau;     // N*m, n, clamped to +-tau_max, always finite
  ControlStatus status;
};

// Counters over the controller's lifetime (since construction; Reset keeps them: they are the
// run's, a re-handshake after a missing plant is not a new run).
struct ControllerCounters {
  int64_t steps = 0;
  int64_t fallbacks = 0;
  int64_t clamped_ticks = 0;       // ticks with at least one clamped torque
  int64_t bad_states = 0;
  int64_t solver_not_solved = 0;   // status other than kSolved (incl. kInaccurate)
  int64_t relaxed_ticks = 0;       // ticks commanded from a task_relaxed solution
  double max_ee_error = 0.0;       // m
  double max_orientation_error = 0.0;  // rad
  int max_iterations = 0;
  double max_tau_ratio = 0.0;      // max of ControlStatus::tau_ratio (before the clamp)
  double min_clearance = std::numeric_limits<double>::infinity();  // m, [obstacle] only
  // [targets] (SubmitTarget): every target submitted, those planned, reached and given up, the
  // rejected ones by reason (index: TargetReject), and the time from arrival to reached.
  int64_t targets_received = 0, targets_accepted = 0, targets_reached = 0, targets_given_up = 0;
  std::array<int64_t, static_cast<size_t>(TargetReject::kCount)> targets_rejected{};
  double max_reach_s = 0.0, sum_reach_s = 0.0;
  static constexpr int kReachTimes = 64;        // the first 64 reach times, in order
  std::array<double, kReachTimes> reach_s{};    // s; reach_s[k] for the k-th reached target
  std::array<int64_t, kReachTimes> reach_seq{}; // its seq
};

class Controller {
 public:
  // Loads the scenario's model (URDF + limit overrides). Throws ScenarioError / ModelError /
  // std::invalid_argument on a bad scenario (unknown frame or scheme, q0 of the wrong size).
  explicit Controller(const Scenario& scenario);
  // Uses the given model as is (limits already applied); scenario.urdf/limits are ignored.
  Controller(model::Model model, const Scenario& scenario);
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  // One control tick. No allocation, never throws, never returns a NaN or a torque beyond
  // the limit. The returned reference stays valid until the next Step or Reset.
  const Command& Step(const JointState& state, double t);

  // [targets]: a new target for the task's frame `frame` (compared with the scenario's, no
  // allocation; "" = the task's frame). Checked (finite, limits >= 0, the frame, seq greater than the last accepted,
  // a [targets] scenario, no rotation); a rejected target changes nothing but its counter. An
  // accepted one is planned at the next Step's t. Returns the reason (kNone: accepted).
  // Never throws, never allocates.
  TargetReject SubmitTarget(const Target& target, const char* frame);

  // The QP Step would hand the solver at (q, qd) and task time t: the scheme's W, b, J, d and
  // bounds (eqs. 11-14 or 19-22, the task rows of [task] type) and the inequality rows ([bounds]
  // torque_rows, then [obstacle]). Velocity-level schemes: without the acceleration band on x
  // (it depends on the previous tick's x). For tools and the Python package (lvictl.scheme_qp);
  // allocates nothing and leaves the history alone (Step after it is as without it). Throws
  // ModelError for a q or qd of the wrong size or with NaN/Inf.
  const qp::QpProblem& SchemeQp(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double t);
  // Forget the history: the next Step initialises from the measured state again, and the
  // solver's warm start is dropped. The counters stay. [targets]: a target still moving is given
  // up at the next Step (counted in targets_given_up; the reference stops from the measured
  // state, at rest near it); a submitted one not yet planned is planned then; the seq order stays.
  void Reset();

  const model::Model& model() const;
  const Scenario& scenario() const;
  const LineTask& task() const;  // [line] (a zero-length line at the start for other paths)
  // The reference at task time t (s) from the scenario's path ([line], [waypoints], [circle]):
  // what Step tracks. Allocation-free.
  void Reference(double t, TaskReference& pos, OrientationReference& rot) const;
  const std::string& scheme() const;
  bool velocity_level() const;  // mke, mvn, pinv_mvn
  int num_joints() const;
  int frame_id() const;
  const ControllerCounters& counters() const;
  // The solver settings in use: the scenario's [solver], with network_dt = 1 / rate_hz.
  const qp::Settings& solver_settings() const;
  // True when t >= duration + hold: the caller may stop.
  bool Finished(double t) const;

  // Test hook: forces the next `ticks` solver results to be treated as failed (fallback path).
  void InjectSolverFailureForTest(int ticks);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lvi::control
