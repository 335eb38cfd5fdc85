#pragma once
// Solver for the unified QP on the paper's LVI (eqs. 26-29). The default method is NOT the
// paper's solver: it is a primal-dual active-set (semismooth Newton) method on the LVI's
// projection equation with exact KKT solves by Cholesky factorisation (and safeguards).
// The paper's inversion-free discrete iteration is qp::PcSolver (pc_solver.h, method
// "projection"); its network (30) against the moving QP is qp::LviNetwork (lvi_network.h).
// The controller picks among the three with qp::QpSolver (qp_solver.h). docs/SOLVER.md.
//
//   u = [x; y], Omega = [xi-, xi+] x R^m, M = [[W, -J'], [J, 0]], q = [b; -d]   (26)-(27)
//   find u* in Omega: (u - u*)'(M u* + q) >= 0 for all u in Omega                (28)
//
// Four parts (OSQP / proxsuite style): Settings (every default here), a workspace sized
// once in the constructor, the solution (x, y, xdot), and Info per solve.
// No heap allocation inside Solve (tested with the malloc-level counter, tests/qp/lvi_solver_alloc_test.cc).

#include <chrono>
#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "qp/certificate.h"
#include "qp/qp_problem.h"
#include "qp/status.h"
#include "qp/row_lift.h"
#include "qp/schemes.h"

