#pragma once
// Inversion-free solver for the unified QP: the paper's discrete-time primal-dual LVI
// iteration (Zhang, Ge & Lee 2004, eqs. 26-29) and nothing else. Design, measurements:
// docs/SOLVER.md, section "Inversion-free projection method".
//
//   u = [x; y], Omega = [xi-, xi+] x R^m, M = [[W, -J'], [J, 0]], q = [b; -d]   (26)-(27)
//   find u* in Omega: (u - u*)'(M u* + q) >= 0 for all u in Omega                (28)
//   residual e(u) = u - P_Omega(u - (M u + q))                                   (29)
//
// Only matrix-vector products with M and M' and the projection onto Omega (a clamp of x into
// the box): no factorisation, no least squares, no linear solve of any kind. This file and
// pc_solver.cc include only <Eigen/Core>; pc_solver.cc ends with a compile-time check that no
// Eigen decomposition module (Cholesky, LU, QR, SVD, Eigenvalues) was included
// (qp/inversion_free_check.h; ctest qp_inversion_free_guard_fires shows it fires).
//
// Two members of the projection-contraction family (PcSettings::variant):
//   k94Lvi      the paper's 94LVI step exactly: u <- u - rho (I + M') e(u),
//               rho = |e(u)|^2 / |(I + M') e(u)|^2.
//   kHeAdaptive (default) He's projection-contraction method with a self-adaptive step beta
//               (B. He, Appl. Math. Optim. 35:69-76, 1997; B. He, L.-Z. Liao, JOTA 112:111-128,
//               2002): u~ = P(u - beta F(u)), beta shrunk until beta |M (u - u~)| <= nu |u - u~|,
//               d = (u - u~) - beta M (u - u~), alpha = (u - u~)'d / |d|^2,
//               u <- P(u - relaxation alpha beta F(u~)); beta grows again when the test has slack.
// Anderson acceleration (PcSettings::anderson_memory = p > 0, default 16): the step above is
// the fixed-point map T; after each step u+ = T(u), f = u+ - u, the accelerated point is
// u_a = P_Omega(u+ - dG gamma), gamma = argmin |f - dF gamma|_2 over the last p differences
// dF, dG of f and u+ (Walker & Ni 2011; the safeguard as in Zhang, O'Donoghue & Boyd 2020):
// u_a replaces u+ only if its residual (29) is below u+'s and below 1e6 r0 (k + 1)^-(1 + 1e-6)
// (r0 the call's starting residual, k the points accepted so far: a summable bound, their
// D and epsilon). The p x p least-squares system is on
// the history of the iterates (a Gram matrix solved by a hand-written Cholesky), never on W
// or J: the method stays free of any factorisation of the QP's data. The history restarts at
// every Solve / SolveDerivative.
// Both run in the Jacobi-scaled space (x = D xs, D = diag(W)^-1/2; rows of J D scaled to unit
// norm), which keeps the box a box, and start from the previous tick's u (warm start).
//
// Stopping: the residual (29) in the original (unscaled) variables <= tolerance, or
// max_iterations iterations (an iteration cap, never a wall-clock cap: the same inputs give
// bit-identical outputs). No clock is read here; the caller times the call.
//
// xdot (SolveDerivative): the time derivative of the solution on the active set the last
// Solve identified, found by the same iteration on the differentiated KKT system (the
// equality-constrained QP min 1/2 v'Wv + g'v, J v = h, v_i = dxi_i/dt on the active bounds),
// warm-started from the previous tick's xdot. Still only matrix-vector products.
//
// Contract (as LviSolver's, docs/SOLVER.md): NaN/Inf in W, b, J, d, NaN in a bound, W_ii <= 0,
// wrong sizes -> kInvalidInput, x = y = 0, no iteration. Inverted box (xi-_i > xi+_i): x_i
// fixed at the midpoint, status kInfeasible. A QP with no feasible point (no x in the box
// with J x = d): every 4th iteration tests a Farkas certificate built from the iterates
// (w = d - J x and w = y: w'd > max over the box of w'J x proves infeasibility); when one
// holds beyond rounding the solve stops with kInfeasible, x = the last iterate (in the box),
// y = 0. The test cannot fire on a feasible QP (it is a proof, not a heuristic); an
// infeasible QP whose certificate the iterates do not reach within the cap still ends
// kMaxIterations (finite x, never NaN).
// No heap allocation in Solve/SolveDerivative (workspace sized in the constructor).

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "qp/qp_problem.h"
#include "qp/row_lift.h"
#include "qp/status.h"

