#pragma once
// Hard limits, soft task: the scheme's QP with the joint box xi+- kept hard and the task
// equality J x = d allowed to give way when the box cannot meet it (a target out of reach, a
// path at or near a singularity, a joint pressed against its bound).
//
//   exact:   the scheme's QP   min 1/2 x'Wx + b'x,  J x = d,  xi- <= x <= xi+   (eqs. 23-25)
//   relaxed: when that QP is infeasible,
//     stage 1 (task):   x1 = argmin 1/2 |J x - d|^2 + eps s (1/2 (x - x0)'W(x - x0) + b'x),
//                       xi- <= x <= xi+  (m = 0: a bound-constrained QP; s = |J|_F^2 / tr(W)
//                       puts the scheme term on the scale of J'J; x0 the relaxation target,
//                       0 unless set)
//     stage 2 (scheme): x2 = argmin 1/2 x'Wx + b'x,  J x = J x1,  xi- <= x <= xi+
//                       feasible by construction (x1 is in the box), so the scheme's own
//                       objective decides the freedom the task leaves.
//   The task metric is the Euclidean one of d's space (m/s^2 at acceleration level, m/s at
//   velocity level: the three position components share a unit). As eps -> 0 the stage-1
//   minimisers have one image J x = r* (the projection of d onto J(box), a convex set) and
//   stage 2 returns the scheme's optimum among the best task approximations (tested with
//   eps = 1e-9). Near a singularity eps grows to damping_max = 1e-2 (SoftTaskSettings): a
//   damped least squares on purpose, so that a task direction of small singular value sigma is
//   followed with a gain that falls to zero at the singularity instead of 1/sigma. Measured on
//   scenarios/reach.toml: with eps = 1e-6 throughout, the arm cycled through the elbow's
//   stretch singularity at full acceleration (+-10 rad/s^2, period ~0.7 s, for as long as the
//   target stayed out of reach); with the damping (and the controller's x0 = -task_kd qd) it
//   comes to rest at the reachable minimum.
//   If stage 2 does not solve (degenerate face, time cap), x = x1 (still in the box, the task
//   as close as it can be). Status "task_relaxed" (kTaskRelaxedName).
//
// Relaxation bounds (optional, SetRelaxationBounds): extra bounds that only the relaxed stages
// use, intersected with the box without ever inverting it (each is clipped to the other side of
// the QP's own box). The controller passes a damped form of the position limits there: a tick
// that gives the task up may as well be conservative about the limits.
//
// Inverted box (xi-[i] > xi+[i], the converted bounds of a joint contradict each other): no x
// meets the box; every stage then fixes that joint at the midpoint (the point that violates
// both bounds least, as LviSolver documents) and info.inverted_bounds counts the joints.
//
// Velocity-level schemes (Solve(qp, dqp)): xdot from the solver's exact sensitivity of each
// stage: stage 1 with dW1 = Jdot'J + J'Jdot + eps (sdot W + s Wdot), db1 = -(Jdot'd + J'ddot)
// + eps (sdot b + s bdot); stage 2 with d2dot = Jdot x1 + J x1dot. Where stage 2's active set
// leaves fewer than m free joints (its KKT sensitivity is undefined), xdot = x1dot.
//
// One ActiveSetSolver of size (n, m, r) solves both stages (stage 1 posed with its m task rows
// zero: J = 0, d = 0, rows 0 = 0 that the solver treats as dependent) and, when the scenario's
// method is active_set (the default), the scheme's QP too: one solver, one warm start that
// passes from the scheme's solve to stage 1, stage 2 and the next tick's scheme solve. With
// the projection method or the network the scheme's QP is solved by that method's own Solver
// (MakeSolver), the stages by the active-set solver, which reports infeasibility exactly. A
// solve of theirs that ends at its iteration cap is relaxed (stage 1 decides: a feasible QP
// comes back exactly); the projection's cap is a per-tick budget
// (SoftTaskSettings::projection_max_iterations) and a projection tick that reaches it is first
// solved by the active-set solver: solved, that is the tick's answer (status kCappedName);
// infeasible, the tick is relaxed. Every buffer sized in the
// constructor: no heap allocation in Solve. Pure code: no clock of its own (solve_us sums the
// solvers' Info), no LCM.

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <memory>