namespace lvi::qp {

struct Settings {
  // The method MakeSolver (solver.h) builds; LviSolver itself is the active-set method only.
  Method method = Method::kActiveSet;
  // Acceptance (one scale-aware test, as OSQP / ProxQP), in the original variables:
  //   primal:       max(|J x - d|_inf, box violation) <= tolerance + tolerance_rel * max(|J x|, |d|)
  //   stationarity: |x - P_box(x - nu)|_inf          <= tolerance + tolerance_rel * max(|W x|, |b|, |J'y|)
  // with nu = W x + b - J'y. The same primal test decides infeasibility (docs/SOLVER.md).
  double tolerance = 1e-9;             // eps_abs
  double tolerance_rel = 1e-9;         // eps_rel
  double inaccurate_tolerance = 1e-6;  // on Info::relative_residual, for kInaccurate
  int max_iterations = 10000;          // total iterations (all phases; the projection mode's cap)
  // Cap on the solve's CPU time (this thread's, so preemption by the OS does not count; steal
  // time of a VM may), checked in every loop of every phase from its first repeated step (0 = off). When it trips the answer
  // is the best point found that is inside the box (docs/SOLVER.md). A solve whose cap does
  // not trip is deterministic; one whose cap trips depends on the CPU's speed.
  double time_cap_us = 200.0;
  bool warm_start = true;
  // Network mode (eq. 30): gamma and the integration step per Solve call.
  double gamma = 1e4;
  double network_dt_s = 1e-3;            // s of network time per controller tick
  int network_substeps = 100;          // minimum Euler substeps per call
  int network_max_substeps = 100000;   // upper bound on the stability-driven substep count
  double network_settle_time_s = 0.0;    // qp::LviNetwork only: start-up settling, s (lvi_network.h)
  bool network_scaling = false;        // qp::LviNetwork only: run (30) on the Jacobi-scaled LVI
  // Active-set method ingredients (docs/SOLVER.md):
  bool scaling = true;        // Jacobi scaling D = diag(W)^-1/2 of x and unit rows of J
  int active_set_steps = 12;  // primal-dual active-set (KKT) solves before the exact fallback
  double rank_tolerance = 1e-10;  // KKT solve: pivoted-QR rank decision, relative to the first
                                  // pivot (dependency checks and phase 1 use 1e-13)
  // A lower limit above its upper one (box or row): true = kInvalidInput (the library's
  // contract); false = the variable is fixed at the midpoint and the status is kInfeasible
  // (the controller's choice: a joint past its limit, which the soft task then relaxes).
  bool inverted_limits_invalid = true;
  // ActiveSetSolver: outer proximal steps for a semidefinite W (docs/SOLVER.md), at most.
  int proximal_max_iterations = 50;
  // Info::solve_us of the active-set method (ActiveSetSolver, LviSolver::Solve): true = the
  // wall time of the call (two steady_clock reads, ~20 ns each); false = 0, no clock read, for
  // a caller that times the call itself (the benchmarks, as their peers: ProxQP's
  // compute_timings is off by default, qpOASES's hotstart without its cputime argument). The
  // answer is the same bits either way; the time cap (CPU time, read lazily) is unaffected.
  // The projection and network methods always measure.
  bool measure_solve_time = true;
};

// Iterations: one 94LVI projection step or one active-set KKT solve counts as one.
// Inverted box (xi_lower[i] > xi_upper[i], e.g. a joint already past a limit): that
// variable is fixed at the midpoint (xi_lower[i] + xi_upper[i]) / 2 (the point that
// violates both bounds least), the rest is solved as usual, and the status is kInfeasible.
// Infeasible QP (no x in the box meets J x = d within the primal tolerance): x minimises
// |J x - d|_2 over the box, ties broken by the objective (the QP with d replaced by the
// reachable J x), y = that QP's multipliers, status kInfeasible; never NaN.
// NaN/Inf in W, b, J, d (or NaN in a bound; +-inf bounds are allowed) or sizes that differ
// from (n, m): kInvalidInput, x = y = xdot = 0, no iteration.
//
// Inequality rows a- <= A x <= a+ (r > 0, the constructor's r; the QP must then carry exactly r
// rows): solved as the lifted QP of row_lift.h in z = [x; s] by an inner LviSolver of size
// (n + r, m + r); x, y as above, lambda() the rows' multipliers (>= 0 at an active lower side,
// <= 0 at an active upper side, 0 inactive). Rows with no common point with the box and J x = d
// (or a- > a+): status kInfeasible, as for the box (the row's slack is then fixed at the
// midpoint of an inverted row). Method kNetwork does not take rows (the constructor throws).
class LviSolver {
 public:
  LviSolver(int n, int m, const Settings& settings = Settings());
  LviSolver(int n, int m, int r, const Settings& settings);
  // Solves `qp`, warm-started from the previous solution when settings.warm_start.
  // xdot() is 0 in the discrete method (use the overload below), the network's dx/dt in kNetwork.
  const Info& Solve(const QpProblem& qp);
  // As Solve(qp), and in the discrete method also the exact sensitivity xdot of the
  // solution: the time derivative of the KKT system on the final active set, with
  // dqp holding dW/dt, db/dt, dJ/dt, dd/dt and dxi+-/dt (no numerical differentiation).
  const Info& Solve(const QpProblem& qp, const QpData& dqp);
  // As Solve, for a QP (and dqp) that already passed InputGate and DerivativeOk (the caller
  // is ActiveSetSolver, which checks them and times the call): no second input check, and
  // Info::solve_us = 0 (no clock read). The same answer as Solve, bit for bit. (Solve itself
  // reads the clock only with settings.measure_solve_time; else its solve_us is 0 too.)
  const Info& SolveAdmitted(const QpProblem& qp);
  const Info& SolveAdmitted(const QpProblem& qp, const QpData& dqp);
  const Eigen::VectorXd& x() const;
  const Eigen::VectorXd& y() const;
  // dx/dt of the solution along the problem's motion (for velocity-level schemes,
  // this is the joint acceleration). See the implementation header for how.
  const Eigen::VectorXd& xdot() const;
  const Eigen::VectorXd& lambda() const { return lambda_; }  // r: the rows' multipliers
  const Info& info() const;
  // The certificate (certificate.h) of the last answer on the QP it was given, with
  // settings().tolerance / tolerance_rel, when this solve already ran it (the rows' fast path
  // does, to accept its answer); nullptr otherwise. Lets ActiveSetSolver certify that answer
  // without computing the same certificate twice.
  const Certificate* certificate() const { return certificate_ok_ ? &certificate_ : nullptr; }
  // Answers of the rows' fast path that its square case gave (m + active rows = n, every bound
  // free: one QR, no reduced solve; lvi_solver.cc SquareRows) since construction.
  long square_solves() const { return square_solves_; }
  // Phase-2 walks since construction (the lifted solver's included) that took Schur steps
  // (lvi_solver.cc kSchurFromStep), and those of them redone from scratch because the Schur
  // walk did not end accepted.
  long schur_walks() const { return schur_walks_ + (inner_ ? inner_->schur_walks() : 0); }
  long schur_redos() const { return schur_redos_ + (inner_ ? inner_->schur_redos() : 0); }
  void Reset();  // forget the warm start
  // True from construction or Reset() until the next Solve: that solve starts from nothing
  // (no warm start), so it gives the same answer as Reset() then Solve.
  bool fresh() const { return fresh_; }
  // The next solves start from the previous solve's point, in phase 1 (feasibility, one step
  // when that point is feasible) then phase 2 (primal active set), without phase 0: for a QP
  // with the same constraints as the last one (ActiveSetSolver's proximal steps); the lifted
  // solver's with it. No allocation.
  void set_feasible_start(bool on) {
    feasible_start_ = on;
    if (inner_) inner_->set_feasible_start(on);
  }
  const Settings& settings() const { return settings_; }
  // The iteration cap of the next solves (Settings::max_iterations; >= 1, else
  // std::invalid_argument), the lifted solver's with it; no allocation (a caller's per-stage cap).
  void set_max_iterations(int max_iterations);
  int n() const { return n_; }
  int m() const { return m_; }
  int r() const { return r_; }