namespace lvi::qp {

// PcSolver reports the library's one Status and Info (status.h). The old names are aliases
// kept for existing callers only (no new code uses them).
using PcStatus = Status;
using PcInfo = Info;

enum class PcVariant { k94Lvi, kHeAdaptive };
const char* ToString(PcVariant variant);  // "94lvi", "he_adaptive"

struct PcSettings {
  PcVariant variant = PcVariant::kHeAdaptive;
  double tolerance = 1e-9;            // residual (29), infinity norm, original variables
  double inaccurate_tolerance = 1e-6;
  int max_iterations = 10000;         // per Solve and per SolveDerivative
  bool warm_start = true;
  bool scaling = true;                // Jacobi scaling of x and unit rows of J
  // kHeAdaptive: beta shrinks while beta |M e| > nu |e|, grows by beta_grow when below mu |e|.
  double nu = 0.9;
  double mu = 0.4;
  double beta_grow = 1.5;
  double beta0 = 1.0;
  double relaxation = 1.8;            // in (0, 2)
  // Anderson acceleration (type II, safeguarded) of the fixed-point map u -> T(u), T = one
  // step of the variant above: memory p in [0, kMaxAndersonMemory], 0 = the plain iteration.
  int anderson_memory = 16;
  // Stall stop (0 = off, the library's default; the soft task sets it with its per-tick
  // budget): the Solve ends after it >= max(stall_window, kStallMinIterations) iterations when
  // the residual (29) is above inaccurate_tolerance and the residuals of the last
  // stall_window iterates spread by at most kStallSpread (max <= (1 + kStallSpread) min): the
  // iterate has stopped moving short of a usable answer. The box least-squares certificate is
  // tried first (an infeasible QP ends kInfeasible); otherwise the status is kMaxIterations
  // and stalled() is true.
  // Iteration-counted: deterministic. In [0, kMaxStallWindow].
  int stall_window = 0;
};

// Largest PcSettings::stall_window; the stall rule's spread and the iterations before it applies.
constexpr int kMaxStallWindow = 64;
constexpr double kStallSpread = 0.02;
constexpr int kStallMinIterations = 20;

// Largest PcSettings::anderson_memory (the history is sized once from it).
constexpr int kMaxAndersonMemory = 16;

class PcSolver {
 public:
  // Throws std::invalid_argument for n < 1, m < 0 or settings out of range.
  PcSolver(int n, int m, const PcSettings& settings = PcSettings());
  // With r inequality rows a- <= A x <= a+ (QpProblem::A): the same iteration on the lifted
  // LVI of row_lift.h (u = [x; s; y; lambda], Omega = box x [a-, a+] x R^(m+r)) by an inner
  // PcSolver of size (n + r, m + r); still only products with M and the projection.
  PcSolver(int n, int m, int r, const PcSettings& settings);

  const Info& Solve(const QpProblem& qp);
  // After a Solve of the same qp that returned kSolved or kInaccurate: xdot, the solution's
  // time derivative. g = dW/dt x + db/dt - dJ/dt' y (n), h = dd/dt - dJ/dt x (m), dlo / dhi the
  // bounds' derivatives (n). Returns the derivative system's info; xdot() = 0 unless it
  // converged (kSolved / kInaccurate).
  const Info& SolveDerivative(const QpProblem& qp, const Eigen::VectorXd& g,
                                const Eigen::VectorXd& h, const Eigen::VectorXd& dlo,
                                const Eigen::VectorXd& dhi);
  // The same from the QP's derivative: g = dW x + db - dJ'y, h = dd - dJ x (r = 0), or the
  // lifted derivative (row_lift.h) on the inner solver (r > 0; the overload above is then
  // kInvalidInput). Heap-free.
  const Info& SolveDerivative(const QpProblem& qp, const QpData& dqp);

  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& y() const { return y_; }
  const Eigen::VectorXd& xdot() const { return xdot_; }
  const Eigen::VectorXd& lambda() const { return lambda_; }  // r: the rows' multipliers
  const Info& info() const { return info_; }
  const Info& derivative_info() const { return dinfo_; }
  // The last Solve ended by the stall rule (PcSettings::stall_window), not by convergence,
  // a certificate or the iteration cap.
  bool stalled() const { return r_ > 0 ? inner_->stalled() : stalled_; }
  void Reset();  // forget the warm start (x, y, xdot, beta)
  // Start the next Solve from x (n), y (m), lambda (r) instead of the last iterate, with beta =
  // beta0 and no carried infeasibility (r > 0: the rows' slack s = A x of the last Solve's
  // rows, clamped to [a-, a+]). Wrong sizes or non-finite values: ignored. No allocation.
  void WarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                 const Eigen::VectorXd& lambda);
  const PcSettings& settings() const { return settings_; }
  int n() const { return n_; }
  int m() const { return m_; }
  int r() const { return r_; }