#include "qp/active_set_solver.h"
#include "qp/qp_problem.h"
#include "qp/schemes.h"
#include "qp/solver.h"

namespace lvi::qp {

// Status name of a relaxed solution (control_status_t.solver_status).
inline constexpr const char* kTaskRelaxedName = "task_relaxed";
// Status name of a tick whose projection solve reached its per-tick iteration budget and
// whose QP the active-set method then solved exactly (SoftTaskInfo::capped; not relaxed).
inline constexpr const char* kCappedName = "capped_exact";
// Status name of a tick whose projection solve reached its budget (or stalled) and whose QP
// the active-set method then found infeasible: relaxed as a kTaskRelaxedName tick is
// (SoftTaskInfo::relaxed), named apart so that every capped tick is counted.
inline constexpr const char* kCappedRelaxedName = "capped_relaxed";

struct SoftTaskSettings {
  bool enabled = true;     // false: the scheme's QP only (infeasible stays infeasible)
  // Weight eps of the scheme's term in stage 1, relative (see above), by closeness to a
  // singularity: rho = sigma_min(J)^2 / (|J|_F^2 / m) in [0, 1]; eps = epsilon where
  // rho >= singular_ratio, rising as (1 - rho / singular_ratio)^2 to damping_max at rho = 0
  // (variable damping, Nakamura & Hanafusa 1986 style). Treated as constant within a tick in xdot.
  double epsilon = 1e-6;
  double damping_max = 1e-2;
  double singular_ratio = 0.05;
  // Iteration cap of stage 2 (<= Settings::max_iterations; 0 = that), set on the one solver for
  // stage 2 only. On a degenerate face (J x = J x1 met by few points of the box) stage 2 can
  // take the solver's full budget; past the cap x = x1, whose eps term already follows the
  // scheme's objective.
  int stage2_max_iterations = 200;
  // Iteration cap per tick of the projection method's scheme solve (method "projection", with
  // enabled; <= Settings::max_iterations; 0 = that), set on its solver at construction, so
  // that no tick runs the projection to its 10 000-iteration cap. A tick that reaches it
  // (kMaxIterations, SoftTaskInfo::capped) is solved by the active-set method: solved, that is
  // the answer (status kCappedName); infeasible, the tick is relaxed (stages 1-2). Either way
  // the projection's next tick starts from this answer (Solver::WarmStart).
  // docs/SOLVER.md, "Projection: the per-tick budget".
  int projection_max_iterations = 100;
  // With that budget, the projection's stall rule (PcSettings::stall_window, 0 = off): a
  // tick whose residual (29) has stopped moving (spread <= 2 % over this many iterations,
  // after at least 20) is handed to the active-set method then, as a capped tick, instead of
  // at the budget. docs/SOLVER.md, "Projection: the per-tick budget".
  int projection_stall_window = 10;
};

struct SoftTaskInfo {
  Status status = Status::kInvalidInput;   // the scheme QP's own status (first solve)
  bool relaxed = false;                    // stages 1-2 produced x
  bool capped = false;                     // the scheme's solve (projection, network) ended at its cap
  bool usable = false;                     // x (and xdot) can be commanded
  Status stage1_status = Status::kInvalidInput;
  Status stage2_status = Status::kInvalidInput;
  bool stage2_used = false;                // false in a relaxed tick: x = x1
  int inverted_bounds = 0;                 // joints with xi- > xi+
  int iterations = 0;                      // summed over the solves of this call
  double kkt_residual = 0.0;               // of the solve whose x is returned
  double solve_us = 0.0;                   // summed over the solvers' own timing
  double task_residual = 0.0;              // |J x - d|_2 of the returned x (0 when exact)
  double epsilon = 0.0;                    // stage 1's eps this tick (0 when exact)
  // "solved", "inaccurate", ... (qp::ToString of status), kTaskRelaxedName, kCappedName or
  // kCappedRelaxedName.
  const char* status_name = "invalid_input";
};

// Stage 1 of the relaxation (exposed for tests): W1 = J'J + eps s W, b1 = -J'd + eps s b, the
// box of qp; qp1 sized (n, m1) for any m1 >= 0, its J and d set to zero (m1 rows 0 = 0; the
// solver sizes (n, m) of the scheme's QP serve stage 1 so). Returns s.
double BuildTaskLeastSquares(const QpProblem& qp, double epsilon, QpProblem& qp1);
// Its time derivative (velocity level): dqp1 sized (n, m1), its J and d set to zero.
void BuildTaskLeastSquaresDerivative(const QpProblem& qp, const QpData& dqp, double epsilon,
                                     QpData& dqp1);

class SoftTaskSolver {
 public:
  // n joints, m task rows, the solvers' settings (settings.method: the scheme's QP).
  SoftTaskSolver(int n, int m, const Settings& settings = Settings(),
                 const SoftTaskSettings& soft = SoftTaskSettings());
  // With r inequality rows (QpProblem::A, e.g. SchemeSettings::torque_rows): every stage keeps
  // them hard, as the box (the relaxation gives way on the task only).
  SoftTaskSolver(int n, int m, int r, const Settings& settings,
                 const SoftTaskSettings& soft = SoftTaskSettings());
  const SoftTaskInfo& Solve(const QpProblem& qp);
  // As Solve(qp), with xdot (velocity-level schemes).
  const SoftTaskInfo& Solve(const QpProblem& qp, const QpData& dqp);
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& xdot() const { return xdot_; }
  const SoftTaskInfo& info() const { return info_; }
  const SoftTaskSettings& soft_settings() const { return soft_; }
  // Extra bounds for the relaxed stages (size n; -inf/+inf = none, the default). They stay in
  // force until set again or cleared. No allocation.
  void SetRelaxationBounds(const Eigen::Ref<const Eigen::VectorXd>& lower,
                           const Eigen::Ref<const Eigen::VectorXd>& upper);
  void ClearRelaxationBounds();
  // Target x0 of stage 1's regulariser: eps s (1/2 (x - x0)'W(x - x0) + b'x) (default 0; the
  // controller passes -task_kd qd at the acceleration level, a damping of the motion the task
  // cannot use). Its time derivative is taken as 0 in xdot. Size n; no allocation.
  void SetRelaxationTarget(const Eigen::Ref<const Eigen::VectorXd>& x0);
  void Reset();  // forget every warm start
  // After a tick the controller could not use (Solver::ResetAfterFailure for the scheme's
  // solver: the network keeps its state; the active-set solver forgets its warm start).
  void ResetAfterFailure();
  const Settings& settings() const { return settings_; }