 private:
  // admitted: the input was checked by the caller (SolveAdmitted): no check, no timing.
  const Info& SolveImpl(const QpProblem& qp, const QpData* dqp, bool admitted);
  const Info& SolveRows(const QpProblem& qp, const QpData* dqp, bool admitted);  // r > 0
  bool Validate(const QpProblem& qp, const QpData* dqp) const;  // sizes, finite (QpInputOk)
  void FillInvalid();
  bool TimeUp();
  // One discrete solve's progress across its phases (SolveDiscrete and its steps).
  struct DiscreteRun {
    int iters = 0;            // iterations so far (all phases)
    bool done = false;        // a phase accepted its point
    double best = std::numeric_limits<double>::infinity();  // best phase-0 relative residual
    int feasible = 1;         // phase 1's answer: 1 feasible, 0 infeasible, 2 edge of reach, -1 stopped
    int reached = 0;          // last phase entered (Info::phase)
  };
  void SolveDiscrete(const QpProblem& qp);
  void StartActiveSet(bool warm);
  bool PhaseZero(DiscreteRun* run);
  void TargetD();  // w_.target = d, w_.ds its scaled copy (RelaxTarget's opposite)
  void RelaxTarget();
  void RunBoxLeastSquares(DiscreteRun* run);
  bool CanContinue(const DiscreteRun& run) const;
  void RunFeasibility(DiscreteRun* run);  // phase 1, retried from inside on a marginal miss
  void RunPhases(bool warm, DiscreteRun* run);
  void FallBackToBestPoint(const DiscreteRun& run);
  void FinishDiscrete(DiscreteRun* run);
  void SetStatus(bool accepted, bool infeasible);
  void ScaleProblem(const QpProblem& qp);
  bool KktFactor();     // reduced KKT on state_'s free set (rank-revealing); false if W_FF singular
  void KktBackSolve();  // with the factors: rhs_f_/rhs_m_ -> tvec_ (x free), rhs_m_ (y)
  bool KktSolve();      // factor + solve for the current bounds; fills xs_, ys_
  bool KktSolveDerivative(const QpData& dqp);  // fills xdot_
  bool Residual();      // of xs_/ys_ against target_; fills x_, y_, nu_, info_; true if accepted
  // Residual's rows part alone, for the last Residual's point against a changed target_ (N:
  // n at compile time or 0, as dense::WithFixedSize).
  template <int N>
  bool RowResidual();
  bool IdentifyActiveSet();              // from xs_, nu_; true if state_ changed
  void ProjectionStep();                 // one 94LVI step in the scaled space
  int RankOfFree();                      // rank of the scaled J on state_'s free columns
  int BoxLeastSquares(int* iters);       // 1 feasible, 0 infeasible, -1 stopped (cap)
  bool PrimalActiveSet(int* iters);      // from the feasible xls_; true if accepted
  // PrimalActiveSet's walk: each step's KKT system by KktSolve (a factorisation from scratch),
  // or, when schur_allowed, from step kSchurFromStep on by SchurSolve while it can (then
  // *used_schur = true).
  bool PrimalWalk(int* iters, bool schur_allowed, bool* used_schur);
  // Phase 2 of a cold (or feasible-start) solve, where the walk changes one bound per step:
  // the KKT system of each working set by the Schur complement of its fixed bounds S in the
  // all-free KKT matrix K0 = [[W, -J'], [J, 0]] (scaled), factorised once (KktFactor with
  // every variable free). A step then factorises only C = (K0^-1)_SS (|S| x |S|, positive
  // semidefinite, definite iff the working set is independent) by Cholesky.
  bool SchurStart();        // false: K0 not usable (W not PD, or J not of full row rank)
  bool KktStep(bool* schur);  // SchurSolve while *schur, else KktSolve (lvi_solver.cc)
  bool SchurSolve();        // w_.xs, w_.ys for w_.state; false: C not PD (no answer)
  void SchurColumn(int i);  // w_.schur.col of variable i, K0^-1 [e_i; 0] (once per phase 2)
  // K0^-1 applied to [w_.rhs_f; w_.rhs_m] (all free) plus the columns of S that make its S
  // part target_s (|S| values; nullptr = 0): into out (n + m).
  void SchurCombine(const double* base, const double* target_s, double* out);
  struct SchurFactor {  // SchurStart / SchurSolve's storage, sized once (Workspace::Resize)
    void Resize(int n, int m);
    std::vector<double> col;  // n x (n + m): K0^-1 [e_i; 0] at i (n + m), when have[i]
    std::vector<char> have;   // n
    std::vector<double> u0;   // n + m: K0^-1 [-bs; ds]
    std::vector<double> c;    // n x n: C, then its Cholesky factor (stride n)
    std::vector<double> v;    // n + m: a residual's K0^-1 image
    std::vector<double> nu;   // n: C^-1 (target_S - base_S)
    std::vector<double> tau;  // max(n, m) + 1: K0's Householder coefficients (RankOfFree
                              // overwrites w_.tau between steps)
    std::vector<int> set;     // n: the fixed variables S, in index order
    std::vector<int> state;   // n: SchurStart's copy of w_.state
    int k = 0;                // |S| of the last SchurSolve (C's size)
  };