 private:
  bool Validate(const QpProblem& qp) const;
  void Scale(const QpProblem& qp);
  // F = M u + q in the scaled space for u = (xs, ys) and the linear term (bq, dq).
  void Apply(const double* xs, const double* ys, const double* bq, const double* dq, double* fx,
             double* fy) const;
  // Residual (29) in the original variables from the scaled iterate and its F.
  double ScaledResidual(const double* xs, const double* fx, const double* fy, const double* lo,
                        const double* hi, double* primal, double* dual) const;
  // The iteration on the scaled LVI with linear term (bq, dq) and box [lo, hi]; u in (xs, ys)
  // is the start and the result. Returns the iterations; fills info's residuals.
  // Stops at residual <= target or after `budget` iterations (added to info->iterations).
  // With `detect`, every kFarkasPeriod iterations also CertifiesInfeasible (then stops with
  // certified_infeasible_ set).
  int Iterate(const double* bq, const double* dq, const double* lo, const double* hi,
              double* xs, double* ys, double* beta, double target, int budget, Info* info,
              bool detect = false);
  // Iterate's loop, with or without Anderson (aon_).
  int Run(const double* bq, const double* dq, const double* lo, const double* hi, double* xs,
          double* ys, double* beta, double target, int budget, Info* info, bool detect,
          bool anderson);
  // True if w proves that no x in [lo, hi] has Js x = ds (Farkas: w'ds > sum_i
  // max(lo_i g_i, hi_i g_i), g = Js'w, beyond the rounding of those sums).
  bool FarkasHolds(const double* w, const double* lo, const double* hi) const;
  // FarkasHolds for the candidates built from the iterates (pc_solver.cc); `stalled` adds the
  // one from a short projected-gradient refinement of the box least-squares point.
  bool CertifiesInfeasible(const double* xs, const double* ys, const double* fy,
                           const double* lo, const double* hi, bool stalled);
  // The projected-gradient refinement behind the third candidate, from lsx_ (continued in
  // place); true when its point's residual proves infeasibility.
  bool RefineCertifies(const double* lo, const double* hi);
  // The stall rule (PcSettings::stall_window) after iteration it (>= 1) of a Run with
  // residual r.
  bool Stalls(double r, int it);
  void Finish(const QpProblem& qp, Info* info) const;
  // One step u <- T(u) of the chosen variant on the box [lo, hi] from u = (xs, ys) with
  // F(u) in fx_, fy_; false when no step can be taken (zero residual direction).
  bool Step(const double* lo, const double* hi, double* xs, double* ys, double* beta,
            Info* info);
  // Anderson: records the step uo -> u (uo in ao_), and moves u to the accelerated point when
  // that lowers the residual (then fx_, fy_, *r, *primal, *dual are the new point's).
  void Accelerate(const double* bq, const double* dq, const double* lo, const double* hi,
                  double beta, double* xs, double* ys, double* r, double* primal, double* dual,
                  Info* info);

  int n_, m_, r_ = 0;
  PcSettings settings_;
  Info info_, dinfo_;
  Eigen::VectorXd x_, y_, xdot_, lambda_;
  Eigen::VectorXd gq_, hq_;  // SolveDerivative(qp, dqp): g and h
  std::unique_ptr<RowLift> lift_;     // r > 0
  std::unique_ptr<PcSolver> inner_;   // r > 0: size (n + r, m + r)
  // Workspace (sized once). Row-major: scaled W (n x n), scaled J (m x n).
  std::vector<double> ws_, js_, bs_, ds_, lo_, hi_, dsc_, rsc_;
  std::vector<double> xs_, ys_, fx_, fy_, tx_, ty_, ex_, ey_, mx_, my_;
  std::vector<double> vx_, vy_, gb_, gd_, vlo_, vhi_, dxp_, dyp_;  // dxp_/dyp_: last derivative
  // CertifiesInfeasible: dual iterate at the last snapshot, least-squares scratch.
  std::vector<double> ysnap_, lsx_, lsp_, lsz_, lsr_;
  std::vector<double> lsorig_;  // original variables: the last certified tick's point
  bool last_infeasible_ = false;  // the last Solve proved infeasibility (lsorig_ is set)
  bool refine_first_ = false;     // refine at this Solve's first certificate test
  // Anderson history (N = n + m per column, p columns, circular), the previous step's u+ and f,
  // the step's start uo, the accelerated point and its F, the Gram system.
  std::vector<double> adg_, adf_, ag_, af_, ao_, aux_, auy_, afx_, afy_, agam_;
  // The Gram system's Cholesky factor (p x p, chronological order), the new column's inner
  // products, scratch of the update that drops the oldest column.
  std::vector<double> alanc_, arow_, adrop_;
  std::vector<double> a0x_, a0y_;  // Iterate's start, for the plain restart
  std::vector<signed char> apat_;  // clamp pattern of the last u+ (-1 lower, 0 free, +1 upper)
  double abeta_ = 0.0;             // beta of the last step
  double ar0_ = 0.0;               // residual at the start of the Run (the safeguard's scale)
  int aaccepted_ = 0;              // Anderson points accepted in the current Run
  int ahead_ = 0, acount_ = 0;
  bool aprev_ = false;
  bool aon_ = false;  // Anderson active in the current Iterate call
  std::vector<int> state_;  // -1 lower, 0 free, +1 upper (from the last Solve)
  double beta_ = 1.0, dbeta_ = 1.0;
  bool have_warm_ = false, have_dwarm_ = false, inverted_ = false, solved_ = false;
  bool certified_infeasible_ = false;  // the last Solve proved the QP infeasible
  bool refining_ = false;              // lsx_ holds this Solve's least-squares refinement
  bool stalled_ = false;               // the last Solve ended by the stall rule
  std::vector<double> stall_;          // residuals of the last stall_window iterations (ring)
};

}  // namespace lvi::qp