 private:
  const SoftTaskInfo& SolveImpl(const QpProblem& qp, const QpData* dqp);
  void Relax(const QpProblem& qp, const QpData* dqp);
  bool SolveExactly(const QpProblem& qp, const QpData* dqp);  // after a capped solve
  void Account(const Info& info);
  int CopyBox(const QpProblem& from, QpProblem& to) const;  // repairs an inverted box
  void CopyRows(const QpProblem& from, QpProblem& to) const;
  void CopyDerivativeRows(const QpData& from, QpData& to) const;  // absent or mis-sized: zero

  Solver& Scheme() { return other_ ? *other_ : solver_; }  // the scheme QP's solver

  int n_, m_, rows_ = 0;
  SoftTaskSettings soft_;
  Settings settings_;               // the scheme's (settings.method)
  ActiveSetSolver solver_;          // the stages, and the scheme's QP with active_set
  int full_cap_ = 0, stage2_cap_ = 0;  // solver_'s iteration cap: its own, stage 2's
  std::unique_ptr<Solver> other_;   // the scheme's QP with projection / network; else null
  QpProblem qp1_, qp2_;
  QpData dqp1_, dqp2_;
  double Epsilon(const QpProblem& qp);  // eps of this tick (see SoftTaskSettings)

  Eigen::VectorXd x_, xdot_, x1_, x1dot_, r_, r1_, target_, relax_lo_, relax_hi_;
  Eigen::MatrixXd jjt_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_;
  SoftTaskInfo info_;
};

}  // namespace lvi::qp