  int n_, m_, r_ = 0;
  Settings settings_;
  Info info_;
  const QpProblem* qp_ = nullptr;
  Eigen::VectorXd x_, y_, xdot_, lambda_;
  // r > 0: the lifted QP and the solver of size (n + r, m + r) that solves it.
  std::unique_ptr<RowLift> lift_;
  std::unique_ptr<LviSolver> inner_;
  // r > 0, fast path: the previous solve's a active rows (-1 lower side, +1 upper, 0 inactive)
  // as equality rows of a QP of size (n, m + a), solved by reduced_[a] (one per count, all
  // sized in the constructor) from the previous solve's box set; accepted only if the inactive
  // rows hold and the active rows' multipliers have their sign (then it is the QP's KKT point),
  // else the lifted solve decides.
  bool FastRows(const QpProblem& qp);
  void BuildReduced(const QpProblem& qp, int act);  // reduced_qp_[act] from qp and row_of_
  bool SquareRows(const QpProblem& qp, int act);    // m + act = n, all free: one QR (lvi_solver.cc)
  std::vector<std::unique_ptr<LviSolver>> reduced_;
  std::vector<QpProblem> reduced_qp_;
  std::vector<int> row_state_, row_of_;  // row_of_[e]: the row behind equality m + e
  int last_reduced_ = 0;
  long square_solves_ = 0;       // square_solves()
  long schur_walks_ = 0, schur_redos_ = 0;  // schur_walks(), schur_redos()
  Certificate certificate_;      // FastRows' certificate of the answer it returned
  bool certificate_ok_ = false;  // certificate_ belongs to this solve's answer
  // Everything a solve works in, sized once by Resize (the constructor); nothing in Solve
  // allocates. "Scaled" = the Jacobi-scaled space of ScaleProblem: x = D xs, D = diag(W)^-1/2,
  // rows of J D scaled to unit norm by R (JacobiScaling, qp_problem.h). Matrices are row-major
  // raw buffers unless noted. n = variables, m = equality rows.
  struct Workspace {
    void Resize(int n, int m);
    // The scaled problem (ScaleProblem).
    std::vector<double> ws;      // n x n  D W D
    std::vector<double> js;      // m x n  R J D
    std::vector<double> bs;      // n      D b
    std::vector<double> ds;      // m      R d (or R times the reachable target)
    std::vector<double> lo, hi;  // n      scaled box D^-1 xi-+ (inverted box: midpoint)
    std::vector<double> lo0, hi0;  // n    the same box unscaled
    std::vector<double> dscale;  // n      D
    std::vector<double> rscale;  // m      R
    std::vector<double> target;  // m      the rows' target: d, or J x_ls when out of reach
    // Iterates and residual vectors (scaled).
    std::vector<double> xs, ys;  // n, m   current primal / equality-dual iterate
    std::vector<double> nu;      // n      D (W x + b - J'y), the box multipliers
    std::vector<double> nu_cert; // n      b + W x - J'y unscaled, in the certificate's order (CertificateTerms)
    std::vector<double> ex, ey;  // n, m   LVI residual e(u) (projection step, network)
    std::vector<double> gx, gy;  // n, m   (I + M')e, least-squares steps, R11 solves
    std::vector<double> best_x, best_y;  // n, m  best phase-0 / projection point so far
    // KKT factorisation (KktFactor / KktBackSolve).
    std::vector<double> chol;    // n x n  Cholesky factor L of W_FF (stride n)
    std::vector<double> xmat;    // n x max(m,1), column-major: X = L^-1 J_F', then its QR
    std::vector<double> tvec;    // n      the free part of the solve's x
    std::vector<double> rhs_f;   // n      right-hand side, free rows
    std::vector<double> rhs_m;   // m      right-hand side of the rows; y on return
    std::vector<double> fixed;   // n      values of the fixed (active) variables
    std::vector<double> tau;     // max(n,m)+1  Householder coefficients
    std::vector<double> qa;      // m x n, column-major: J_F for rank checks / least squares
    std::vector<double> ac;      // m x n  J D (rows unscaled) for phase 1
    std::vector<double> ev;      // m      R11' solve scratch
    std::vector<double> xls;     // n      phase 1's box least-squares point
    std::vector<double> xcur;    // n      phase 2's feasible iterate
    // Active sets (-1 lower, 0 free, +1 upper).
    std::vector<int> state;      // n      current working / active set
    std::vector<int> prev_state; // n      the previous solve's final set (warm start, xdot)
    std::vector<int> ls_state;   // n      phase 1's set
    std::vector<int> last_state; // n      phase 0: the set before the last update
    std::vector<int> two_ago;    // n      phase 0: two updates ago (2-cycle test); phase 2 skip marks
    std::vector<int> free_idx;   // n      indices of the free variables
    std::vector<int> perm, qperm;  // max(n,m)+1  column permutations of the pivoted QRs
    std::vector<char> no_release;  // n    bounds not to free again until a positive step
    std::vector<char> ls_factored; // n    phase 1: the free set whose QR qa holds (reused)
    SchurFactor schur;           // phase 2's factor of K0 (SchurStart)
    int nfree = 0;               // free variables in the last factorisation
    int rank = 0;                // numerical rank of X in the last factorisation
    bool diagonal = false;       // its W_FF was diagonal (+0 below it): chol holds the diagonal only
  };
  Workspace w_;
  double ptol_ = 0.0, dtol_ = 0.0;  // the last Residual()'s primal / stationarity tolerances
  // The last Residual()'s target-free part (original units): max |x|, the stationarity
  // residual, the box part of the primal residual, the dual scale and rounding floor.
  struct ResidualParts {
    double xabs_max = 0.0, dual = 0.0, box_primal = 0.0, dscale = 0.0, dfloor = 0.0;
  };
  ResidualParts res_;
  bool have_warm_ = false;          // a previous solve exists (warm start)
  bool fresh_ = true;               // no solve since construction / Reset (fresh())
  bool feasible_start_ = false;     // set_feasible_start
  bool prev_infeasible_ = false;    // the previous solve was out of reach
  bool inverted_ = false;           // this QP has an inverted box (xi-_i > xi+_i)
  double cpu_start_ns_ = -1.0;      // thread CPU time at the cap's start (TimeUp) in this solve, ns
  int time_checks_ = 0;
};

}  // namespace lvi::qp
