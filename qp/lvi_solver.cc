// Discrete-time LVI primal-dual solver. Design and measurements: docs/SOLVER.md.
//
// Discrete method, in the Jacobi-scaled space xs = D^-1 x (D = diag(W)^-1/2), rows of J
// scaled to unit norm (R), so the box stays a box and W's diagonal is 1:
//   Phase 0. Primal-dual active set (semismooth Newton on the LVI's projection equation,
//      P_Omega(u - (M u + q)) = u) from the previous tick's active set: solve the
//      equality-constrained KKT system on the free variables exactly (Cholesky of W_FF, then a
//      Householder QR with column pivoting of X = L^-1 J_F', which reveals a rank-deficient J_F
//      and never squares cond(J)), accept by the scale-aware KKT test, else read the next set
//      off the projection. Almost every warm-started controller tick ends here after one or
//      two solves (cold, on hard QPs, most go on to the exact phases).
//   Phase 1. Box-constrained least squares min |J x - d|_2 over the box (primal active set with
//      rank-revealing QR steps, Bland's rule after a degenerate step, a just-freed bound never
//      re-added at zero step). Its optimum decides feasibility with the same primal tolerance.
//   Phase 2. Primal active set on the QP from that feasible point (for an infeasible QP: on
//      the QP with d replaced by the reachable J x): working set kept linearly independent
//      (dependency check by pivoted QR before a bound is added), Bland's rule after a
//      degenerate step, the just-freed bound never re-added at zero step. Finite; every
//      iterate is feasible, so a stop by the time cap returns a feasible point.
//   The paper's methods are ProjectionSolver (pc_solver.cc) and NetworkSolver (lvi_network.cc);
//   this file has no copy of either.
#include "common/clock/clock.h"
#include "qp/lvi_solver.h"
#include "qp/certificate.h"
#include "qp/certificate_terms.h"
#include "qp/dense_kernels.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace lvi::qp {
namespace {

using dense::ApplyReflector;
using dense::BackSub;
using dense::Cholesky;
using dense::CholeskyDiagonal;
using dense::DiagonalSub;
using dense::ForwardSub;
using dense::ForwardSubMany;
using dense::LowerIsPositiveZero;
using dense::PivotedQr;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rank decisions on J itself (dependency of a bound, phase 1's least-squares steps): only
// pivots at round-off level count as zero; the rows of J are unit-norm here or nearly.
constexpr double kDependencyTolerance = 1e-13;
// A cold phase 0 (no previous set) stops after this many KKT solves in a row without a new
// best relative residual: the primal-dual active set then wanders among sets (measured, cold
// hard QPs: of the phase-0 runs that end accepted, ~1.5-3 % get there only after such a
// stall; docs/dev/SOLVER-speed.md). Warm starts (every controller tick but the first) keep
// the full active_set_steps.
constexpr int kPhaseZeroStall = 3;
// Phase 1 ending infeasible within this factor of the primal tolerance is retried once from
// the box's interior (RunFeasibility). Measured (lvi_qp_bench --generate, chunks 2, 3): the
// two false `infeasible` ended 5.4x and 15x the tolerance away; the nearest truly infeasible
// QPs of the infeasible class (d 1e-6 relative beyond reach at the least) 660-1000x (chunk 1),
// which a 1e3 window would retry in vain (65 of 8000).
constexpr double kMarginalMiss = 1e2;

// Phase 2's walk (PrimalWalk) factorises each working set from scratch for its first
// kSchurFromStep steps, then (cold or feasible-start solves) by the Schur complement of K0
// (SchurStart: one factorisation of K0 and one back-solve per bound that joins): the short
// walks of most solves never pay for K0, the long ones (15-20 steps at the slowest) do.
constexpr int kSchurFromStep = 4;

double Clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

// A point strictly inside [lo, hi] (scaled units): the midpoint of a finite interval, one unit
// inside a one-sided one (x itself when already farther in), x when there is no bound; a
// fixed variable (lo = hi) stays at its value.
double InteriorPoint(double lo, double hi, double x) {
  const bool has_lo = lo > -kInf, has_hi = hi < kInf;
  if (has_lo && has_hi) return lo + 0.5 * (hi - lo);
  if (has_lo) return std::max(x, lo + 1.0);
  if (has_hi) return std::min(x, hi - 1.0);
  return x;
}

// The limit of row k at its active side (side < 0: the lower, else the upper).
double RowLimit(const QpProblem& qp, int k, int side) {
  return side < 0 ? qp.a_lower[k] : qp.a_upper[k];
}

// Wall time since t0, us.
double Elapsed(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

// The rows' fast path when its equality rows [J; A_act] (row_of[e]: the row behind equality
// m + e, side[k] < 0 its lower limit, > 0 its upper) are as many as the variables (m + act = n)
// and every bound is free: the QP's KKT point on that set is the unique solution of
//   [J; A_act] x = [d; a_act],   [J; A_act]' [y; lambda_act] = W x + b   (nu = 0),
// solved here by one Householder QR with column pivoting of X = [J; A_act]' (X P = Q R):
// R' (Q'x) = P'[d; a_act] and R (P'[y; lambda_act]) = Q'(W x + b). False (nothing usable) when
// X is rank-deficient (pivot <= rank_tol times the first) or the answer is not finite. xmat:
// n x n scratch (column-major), tau, perm: n + 1, h: n; x: n, yl: n ([y; lambda_act]).
bool SolveSquareRows(const QpProblem& qp, const int* row_of, const int* side, double rank_tol,
                     double* xmat, double* tau, int* perm, double* h, double* x, double* yl) {
  const int n = qp.n(), m = qp.m();
  auto limit = [&](int c) {  // right-hand side of equality c
    if (c < m) return qp.d[c];
    const int k = row_of[c - m];
    return RowLimit(qp, k, side[k]);
  };
  for (int c = 0; c < n; ++c) {
    double* col = xmat + static_cast<size_t>(c) * n;
    if (c < m) {
      for (int i = 0; i < n; ++i) col[i] = qp.J(c, i);
    } else {
      for (int i = 0; i < n; ++i) col[i] = qp.A(row_of[c - m], i);
    }
  }
  return dense::WithFixedSize(n, [&](auto n_const) {
    constexpr int N = decltype(n_const)::value;
    if (PivotedQr<N>(xmat, n, n, n, rank_tol, tau, perm) < n) return false;
    auto r_at = [xmat, n](int row, int col) { return xmat[static_cast<size_t>(col) * n + row]; };
    for (int j = 0; j < n; ++j) {  // R' w = P'[d; a_act], w = Q'x
      double s = limit(perm[j]);
      for (int p = 0; p < j; ++p) s -= r_at(p, j) * x[p];
      x[j] = s / r_at(j, j);
    }
    for (int j = n - 1; j >= 0; --j) ApplyReflector<N>(xmat, n, n, tau, j, x);  // x = Q w
    for (int i = 0; i < n; ++i) {  // h = W x + b
      double s = qp.b[i];
      for (int j = 0; j < n; ++j) s += qp.W(i, j) * x[j];
      h[i] = s;
    }
    for (int j = 0; j < n; ++j) ApplyReflector<N>(xmat, n, n, tau, j, h);  // h <- Q'h
    for (int j = n - 1; j >= 0; --j) {  // R u = Q'h, [y; lambda_act] = P u
      double s = h[j];
      for (int p = j + 1; p < n; ++p) s -= r_at(j, p) * h[p];
      h[j] = s / r_at(j, j);
    }
    bool finite = true;
    for (int j = 0; j < n; ++j) {
      yl[perm[j]] = h[j];
      finite &= std::isfinite(h[j]) && std::isfinite(x[j]);
    }
    return finite;
  });
}

}  // namespace

LviSolver::LviSolver(int n, int m, const Settings& settings) : n_(n), m_(m), settings_(settings) {
  if (n < 1) throw std::invalid_argument("LviSolver: expected n >= 1, got " + std::to_string(n));
  if (m < 0) throw std::invalid_argument("LviSolver: expected m >= 0, got " + std::to_string(m));
  if (!(settings.tolerance > 0.0))
    throw std::invalid_argument("LviSolver: expected tolerance > 0, got " +
                                std::to_string(settings.tolerance));
  if (!(settings.tolerance_rel >= 0.0))
    throw std::invalid_argument("LviSolver: expected tolerance_rel >= 0, got " +
                                std::to_string(settings.tolerance_rel));
  if (settings.max_iterations < 1)
    throw std::invalid_argument("LviSolver: expected max_iterations >= 1, got " +
                                std::to_string(settings.max_iterations));
  if (settings.network_substeps < 1)
    throw std::invalid_argument("LviSolver: expected network_substeps >= 1, got " +
                                std::to_string(settings.network_substeps));
  if (!(settings.time_cap_us >= 0.0))
    throw std::invalid_argument("LviSolver: expected time_cap_us >= 0, got " +
                                std::to_string(settings.time_cap_us));
  if (!(settings.rank_tolerance > 0.0 && settings.rank_tolerance < 1.0))
    throw std::invalid_argument("LviSolver: expected 0 < rank_tolerance < 1, got " +
                                std::to_string(settings.rank_tolerance));
  x_.setZero(n);
  y_.setZero(m);
  xdot_.setZero(n);
  w_.Resize(n, m);
}

LviSolver::LviSolver(int n, int m, int r, const Settings& settings) : LviSolver(n, m, settings) {
  if (r < 0) throw std::invalid_argument("LviSolver: expected r >= 0, got " + std::to_string(r));
  r_ = r;
  lambda_.setZero(r);
  if (r > 0) {
    lift_ = std::make_unique<RowLift>(n, m, r);
    inner_ = std::make_unique<LviSolver>(n + r, m + r, settings);
    Settings fast = settings;
    fast.max_iterations = 2;  // phase 0 only: two KKT solves at most, then the lifted solve
    for (int a = 0; a <= r; ++a) {
      reduced_.push_back(std::make_unique<LviSolver>(n, m + a, fast));
      reduced_qp_.emplace_back(n, m + a);
    }
    row_state_.assign(static_cast<size_t>(r), 0);
    row_of_.assign(static_cast<size_t>(r), 0);
  }
}

// The (n, m + act) QP of the fast path in reduced_qp_[act]: qp's W, b, box, J, d, and the
// active rows row_of_[0..act) as equalities at their active side. Whole-array copies (same
// sizes: no allocation), column by column for J's block.
void LviSolver::BuildReduced(const QpProblem& qp, int act) {
  const int m = m_;
  QpProblem& q = reduced_qp_[act];
  q.W = qp.W;
  q.b = qp.b;
  q.xi_lower = qp.xi_lower;
  q.xi_upper = qp.xi_upper;
  q.J.topRows(m) = qp.J;
  q.d.head(m) = qp.d;
  for (int e = 0; e < act; ++e) {
    const int k = row_of_[e];
    q.J.row(m + e) = qp.A.row(k);
    q.d[m + e] = RowLimit(qp, k, row_state_[k]);
  }
}

// FastRows' square case (SolveSquareRows): tried when m + act = n and the reduced solver would
// start with every bound free (its last box set all free, or none yet; no fixed variable), i.e.
// its first KKT solve would be this one; accepted, as every FastRows answer, only if the
// certificate passes on qp. Otherwise (rank-deficient, a bound or a sign violated) the reduced
// solver runs as before. Works in this solver's own workspace w_, which a solver with rows
// (r > 0: every solve goes to SolveRows) uses for nothing else.
bool LviSolver::SquareRows(const QpProblem& qp, int act) {
  const int n = n_, m = m_;
  const LviSolver& red = *reduced_[act];
  if (m + act != n) return false;
  for (int i = 0; i < n; ++i)
    if (red.w_.prev_state[i] != 0 || !(qp.xi_lower[i] < qp.xi_upper[i])) return false;
  if (!SolveSquareRows(qp, row_of_.data(), row_state_.data(), settings_.rank_tolerance,
                       w_.chol.data(), w_.tau.data(), w_.perm.data(), w_.rhs_f.data(),
                       x_.data(), w_.tvec.data()))
    return false;
  lambda_.setZero();
  for (int e = 0; e < act; ++e) lambda_[row_of_[e]] = w_.tvec[m + e];
  for (int k = 0; k < m; ++k) y_[k] = w_.tvec[k];
  certificate_ = Certify(qp, x_, y_, lambda_, settings_.tolerance, settings_.tolerance_rel);
  if (!certificate_.ok) return false;
  certificate_ok_ = true;
  info_ = Info();
  info_.status = Status::kSolved;
  info_.iterations = info_.kkt_solves = 1;
  info_.primal_residual = certificate_.primal;
  info_.dual_residual = certificate_.dual;
  info_.kkt_residual = std::max(certificate_.primal, certificate_.dual);
  info_.relative_residual = certificate_.relative;
  xdot_.setZero();
  ++square_solves_;
  return true;
}

bool LviSolver::FastRows(const QpProblem& qp) {
  const int m = m_, r = r_;
  int act = 0;
  for (int k = 0; k < r; ++k) {
    int& side = row_state_[k];
    if ((side < 0 && !std::isfinite(qp.a_lower[k])) || (side > 0 && !std::isfinite(qp.a_upper[k])))
      side = 0;
    if (side != 0) row_of_[act++] = k;
  }
  // Warm start: the box set of the last reduced solve (whatever its row count).
  LviSolver& red = *reduced_[act];
  if (act != last_reduced_) {
    const LviSolver& last = *reduced_[last_reduced_];
    red.w_.prev_state = last.w_.prev_state;  // same size n: no allocation
    red.have_warm_ = last.have_warm_;
    red.prev_infeasible_ = false;
    last_reduced_ = act;
  }
  if (SquareRows(qp, act)) return true;
  BuildReduced(qp, act);
  QpProblem& q = reduced_qp_[act];
  const Info& ri = red.SolveAdmitted(q);
  if (ri.status != Status::kSolved) return false;
  const Eigen::VectorXd& x = red.x();
  const Eigen::VectorXd& y = red.y();
  // Accepted only if (x, y, lambda) pass the certificate on the original QP (its inactive
  // rows met, the active rows' multipliers signed; absent limits never count): then it is the
  // QP's KKT point. Else the lifted solve decides.
  lambda_.setZero();
  for (int e = 0; e < act; ++e) lambda_[row_of_[e]] = y[m + e];
  y_ = y.head(m);
  certificate_ = Certify(qp, x, y_, lambda_, settings_.tolerance, settings_.tolerance_rel);
  if (!certificate_.ok) return false;
  certificate_ok_ = true;
  info_ = ri;
  x_ = x;
  xdot_.setZero();
  return true;
}

const Info& LviSolver::SolveRows(const QpProblem& qp, const QpData* dqp, bool admitted) {
  // solve_us: the wall time of the whole call (fast path and / or lifted solve, and the copies
  // into the reduced / lifted QP); 0 when admitted (the caller times it) or not measured
  // (settings.measure_solve_time). The inner solvers' QPs are built from an admitted QP, so
  // they are solved admitted (no check, no clock).
  using SteadyClock = std::chrono::steady_clock;
  const bool timed = !admitted && settings_.measure_solve_time;
  const auto t0 = timed ? SteadyClock::now() : SteadyClock::time_point();
  certificate_ok_ = false;
  if (!admitted &&
      (!QpInputOk(qp, n_, m_, r_) || (dqp != nullptr && !DerivativeOk(*dqp, n_, m_, r_)))) {
    info_ = Info();
    FillInvalid();
    lambda_.setZero();
  } else {
    const bool fast = dqp == nullptr && settings_.warm_start && !feasible_start_ && FastRows(qp);
    if (!fast) {
      lift_->Build(qp);
      const QpProblem& l = lift_->lifted();
      if (dqp != nullptr) lift_->BuildDerivative(qp, *dqp);
      info_ = dqp != nullptr ? inner_->SolveAdmitted(l, lift_->lifted_derivative())
                             : inner_->SolveAdmitted(l);
      x_ = inner_->x().head(n_);
      y_ = inner_->y().head(m_);
      xdot_ = inner_->xdot().head(n_);
      // A row is active when its slack is in the inner solver's final active set; an
      // inactive row's multiplier is zero (its round-off is dropped).
      const Eigen::VectorXd& yz = inner_->y();
      for (int k = 0; k < r_; ++k) {
        const int side = inner_->w_.prev_state[static_cast<size_t>(n_ + k)];
        row_state_[k] = side;
        lambda_[k] = side != 0 ? yz[m_ + k] : 0.0;
      }
    } else {
      for (int k = 0; k < r_; ++k)
        if (lambda_[k] == 0.0) row_state_[k] = 0;
    }
    int box = 0;  // the box bounds at x (the inner count includes the slacks)
    for (int i = 0; i < n_; ++i) box += x_[i] == qp.xi_lower[i] || x_[i] == qp.xi_upper[i];
    info_.active_bounds = box;
    info_.active_rows = fast ? certificate_.active_rows : ActiveRows(lambda_);  // the same count
    // (the fast path's certificate computed A x already: its row violation, the same bits)
    info_.row_violation = fast ? certificate_.row_violation : RowViolation(qp, x_);
  }
  info_.solve_us = timed ? Elapsed(t0) : 0.0;
  return info_;
}

void LviSolver::Workspace::Resize(int n, int m) {
  const auto nn = static_cast<size_t>(n), mm = static_cast<size_t>(m);
  const size_t mn1 = std::max<size_t>(mm, 1);
  ws.assign(nn * nn, 0.0);
  js.assign(mm * nn, 0.0);
  for (auto* v : {&bs, &lo, &hi, &lo0, &hi0, &dscale, &xs, &nu, &nu_cert, &ex, &gx, &best_x, &tvec, &rhs_f,
                  &fixed, &xls, &xcur})
    v->assign(nn, 0.0);
  for (auto* v : {&ds, &rscale, &ys, &ey, &gy, &best_y, &rhs_m, &target, &ev})
    v->assign(mm, 0.0);
  chol.assign(nn * nn, 0.0);
  xmat.assign(nn * mn1, 0.0);
  qa.assign(nn * mn1, 0.0);
  ac.assign(nn * mn1, 0.0);
  tau.assign(std::max(nn, mm) + 1, 0.0);
  state.assign(nn, 0);
  prev_state.assign(nn, 0);
  ls_state.assign(nn, 0);
  two_ago.assign(nn, 0);
  last_state.assign(nn, 0);
  free_idx.assign(nn, 0);
  perm.assign(std::max(nn, mm) + 1, 0);
  qperm.assign(std::max(nn, mm) + 1, 0);
  no_release.assign(nn, 0);
  ls_factored.assign(nn, 0);
  schur.Resize(n, m);
}

const Eigen::VectorXd& LviSolver::x() const { return x_; }
const Eigen::VectorXd& LviSolver::y() const { return y_; }
const Eigen::VectorXd& LviSolver::xdot() const { return xdot_; }
const Info& LviSolver::info() const { return info_; }

void LviSolver::set_max_iterations(int max_iterations) {
  if (max_iterations < 1)
    throw std::invalid_argument("LviSolver: expected max_iterations >= 1, got " +
                                std::to_string(max_iterations));
  settings_.max_iterations = max_iterations;
  if (inner_) inner_->set_max_iterations(max_iterations);
}

void LviSolver::Reset() {
  fresh_ = true;
  have_warm_ = false;
  prev_infeasible_ = false;
  std::fill(w_.prev_state.begin(), w_.prev_state.end(), 0);
  x_.setZero();
  y_.setZero();
  xdot_.setZero();
  lambda_.setZero();
  if (inner_) inner_->Reset();
  for (auto& red : reduced_) red->Reset();
  std::fill(row_state_.begin(), row_state_.end(), 0);
}

const Info& LviSolver::Solve(const QpProblem& qp) { return SolveImpl(qp, nullptr, false); }
const Info& LviSolver::Solve(const QpProblem& qp, const QpData& dqp) {
  return SolveImpl(qp, &dqp, false);
}
const Info& LviSolver::SolveAdmitted(const QpProblem& qp) { return SolveImpl(qp, nullptr, true); }
const Info& LviSolver::SolveAdmitted(const QpProblem& qp, const QpData& dqp) {
  return SolveImpl(qp, &dqp, true);
}

void LviSolver::FillInvalid() {
  x_.setZero();
  y_.setZero();
  xdot_.setZero();
  info_.status = Status::kInvalidInput;
  info_.kkt_residual = info_.primal_residual = info_.dual_residual = kInf;
  info_.relative_residual = kInf;
}

bool LviSolver::Validate(const QpProblem& qp, const QpData* dqp) const {
  if (!QpInputOk(qp, n_, m_)) return false;
  return dqp == nullptr ||
         (dqp->W.rows() == n_ && dqp->W.cols() == n_ && dqp->b.size() == n_ &&
          dqp->J.rows() == m_ && dqp->J.cols() == n_ && dqp->d.size() == m_ &&
          dqp->xi_lower.size() == n_ && dqp->xi_upper.size() == n_ && dqp->W.allFinite() &&
          dqp->b.allFinite() && dqp->J.allFinite() && dqp->d.allFinite());
}

const Info& LviSolver::SolveImpl(const QpProblem& qp, const QpData* dqp, bool admitted) {
  fresh_ = false;
  if (r_ > 0) return SolveRows(qp, dqp, admitted);
  using SteadyClock = std::chrono::steady_clock;
  const bool timed = !admitted && settings_.measure_solve_time;  // (else solve_us = 0)
  const auto t0 = timed ? SteadyClock::now() : SteadyClock::time_point();
  info_ = Info();
  certificate_ok_ = false;
  if (!admitted && !Validate(qp, dqp)) {
    FillInvalid();
    info_.solve_us = timed ? Elapsed(t0) : 0.0;
    return info_;
  }
  cpu_start_ns_ = -1.0;
  time_checks_ = 0;
  qp_ = &qp;
  for (int k = 0; k < m_; ++k) w_.target[k] = qp.d[k];
  SolveDiscrete(qp);
  // The last Residual's certificate (an infeasible answer is never certified: not kept).
  if (info_.status == Status::kInfeasible) certificate_ok_ = false;
  xdot_.setZero();
  if (dqp != nullptr &&
      (info_.status == Status::kSolved || info_.status == Status::kInaccurate)) {
    if (!KktSolveDerivative(*dqp)) xdot_.setZero();
  }
  qp_ = nullptr;
  info_.solve_us = timed ? Elapsed(t0) : 0.0;
  return info_;
}

// The time cap counts this thread's CPU time (CLOCK_THREAD_CPUTIME_ID), not wall time, so
// that a preempted solve does not trip it (and change the answer) on a loaded machine. That
// clock is a system call here (~0.5 us, more under load), so it is read only at every eighth
// check, and first at the eighth, which is the cap's start: a solve with fewer than eight
// checks (every normal tick, the infeasible ones included) never reads it; the cap then counts
// from up to seven loop steps after the first check.
bool LviSolver::TimeUp() {
  if (settings_.time_cap_us <= 0.0) return false;
  if ((++time_checks_ & 7) != 0) return false;
  const double now_ns = static_cast<double>(clock::ThreadCpuNs());
  if (cpu_start_ns_ < 0.0) {
    cpu_start_ns_ = now_ns;
    return false;
  }
  if (now_ns - cpu_start_ns_ <= 1e3 * settings_.time_cap_us) return false;
  info_.time_capped = true;
  return true;
}

void LviSolver::ScaleProblem(const QpProblem& qp) {
  inverted_ = false;
  JacobiScaling(qp, settings_.scaling, w_.dscale.data(), w_.rscale.data());
  // D = 1 (W's diagonal all 1, e.g. W = I, or no scaling): products and quotients by 1 are
  // exact, so the body instantiated with kUnit (D read as the constant 1, the compiler drops
  // the products) gives the scaled problem bit for bit, without them. N: n at compile time
  // (1..kFixedMax = 12) or 0 (any n), the same arithmetic (dense_kernels.h).
  bool unit = true;
  for (int i = 0; i < n_; ++i) unit &= w_.dscale[i] == 1.0;
  auto fill = [this, &qp](auto n_const, auto unit_const) {
    constexpr int N = decltype(n_const)::value;
    constexpr bool kUnit = decltype(unit_const)::value;
    const int n = N > 0 ? N : n_, m = m_;
    auto dscale = [this](int i) { return kUnit ? 1.0 : w_.dscale[i]; };
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) w_.ws[i * n + j] = dscale(i) * qp.W(i, j) * dscale(j);
    for (int k = 0; k < m; ++k) {
      for (int j = 0; j < n; ++j) w_.js[k * n + j] = w_.rscale[k] * qp.J(k, j) * dscale(j);
      w_.ds[k] = w_.rscale[k] * qp.d[k];
    }
    for (int i = 0; i < n; ++i) {
      double lo = qp.xi_lower[i], hi = qp.xi_upper[i];
      if (lo > hi) {
        lo = hi = 0.5 * (lo + hi);
        inverted_ = true;
      }
      w_.lo0[i] = lo;
      w_.hi0[i] = hi;
      w_.bs[i] = dscale(i) * qp.b[i];
      w_.lo[i] = lo / dscale(i);
      w_.hi[i] = hi / dscale(i);
    }
  };
  dense::WithFixedSize(n_, [&fill, unit](auto n_const) {
    if (unit) {
      fill(n_const, std::true_type{});
    } else {
      fill(n_const, std::false_type{});
    }
  });
}

// Reduced KKT on the free set F (scaled space):  W_FF xF - J_F' y = rf,  J_F xF = rm.
// W_FF = L L' (Cholesky); X = L^-1 J_F' (nf x m) is factorised by Householder QR with column
// pivoting, X P = Q R, with numerical rank r (pivots below rank_tolerance * the first are
// dropped). This solves rank-deficient J_F (a basic y, the unique x when rm is consistent)
// and works on X itself, so cond(J) is not squared as in the Schur complement X'X.
bool LviSolver::KktFactor() {
  const int n = n_, m = m_;
  w_.nfree = 0;
  for (int i = 0; i < n; ++i)
    if (w_.state[i] == 0) w_.free_idx[w_.nfree++] = i;
  // NF: the free count at compile time (1..kFixedMax = 12), or 0 (any): the same arithmetic (dense_kernels.h).
  return dense::WithFixedSize(w_.nfree, [this, n, m](auto nf_const) {
    constexpr int NF = decltype(nf_const)::value;
    const int nf = NF > 0 ? NF : w_.nfree;
    // A diagonal W_FF (+0 off the diagonal, e.g. MAN's W = I): the diagonal kernels, the same bits.
    const bool diagonal = LowerIsPositiveZero<NF>(w_.ws.data(), nf, n, w_.free_idx.data());
    w_.diagonal = diagonal;  // (for KktBackSolve)
    if (diagonal) {
      for (int a = 0; a < nf; ++a) w_.chol[a * n + a] = w_.ws[w_.free_idx[a] * (n + 1)];
      if (nf > 0 && !CholeskyDiagonal<NF>(w_.chol.data(), nf, n)) return false;
    } else {
      for (int a = 0; a < nf; ++a)
        for (int c = 0; c <= a; ++c) w_.chol[a * n + c] = w_.ws[w_.free_idx[a] * n + w_.free_idx[c]];
      if (nf > 0 && !Cholesky<NF>(w_.chol.data(), nf, n)) return false;
    }
    w_.rank = 0;
    if (m == 0 || nf == 0) return true;
    // w_.xmat column-major by constraint: w_.xmat[k * n + a].
    for (int k = 0; k < m; ++k) {
      double* col = &w_.xmat[static_cast<size_t>(k) * n];
      for (int a = 0; a < nf; ++a) col[a] = w_.js[k * n + w_.free_idx[a]];
      if (diagonal) DiagonalSub<NF>(w_.chol.data(), nf, n, col);
    }
    if (!diagonal) ForwardSubMany<NF>(w_.chol.data(), nf, n, w_.xmat.data(), m, n);
    w_.rank = PivotedQr<NF>(w_.xmat.data(), nf, m, n, settings_.rank_tolerance, w_.tau.data(),
                            w_.perm.data());
    return true;
  });
}

// With z = L' xF and t = L^-1 rf the system is z - X y = t, X' z = rm. In Q's basis
// (zt = Q'z, tt = Q't): R11' zt1 = (P'rm)_1..r, zt2 = tt2, R11 (P'y)_1..r = zt1 - tt1, (P'y)_r.. = 0.
// Writes xF into w_.tvec[0..nf) and y into w_.rhs_m.
void LviSolver::KktBackSolve() {
  dense::WithFixedSize(w_.nfree, [this](auto nf_const) {  // NF as in KktFactor
    constexpr int NF = decltype(nf_const)::value;
    const int n = n_, m = m_, nf = NF > 0 ? NF : w_.nfree, r = w_.rank;
    double* t = w_.tvec.data();
    for (int a = 0; a < nf; ++a) t[a] = w_.rhs_f[a];
    // KktFactor's choice of kernels (the factorisation chol holds): its diagonal only, or L.
    const bool diagonal = w_.diagonal;
    if (nf > 0 && diagonal) DiagonalSub<NF>(w_.chol.data(), nf, n, t);
    if (nf > 0 && !diagonal) ForwardSub<NF>(w_.chol.data(), nf, n, t);
    if (m > 0) {
      const double* xm = w_.xmat.data();
      for (int j = 0; j < r; ++j) ApplyReflector<NF>(xm, nf, n, w_.tau.data(), j, t);  // t <- Q't
      double* h = w_.ev.data();
      for (int j = 0; j < r; ++j) {  // zt1 = R11'^-1 (P'rm)_1..r
        double s = w_.rhs_m[w_.perm[j]];
        for (int p = 0; p < j; ++p) s -= xm[static_cast<size_t>(j) * n + p] * h[p];
        h[j] = s / xm[static_cast<size_t>(j) * n + j];
      }
      for (int j = 0; j < r; ++j) {  // c = zt1 - tt1 into w_.gy, zt1 into t
        w_.gy[j] = h[j] - t[j];
        t[j] = h[j];
      }
      for (int j = r - 1; j >= 0; --j) {  // R11 w = c
        double s = w_.gy[j];
        for (int p = j + 1; p < r; ++p) s -= xm[static_cast<size_t>(p) * n + j] * w_.gy[p];
        w_.gy[j] = s / xm[static_cast<size_t>(j) * n + j];
      }
      for (int k = 0; k < m; ++k) w_.rhs_m[k] = 0.0;
      for (int j = 0; j < r; ++j) w_.rhs_m[w_.perm[j]] = w_.gy[j];
      for (int j = r - 1; j >= 0; --j)  // z = Q zt
        ApplyReflector<NF>(xm, nf, n, w_.tau.data(), j, t);
    }
    if (nf > 0 && diagonal) DiagonalSub<NF, true>(w_.chol.data(), nf, n, t);
    if (nf > 0 && !diagonal) BackSub<NF>(w_.chol.data(), nf, n, t);
  });
}

bool LviSolver::KktSolve() {
  if (!KktFactor()) return false;
  // N: n at compile time (1..kFixedMax = 12), or 0 (any n): the same arithmetic (dense_kernels.h).
  dense::WithFixedSize(n_, [this](auto n_const) {
    constexpr int N = decltype(n_const)::value;
    const int n = N > 0 ? N : n_, m = m_;
    for (int i = 0; i < n; ++i)
      w_.fixed[i] = w_.state[i] < 0 ? w_.lo[i] : (w_.state[i] > 0 ? w_.hi[i] : 0.0);
    const int nf = w_.nfree;
    const bool any_fixed = nf < n;  // (all free, the common warm tick: nothing to subtract)
    for (int a = 0; a < nf; ++a) {
      const int i = w_.free_idx[a];
      double s = -w_.bs[i];
      if (any_fixed)
        for (int j = 0; j < n; ++j)
          if (w_.state[j] != 0) s -= w_.ws[i * n + j] * w_.fixed[j];
      w_.rhs_f[a] = s;
    }
    for (int k = 0; k < m; ++k) {
      double s = w_.ds[k];
      if (any_fixed)
        for (int j = 0; j < n; ++j)
          if (w_.state[j] != 0) s -= w_.js[k * n + j] * w_.fixed[j];
      w_.rhs_m[k] = s;
    }
    KktBackSolve();
    for (int i = 0; i < n; ++i) w_.xs[i] = w_.fixed[i];
    for (int a = 0; a < nf; ++a) w_.xs[w_.free_idx[a]] = w_.tvec[a];
    for (int k = 0; k < m; ++k) w_.ys[k] = w_.rhs_m[k];
    // One step of iterative refinement when the equality rows are not met to near round-off
    // (ill-conditioned J_F: the first solve is accurate only to ~eps cond): same factors,
    // right-hand side = the residuals of both block rows.
    if (m > 0 && nf > 0) {
      double rmax = 0.0, dmax = 0.0;
      for (int k = 0; k < m; ++k) {
        double r = w_.ds[k];
        for (int j = 0; j < n; ++j) r -= w_.js[k * n + j] * w_.xs[j];
        w_.rhs_m[k] = r;
        rmax = std::max(rmax, std::abs(r));
        dmax = std::max(dmax, std::abs(w_.ds[k]));
      }
      if (rmax > 1e-13 * (1.0 + dmax)) {
        for (int a = 0; a < nf; ++a) {
          const int i = w_.free_idx[a];
          double r = -w_.bs[i];
          for (int j = 0; j < n; ++j) r -= w_.ws[i * n + j] * w_.xs[j];
          for (int k = 0; k < m; ++k) r += w_.js[k * n + i] * w_.ys[k];
          w_.rhs_f[a] = r;
        }
        KktBackSolve();
        for (int a = 0; a < nf; ++a) w_.xs[w_.free_idx[a]] += w_.tvec[a];
        for (int k = 0; k < m; ++k) w_.ys[k] += w_.rhs_m[k];
      }
    }
  });
  return true;
}

// Differentiating the KKT system on the final active set in time (scaled space, D and R
// held fixed): Ws xsd - Js' ysd = -(Wsd xs + bsd - Jsd' ys) on free rows,
// Js xsd = dsd - Jsd xs, xsd_i = dxi_i / D_i on active bounds.
bool LviSolver::KktSolveDerivative(const QpData& dqp) {
  const int n = n_, m = m_;
  for (int i = 0; i < n; ++i) w_.state[i] = w_.prev_state[i];
  if (!KktFactor()) return false;
  // w_.fixed holds the active bounds' scaled derivatives.
  for (int i = 0; i < n; ++i) {
    double v = 0.0;
    if (w_.state[i] < 0) v = dqp.xi_lower[i];
    if (w_.state[i] > 0) v = dqp.xi_upper[i];
    if (inverted_ && w_.lo[i] == w_.hi[i]) v = 0.5 * (dqp.xi_lower[i] + dqp.xi_upper[i]);
    w_.fixed[i] = std::isfinite(v) ? v / w_.dscale[i] : 0.0;
  }
  const int nf = w_.nfree;
  for (int a = 0; a < nf; ++a) {
    const int i = w_.free_idx[a];
    // -(Wdot x + bdot - Jdot' y)_i in the original space, times D_i.
    double s = dqp.b[i];
    for (int j = 0; j < n; ++j) s += dqp.W(i, j) * x_[j];
    for (int k = 0; k < m; ++k) s -= dqp.J(k, i) * y_[k];
    s = -w_.dscale[i] * s;
    for (int j = 0; j < n; ++j)
      if (w_.state[j] != 0) s -= w_.ws[i * n + j] * w_.fixed[j];
    w_.rhs_f[a] = s;
  }
  for (int k = 0; k < m; ++k) {
    double s = dqp.d[k];
    for (int j = 0; j < n; ++j) s -= dqp.J(k, j) * x_[j];
    s *= w_.rscale[k];
    for (int j = 0; j < n; ++j)
      if (w_.state[j] != 0) s -= w_.js[k * n + j] * w_.fixed[j];
    w_.rhs_m[k] = s;
  }
  KktBackSolve();
  for (int i = 0; i < n; ++i) xdot_[i] = w_.dscale[i] * w_.fixed[i];
  for (int a = 0; a < nf; ++a) xdot_[w_.free_idx[a]] = w_.dscale[w_.free_idx[a]] * w_.tvec[a];
  return true;
}

// KKT residuals of the scaled iterate (w_.xs, w_.ys) in the original space against w_.target (d,
// or the reachable J x for an infeasible QP); writes x_, y_, w_.nu (scaled multipliers
// D (W x + b - J'y)) and the tolerances ptol_, dtol_. True when both tests pass. The part
// that does not depend on the target (x_, y_, nu, the stationarity test, the box part of the
// primal residual) is kept in res_ for RowResidual.
bool LviSolver::Residual() {
  // N: n at compile time (1..kFixedMax = 12), or 0 (any n): the same arithmetic.
  return dense::WithFixedSize(n_, [this](auto n_const) {
    constexpr int N = decltype(n_const)::value;
    const QpProblem& qp = *qp_;
    const int n = N > 0 ? N : n_, m = m_;
    double xabs_max = 0.0;
    for (int i = 0; i < n; ++i) {
      // Points clamped in the scaled box come back within rounding of the original one: snap.
      double v = w_.dscale[i] * w_.xs[i];
      const double lo = w_.lo0[i], hi = w_.hi0[i];
      if (v < lo && lo - v <= 1e-13 * (1.0 + std::abs(lo))) v = lo;
      if (v > hi && v - hi <= 1e-13 * (1.0 + std::abs(hi))) v = hi;
      x_[i] = v;
      xabs_max = std::max(xabs_max, std::abs(v));
    }
    for (int k = 0; k < m; ++k) y_[k] = w_.rscale[k] * w_.ys[k];
    double dual = 0.0, primal = 0.0, wx_max = 0.0, b_max = 0.0, jty_max = 0.0, dfloor = 0.0;
    for (int i = 0; i < n; ++i) {
      double wx = 0.0, jty = 0.0, sum_abs = std::abs(qp.b[i]);
      double nuc = qp.b[i];  // the certificate's nu, its own sum (CertificateTerms)
      for (int j = 0; j < n; ++j) {
        const double t = qp.W(i, j) * x_[j];
        wx += t;
        nuc += t;
        sum_abs += std::abs(t);
      }
      for (int k = 0; k < m; ++k) {
        const double t = qp.J(k, i) * y_[k];
        jty += t;
        nuc -= t;
        sum_abs += std::abs(t);
      }
      w_.nu_cert[i] = nuc;
      dfloor = std::max(dfloor, sum_abs);
      const double nu = wx + qp.b[i] - jty;
      wx_max = std::max(wx_max, std::abs(wx));
      b_max = std::max(b_max, std::abs(qp.b[i]));
      jty_max = std::max(jty_max, std::abs(jty));
      w_.nu[i] = w_.dscale[i] * nu;
      const double lo = w_.lo0[i], hi = w_.hi0[i];
      dual = std::max(dual, std::abs(x_[i] - Clamp(x_[i] - nu, lo, hi)));
      primal = std::max(primal, std::max(lo - x_[i], x_[i] - hi));
    }
    res_.xabs_max = xabs_max;
    res_.dual = dual;
    res_.box_primal = primal;
    res_.dscale = std::max(wx_max, std::max(b_max, jty_max));
    res_.dfloor = dfloor;
    return RowResidual<N>();
  });
}

// The rest of Residual: the rows' part against w_.target, the tolerances, the test and the
// certificate, from res_ and the x_, y_, nu of the last Residual. Called alone (the target
// changed, the point did not) it gives what Residual would, bit for bit: the same values
// combined in the same order.
template <int N>
bool LviSolver::RowResidual() {
  const QpProblem& qp = *qp_;
  const int n = N > 0 ? N : n_, m = m_;
  double primal = res_.box_primal;
  double jx_max = 0.0, d_max = 0.0, pfloor = 0.0;
  bool target_is_d = true;
  for (int k = 0; k < m; ++k) {
    double jx = 0.0, sum_abs = std::abs(w_.target[k]);
    for (int j = 0; j < n; ++j) {
      const double t = qp.J(k, j) * x_[j];
      jx += t;
      sum_abs += std::abs(t);
    }
    pfloor = std::max(pfloor, sum_abs);
    jx_max = std::max(jx_max, std::abs(jx));
    d_max = std::max(d_max, std::abs(w_.target[k]));
    primal = std::max(primal, std::abs(jx - w_.target[k]));
    target_is_d &= w_.target[k] == qp.d[k];
  }
  const double pscale = std::max(jx_max, d_max), dscale = res_.dscale, dual = res_.dual;
  // Plus the rounding floor: a sum of terms t_j is known to ~(terms) eps sum |t_j|, so no
  // test can ask for less (it matters when cancellation is large: multipliers ~1e6 or more).
  const double eps_round = 4.0 * (n + m + 1) * std::numeric_limits<double>::epsilon();
  ptol_ = settings_.tolerance + settings_.tolerance_rel * pscale + eps_round * pfloor;
  dtol_ = settings_.tolerance + settings_.tolerance_rel * dscale + eps_round * res_.dfloor;
  info_.primal_residual = primal;
  info_.dual_residual = dual;
  info_.kkt_residual = std::max(primal, dual);
  info_.relative_residual = std::max(primal / (1.0 + pscale), dual / (1.0 + dscale));
  const bool accepted = primal <= ptol_ && dual <= dtol_;
  // An accepted answer's certificate (certificate_terms.h) from these sums: maxima of the same
  // values (in any order: the same bits), the primal scale with |x| too; the box part of
  // `primal` is the certificate's (absent bounds are infinite here, never violated) unless the
  // box is inverted. Valid while x_, y_ stay this call's (SolveImpl, FinishDiscrete).
  certificate_ok_ = accepted && target_is_d && !inverted_;
  if (certificate_ok_) {
    CertificateTerms terms;
    terms.pscale = std::max(pscale, res_.xabs_max);
    terms.pfloor = pfloor;
    terms.primal = primal;
    terms.dscale = dscale;
    terms.dfloor = res_.dfloor;
    terms.nu = w_.nu_cert.data();
    certificate_ = CertifyFromTerms(qp, x_, terms, settings_.tolerance, settings_.tolerance_rel);
  }
  return accepted;
}

bool LviSolver::IdentifyActiveSet() {
  bool changed = false;
  for (int i = 0; i < n_; ++i) {
    const double z = w_.xs[i] - w_.nu[i];
    int s = 0;
    if (w_.lo[i] == w_.hi[i] || z <= w_.lo[i]) {
      s = -1;
    } else if (z >= w_.hi[i]) {
      s = 1;
    }
    changed |= s != w_.state[i];
    w_.state[i] = s;
  }
  return changed;
}

// Numerical rank of the scaled J restricted to w_.state's free columns (pivoted QR).
int LviSolver::RankOfFree() {
  const int n = n_, m = m_;
  if (m == 0) return 0;
  int nf = 0;
  for (int i = 0; i < n; ++i) {
    if (w_.state[i] != 0) continue;
    double* col = &w_.qa[static_cast<size_t>(nf) * m];
    for (int k = 0; k < m; ++k) col[k] = w_.js[k * n + i];
    ++nf;
  }
  if (nf == 0) return 0;
  return PivotedQr(w_.qa.data(), m, nf, m, kDependencyTolerance, w_.tau.data(), w_.qperm.data());
}

// Phase 1: min 1/2 |A x - d|_2^2 over the box, A = J D (original rows, scaled columns), by a
// primal active-set method from w_.xls (in the box). Each step is the basic least-squares
// solution on the free columns (pivoted QR of A_F, rank-revealing, no regularisation); a
// blocking bound joins the working set; at a face minimiser the bound whose gradient points
// most inward (Bland: the lowest index, once a zero-length step has happened) is freed; a
// bound freed and blocking again at zero step (round-off) is put back and not freed again
// until a step of positive length. Stops as soon as the primal test of Residual() holds
// (returns 1), or at the optimum with the residual above it (0: infeasible), or at its
// budget or the time cap (-1). w_.xls stays in the box and |A x - d| never increases.
// Hot start: when the previous solve ended out of reach and this one runs phase 1 first (the
// second case of RunPhases), the bounds that phase 1 ended on then (w_.ls_state, kept) start
// at their new values: on a slowly moving QP the first step is then already on the optimum's
// face (one QR instead of a walk from the previous point's bounds). The optimum is the same;
// the path, and so the last bits of x_ls, may differ from a start at the previous point.
int LviSolver::BoxLeastSquares(int* iters) {
  const int n = n_, m = m_;
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < n; ++j) w_.ac[k * n + j] = w_.js[k * n + j] / w_.rscale[k];
  const bool hot = settings_.warm_start && have_warm_ && prev_infeasible_ && !feasible_start_;
  for (int i = 0; i < n; ++i) {
    const int s = w_.ls_state[i];
    if (hot && s < 0 && w_.lo[i] != -kInf) w_.xls[i] = w_.lo[i];
    if (hot && s > 0 && w_.hi[i] != kInf) w_.xls[i] = w_.hi[i];
    w_.xls[i] = Clamp(w_.xls[i], w_.lo[i], w_.hi[i]);
    w_.ls_state[i] = w_.lo[i] == w_.hi[i] || w_.xls[i] == w_.lo[i] ? -1 : (w_.xls[i] == w_.hi[i] ? 1 : 0);
    w_.no_release[i] = 0;
  }
  int just_freed = -1, full_steps = 0, qr_rank = 0;
  bool bland = false, at_min = false, met = false, restarted = false, factored = false;
  const int cap = 8 * n + 10;  // the restart below can need a second pass
  for (int step = 0; step < cap; ++step) {
    if (*iters >= settings_.max_iterations || TimeUp()) return met ? 2 : -1;
    ++*iters;
    // The zero-step re-add rule covers only the step right after a release.
    const int freed_last = just_freed;
    just_freed = -1;
    // The residual in extended precision: near a thin reachable set (ill-conditioned J) the
    // gradient A'e is of the order of the rounding of e in double, and its signs decide.
    double emax = 0.0, axmax = 0.0, dmax = 0.0, e2 = 0.0;
    for (int k = 0; k < m; ++k) {
      long double axl = 0.0L;
      for (int j = 0; j < n; ++j)
        axl += static_cast<long double>(qp_->J(k, j)) *
               (static_cast<long double>(w_.dscale[j]) * static_cast<long double>(w_.xls[j]));
      const double ax = static_cast<double>(axl);
      const double e = static_cast<double>(static_cast<long double>(w_.target[k]) - axl);
      w_.ey[k] = e;
      emax = std::max(emax, std::abs(e));
      axmax = std::max(axmax, std::abs(ax));
      dmax = std::max(dmax, std::abs(w_.target[k]));
      e2 += e * e;
    }
    // Feasible when the primal test holds; but go on to within 1e-3 of it (or the optimum)
    // so that phase 2, which keeps J x where this leaves it, does not start at its edge.
    const double ptol = settings_.tolerance + settings_.tolerance_rel * std::max(axmax, dmax);
    if (emax <= 1e-3 * ptol) return 1;
    met = emax <= ptol;
    if (!at_min) {
      // The QR of A_F depends on the free set only: after a step that left it unchanged (a
      // full step, the face's refinement) the factor in qa / tau / qperm is reused (the same
      // bits as factorising the same columns again).
      bool same_free = factored;
      for (int i = 0; i < n && same_free; ++i) same_free = (w_.ls_state[i] == 0) == (w_.ls_factored[i] != 0);
      int nf = 0;
      for (int i = 0; i < n; ++i) {
        w_.gx[i] = 0.0;
        if (w_.ls_state[i] != 0) continue;
        if (!same_free) {
          double* col = &w_.qa[static_cast<size_t>(nf) * m];
          for (int k = 0; k < m; ++k) col[k] = w_.ac[k * n + i];
        }
        w_.free_idx[nf++] = i;
      }
      if (nf > 0) {
        if (!same_free) {
          qr_rank = PivotedQr(w_.qa.data(), m, nf, m, kDependencyTolerance, w_.tau.data(),
                              w_.qperm.data());
          for (int i = 0; i < n; ++i) w_.ls_factored[i] = w_.ls_state[i] == 0;
          factored = true;
        }
        const int r = qr_rank;
        for (int k = 0; k < m; ++k) w_.gy[k] = w_.ey[k];
        for (int j = 0; j < r; ++j) ApplyReflector(w_.qa.data(), m, m, w_.tau.data(), j, w_.gy.data());
        for (int j = r - 1; j >= 0; --j) {
          double s = w_.gy[j];
          for (int p = j + 1; p < r; ++p) s -= w_.qa[static_cast<size_t>(p) * m + j] * w_.gy[p];
          w_.gy[j] = s / w_.qa[static_cast<size_t>(j) * m + j];
        }
        for (int j = 0; j < r; ++j) w_.gx[w_.free_idx[w_.qperm[j]]] = w_.gy[j];
      }
      double pmax = 0.0, xmax = 1.0;
      for (int i = 0; i < n; ++i) {
        pmax = std::max(pmax, std::abs(w_.gx[i]));
        xmax = std::max(xmax, std::abs(w_.xls[i]));
      }
      if (pmax > 1e-14 * xmax) {
        double alpha = 1.0;
        int block = -1, side = 0;
        for (int a = 0; a < nf; ++a) {
          const int i = w_.free_idx[a];
          const double p = w_.gx[i];
          if (p < 0.0 && w_.xls[i] + alpha * p < w_.lo[i]) {
            alpha = std::max(0.0, (w_.lo[i] - w_.xls[i]) / p);
            block = i;
            side = -1;
          } else if (p > 0.0 && w_.xls[i] + alpha * p > w_.hi[i]) {
            alpha = std::max(0.0, (w_.hi[i] - w_.xls[i]) / p);
            block = i;
            side = 1;
          }
        }
        if (block >= 0 && block == freed_last && alpha <= 0.0) {
          // The variable just freed (its gradient points inward) is pushed outward by the
          // face step: that step is not accurate enough here (nearly dependent columns).
          // Take the exact minimising step along that coordinate alone (strict descent); if
          // that does not move it either, put it back and do not free it again for now.
          const int i = block;
          double ae = 0.0, aa = 0.0;
          for (int k = 0; k < m; ++k) {
            ae += w_.ac[k * n + i] * w_.ey[k];
            aa += w_.ac[k * n + i] * w_.ac[k * n + i];
          }
          const double xi = aa > 0.0 ? Clamp(w_.xls[i] + ae / aa, w_.lo[i], w_.hi[i]) : w_.xls[i];
          if (xi != w_.xls[i]) {
            w_.xls[i] = xi;
            w_.ls_state[i] = xi == w_.lo[i] ? -1 : (xi == w_.hi[i] ? 1 : 0);
            std::fill(w_.no_release.begin(), w_.no_release.end(), 0);
            at_min = false;
            continue;
          }
          w_.ls_state[block] = side;
          w_.no_release[block] = 1;
          at_min = true;
          continue;
        }
        for (int a = 0; a < nf; ++a) {
          const int i = w_.free_idx[a];
          w_.xls[i] = Clamp(w_.xls[i] + alpha * w_.gx[i], w_.lo[i], w_.hi[i]);
        }
        if (block >= 0) {
          w_.xls[block] = side < 0 ? w_.lo[block] : w_.hi[block];
          w_.ls_state[block] = side;
        }
        if (alpha > 0.0) {
          std::fill(w_.no_release.begin(), w_.no_release.end(), 0);
        } else {
          bland = true;
        }
        // A full step reaches the face's minimiser up to the QR's round-off (~eps cond(A_F));
        // one more step on the same face refines it, then the face counts as minimised.
        full_steps = block < 0 ? full_steps + 1 : 0;
        at_min = full_steps >= 4;
        continue;
      }
    }
    at_min = false;
    full_steps = 0;
    // At the minimum on this face: free the bound whose gradient points inward.
    const double enorm = std::sqrt(e2);
    int rel = -1;
    double best = 0.0;
    for (int i = 0; i < n; ++i) {
      if (w_.ls_state[i] == 0 || w_.lo[i] == w_.hi[i] || w_.no_release[i]) continue;
      double g = 0.0, an = 0.0;
      for (int k = 0; k < m; ++k) {
        g -= w_.ac[k * n + i] * w_.ey[k];
        an += w_.ac[k * n + i] * w_.ac[k * n + i];
      }
      an = std::sqrt(an);
      const double v = w_.ls_state[i] < 0 ? -g : g;  // > 0: moving inward decreases |A x - d|
      if (!(v > 1e-12 * an * enorm)) continue;
      if (bland) {
        rel = i;
        break;
      }
      if (v / an > best) {
        best = v / an;
        rel = i;
      }
    }
    if (rel < 0 && emax > ptol && emax <= 1e3 * ptol && !restarted) {
      // An optimum by first-order signs that misses the tolerance by less than 1000x. Near a
      // thin reachable set (cond(J) ~ 1e8) those signs are at the 1e-17 level and can hide a
      // descent that needs several bounds freed at once: free every bound once and go on
      // (monotone, so this cannot lose what was found). A clear miss (a target out of reach,
      // the common infeasible tick) is not re-checked.
      restarted = true;
      for (int i = 0; i < n; ++i)
        if (w_.lo[i] != w_.hi[i]) w_.ls_state[i] = 0;
      std::fill(w_.no_release.begin(), w_.no_release.end(), 0);
      bland = false;
      continue;
    }
    // The optimum: one tolerance decides. Within it but not exact (2): the target is at the
    // edge of reach, and phase 2 works on the reachable target J x.
    if (rel < 0) return emax <= ptol ? 2 : 0;
    w_.ls_state[rel] = 0;
    just_freed = rel;
  }
  return met ? 2 : -1;
}

// Phase 2: primal active-set method on the QP from the feasible point w_.xls (in the box,
// J x = w_.target). The working set starts with the bounds phase 1 ended on, each kept only if
// it is linearly independent of J and the bounds before it (rank of J_F unchanged), so the
// multipliers are unique. Each step minimises on the working set (KktSolve) and moves
// towards that minimiser until a bound blocks; a blocking bound that would make the working
// set dependent is a round-off artefact (its step component is zero in exact arithmetic) and
// is skipped. At a minimiser: accepted by Residual(), or the bound with the most wrong-signed
// multiplier (Bland: the lowest index, once a zero-length step has happened) is freed; a
// bound freed and blocking again at zero step is put back and not freed again until a step
// of positive length. Every iterate w_.xcur is feasible. True when accepted.
void LviSolver::SchurFactor::Resize(int n, int m) {
  const auto nn = static_cast<size_t>(n), nm = static_cast<size_t>(n + m);
  col.assign(nn * nm, 0.0);
  have.assign(nn, 0);
  u0.assign(nm, 0.0);
  c.assign(nn * nn, 0.0);
  v.assign(nm, 0.0);
  nu.assign(nn, 0.0);
  tau.assign(std::max(n, m) + 1, 0.0);
  set.assign(nn, 0);
  state.assign(nn, 0);
}

// K0 = [[Ws, -Js'], [Js, 0]] by KktFactor with every variable free (w_.state kept),
// u0 = K0^-1 [-bs; ds]; no column of K0^-1 yet.
bool LviSolver::SchurStart() {
  const int n = n_, m = m_;
  SchurFactor& f = w_.schur;
  std::copy(w_.state.begin(), w_.state.end(), f.state.begin());
  std::fill(w_.state.begin(), w_.state.end(), 0);
  const bool ok = KktFactor() && w_.rank == m;
  std::copy(f.state.begin(), f.state.end(), w_.state.begin());
  if (!ok) return false;
  std::copy(w_.tau.begin(), w_.tau.end(), f.tau.begin());
  f.k = 0;
  for (int i = 0; i < n; ++i) w_.rhs_f[i] = -w_.bs[i];
  for (int k = 0; k < m; ++k) w_.rhs_m[k] = w_.ds[k];
  SchurCombine(nullptr, nullptr, f.u0.data());
  std::fill(f.have.begin(), f.have.end(), 0);
  return true;
}

void LviSolver::SchurColumn(int i) {
  SchurFactor& f = w_.schur;
  const int n = n_, nm = n_ + m_;
  std::fill(w_.rhs_f.begin(), w_.rhs_f.end(), 0.0);
  std::fill(w_.rhs_m.begin(), w_.rhs_m.end(), 0.0);
  w_.rhs_f[i] = 1.0;
  std::copy(f.tau.begin(), f.tau.end(), w_.tau.begin());
  KktBackSolve();
  double* col = &f.col[static_cast<size_t>(i) * nm];
  for (int a = 0; a < n; ++a) col[a] = w_.tvec[a];
  for (int k = 0; k < m_; ++k) col[n + k] = w_.rhs_m[k];
  f.have[i] = 1;
}

// base == nullptr: base = K0^-1 [w_.rhs_f; w_.rhs_m] first (KktBackSolve on K0's factor).
// Then out = base + sum_b nu_b col(S_b) with C nu = target_S - base_S (C's factor in f.c), so
// that out's S part is target_S in exact arithmetic: the KKT solution on the working set.
void LviSolver::SchurCombine(const double* base, const double* target_s, double* out) {
  SchurFactor& f = w_.schur;
  const int n = n_, m = m_, nm = n + m;
  if (base == nullptr) {
    std::copy(f.tau.begin(), f.tau.end(), w_.tau.begin());
    KktBackSolve();
    for (int a = 0; a < n; ++a) out[a] = w_.tvec[a];
    for (int k = 0; k < m; ++k) out[n + k] = w_.rhs_m[k];
    base = out;
  } else if (base != out) {
    std::copy(base, base + nm, out);
  }
  const int ks = f.k;
  if (ks == 0) return;
  double* nu = f.nu.data();
  for (int a = 0; a < ks; ++a) nu[a] = (target_s ? target_s[a] : 0.0) - out[f.set[a]];
  dense::ForwardSub(f.c.data(), ks, n, nu);
  dense::BackSub(f.c.data(), ks, n, nu);
  for (int b = 0; b < ks; ++b) {
    const double* col = &f.col[static_cast<size_t>(f.set[b]) * nm];
    const double t = nu[b];
    for (int e = 0; e < nm; ++e) out[e] += t * col[e];
  }
}

// The KKT solution on w_.state's working set (as KktSolve: fixed variables exactly at their
// bounds; one refinement step when a block row's residual is above round-off).
bool LviSolver::SchurSolve() {
  SchurFactor& f = w_.schur;
  const int n = n_, m = m_, nm = n + m;
  int ks = 0;
  for (int i = 0; i < n; ++i) {
    if (w_.state[i] == 0) continue;
    f.set[ks++] = i;
    if (!f.have[i]) SchurColumn(i);
    w_.fixed[i] = w_.state[i] < 0 ? w_.lo[i] : w_.hi[i];
  }
  f.k = ks;
  for (int a = 0; a < ks; ++a)
    for (int b = 0; b <= a; ++b) f.c[a * n + b] = f.col[static_cast<size_t>(f.set[b]) * nm + f.set[a]];
  if (ks > 0 && !dense::Cholesky(f.c.data(), ks, n)) return false;
  double* xy = f.v.data();
  for (int a = 0; a < ks; ++a) w_.gx[a] = w_.fixed[f.set[a]];
  SchurCombine(f.u0.data(), w_.gx.data(), xy);
  for (int i = 0; i < n; ++i) w_.xs[i] = w_.state[i] != 0 ? w_.fixed[i] : xy[i];
  for (int k = 0; k < m; ++k) w_.ys[k] = xy[n + k];
  // Residuals of both block rows (free rows of the stationarity, the equality rows), each
  // against the size of its terms.
  bool refine = false;
  for (int i = 0; i < n; ++i) {
    w_.rhs_f[i] = 0.0;
    if (w_.state[i] != 0) continue;
    double r = -w_.bs[i], mag = std::abs(w_.bs[i]);
    for (int j = 0; j < n; ++j) {
      r -= w_.ws[i * n + j] * w_.xs[j];
      mag += std::abs(w_.ws[i * n + j] * w_.xs[j]);
    }
    for (int k = 0; k < m; ++k) {
      r += w_.js[k * n + i] * w_.ys[k];
      mag += std::abs(w_.js[k * n + i] * w_.ys[k]);
    }
    w_.rhs_f[i] = r;
    refine |= std::abs(r) > 1e-13 * (1.0 + mag);
  }
  for (int k = 0; k < m; ++k) {
    double r = w_.ds[k], mag = std::abs(w_.ds[k]);
    for (int j = 0; j < n; ++j) {
      r -= w_.js[k * n + j] * w_.xs[j];
      mag += std::abs(w_.js[k * n + j] * w_.xs[j]);
    }
    w_.rhs_m[k] = r;
    refine |= std::abs(r) > 1e-13 * (1.0 + mag);
  }
  if (refine) {
    SchurCombine(nullptr, nullptr, xy);
    for (int i = 0; i < n; ++i)
      if (w_.state[i] == 0) w_.xs[i] += xy[i];
    for (int k = 0; k < m; ++k) w_.ys[k] += xy[n + k];
  }
  return true;
}

// One KKT solve on w_.state's working set: by SchurSolve while *schur, else (and from a
// failed SchurSolve on: K0's factor is gone with KktSolve's) by KktSolve.
bool LviSolver::KktStep(bool* schur) {
  if (*schur && SchurSolve()) return true;
  *schur = false;
  return KktSolve();
}

// Cold (or feasible-start) solves walk with SchurSolve's steps; a walk that way that does not
// end accepted is redone from its start by factorisations from scratch (KktSolve), as a warm
// solve's is, so the Schur steps never decide a status the scratch walk would not.
bool LviSolver::PrimalActiveSet(int* iters) {
  const bool cold = !(settings_.warm_start && have_warm_);
  bool used_schur = false;
  const bool accepted = PrimalWalk(iters, cold || feasible_start_, &used_schur);
  schur_walks_ += used_schur;
  // (A walk stopped by the time cap or the iteration budget is not redone.)
  if (accepted || !used_schur || info_.time_capped || *iters >= settings_.max_iterations)
    return accepted;
  ++schur_redos_;
  return PrimalWalk(iters, false, &used_schur);
}

bool LviSolver::PrimalWalk(int* iters, bool schur_allowed, bool* used_schur) {
  const int n = n_;
  for (int i = 0; i < n; ++i) {
    w_.xcur[i] = w_.xls[i];
    w_.state[i] = w_.lo[i] == w_.hi[i] ? -1 : 0;
    w_.no_release[i] = 0;
  }
  const int rj = RankOfFree();
  bool any = false;
  for (int i = 0; i < n; ++i)
    if (w_.lo[i] != w_.hi[i] && w_.ls_state[i] != 0) {
      w_.state[i] = w_.ls_state[i];
      any = true;
    }
  if (any && RankOfFree() < rj) {  // dependent: rebuild greedily in index order
    for (int i = 0; i < n; ++i)
      if (w_.lo[i] != w_.hi[i]) w_.state[i] = 0;
    for (int i = 0; i < n; ++i) {
      if (w_.lo[i] == w_.hi[i] || w_.ls_state[i] == 0) continue;
      w_.state[i] = w_.ls_state[i];
      if (RankOfFree() < rj) w_.state[i] = 0;
    }
  }
  bool schur = false;  // this step by SchurSolve
  int just_freed = -1;
  bool bland = false;
  const int cap = 5 * n + 10;
  for (int step = 0; step < cap; ++step) {
    if (*iters >= settings_.max_iterations || TimeUp()) return false;
    ++*iters;
    ++info_.kkt_solves;
    const int freed_last = just_freed;  // the zero-step rule covers the step after a release
    just_freed = -1;
    if (schur_allowed && step == kSchurFromStep) *used_schur = schur = SchurStart();
    if (!KktStep(&schur)) return false;
    double pmax = 0.0, xmax = 1.0;
    for (int i = 0; i < n; ++i) {
      pmax = std::max(pmax, std::abs(w_.xs[i] - w_.xcur[i]));
      xmax = std::max(xmax, std::abs(w_.xcur[i]));
      w_.two_ago[i] = 0;  // here: excluded from the ratio test
    }
    double alpha = 1.0;
    int block = -1, side = 0;
    if (pmax > 1e-14 * xmax) {
      for (;;) {
        alpha = 1.0;
        block = -1;
        for (int i = 0; i < n; ++i) {
          if (w_.state[i] != 0 || w_.two_ago[i]) continue;
          const double p = w_.xs[i] - w_.xcur[i];
          if (p < 0.0 && w_.xcur[i] + alpha * p < w_.lo[i]) {
            alpha = std::max(0.0, (w_.lo[i] - w_.xcur[i]) / p);
            block = i;
            side = -1;
          } else if (p > 0.0 && w_.xcur[i] + alpha * p > w_.hi[i]) {
            alpha = std::max(0.0, (w_.hi[i] - w_.xcur[i]) / p);
            block = i;
            side = 1;
          }
        }
        if (block < 0 || (block == freed_last && alpha <= 0.0)) break;
        w_.state[block] = side;  // dependency check before adding the bound
        const bool dependent = m_ > 0 && RankOfFree() < rj;
        w_.state[block] = 0;
        if (!dependent) break;
        w_.two_ago[block] = 1;
      }
    }
    if (block >= 0) {
      if (block == freed_last && alpha <= 0.0) {
        w_.state[block] = side;
        w_.no_release[block] = 1;
        continue;
      }
      for (int i = 0; i < n; ++i)
        if (w_.state[i] == 0)
          w_.xcur[i] = Clamp(w_.xcur[i] + alpha * (w_.xs[i] - w_.xcur[i]), w_.lo[i], w_.hi[i]);
      w_.xcur[block] = side < 0 ? w_.lo[block] : w_.hi[block];
      w_.state[block] = side;
      if (alpha > 0.0) {
        std::fill(w_.no_release.begin(), w_.no_release.end(), 0);
      } else {
        bland = true;
      }
      continue;
    }
    for (int i = 0; i < n; ++i) w_.xcur[i] = w_.xs[i] = Clamp(w_.xs[i], w_.lo[i], w_.hi[i]);
    if (Residual()) {
      if (!schur) return true;
      // Accepted on a Schur step: the answer is this working set's factorisation from scratch
      // (the scratch walk's arithmetic on the same set); if that one does not pass, the caller
      // redoes the walk from scratch.
      ++info_.kkt_solves;
      if (!KktSolve()) return false;
      for (int i = 0; i < n; ++i) w_.xcur[i] = w_.xs[i] = Clamp(w_.xs[i], w_.lo[i], w_.hi[i]);
      return Residual();
    }
    int rel = -1;
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
      if (w_.state[i] == 0 || w_.lo[i] == w_.hi[i] || w_.no_release[i]) continue;
      const double nu = w_.nu[i] / w_.dscale[i];  // original units, as dtol_
      const double v = w_.state[i] < 0 ? -nu : nu;
      if (!(v > dtol_)) continue;
      if (bland) {
        rel = i;
        break;
      }
      if (v > worst) {
        worst = v;
        rel = i;
      }
    }
    if (rel < 0) return false;  // no bound to free, yet not accepted (round-off)
    w_.state[rel] = 0;
    just_freed = rel;
  }
  return false;
}

// The discrete method: scale, then the phases (file comment) until one accepts, then the
// answer in the original variables with its status. Each step below is one function.
void LviSolver::SolveDiscrete(const QpProblem& qp) {
  ScaleProblem(qp);
  const bool warm = settings_.warm_start && have_warm_;
  StartActiveSet(warm);
  DiscreteRun run;
  RunPhases(warm, &run);  // (PhaseZero reads have_warm_ as this solve's: set after)
  have_warm_ = true;
  info_.phase = run.reached;
  if (!run.done) FallBackToBestPoint(run);
  FinishDiscrete(&run);
}

// The first working set: the previous solve's (warm) or all free; fixed variables (lo = hi)
// at their bound; never a bound at infinity.
void LviSolver::StartActiveSet(bool warm) {
  for (int i = 0; i < n_; ++i) {
    int& s = w_.state[i];
    s = warm ? w_.prev_state[i] : 0;
    if (w_.lo[i] == w_.hi[i]) s = -1;
    if ((s < 0 && w_.lo[i] == -kInf) || (s > 0 && w_.hi[i] == kInf)) s = 0;
  }
}

// Phase 0: primal-dual active set from the current working set. Keeps the best point (by
// relative residual) in best_x / best_y. True when accepted.
bool LviSolver::PhaseZero(DiscreteRun* run) {
  const int n = n_;
  int stalled = 0;  // steps in a row that did not improve the best residual (cold starts)
  const bool cold = !(settings_.warm_start && have_warm_);
  for (int s = 0; s < settings_.active_set_steps; ++s) {
    if (s > 0 && run->iters >= settings_.max_iterations) break;
    if (s > 1 && TimeUp()) break;  // from the third solve (normal ticks need one or two)
    ++run->iters;
    ++info_.kkt_solves;
    if (!KktSolve()) break;
    const bool ok = Residual();
    if (info_.relative_residual < run->best) {
      run->best = info_.relative_residual;
      std::copy(w_.xs.begin(), w_.xs.end(), w_.best_x.begin());
      std::copy(w_.ys.begin(), w_.ys.end(), w_.best_y.begin());
      stalled = 0;
    } else if (cold && !ok && ++stalled >= kPhaseZeroStall) {
      break;  // wandering among sets (a cold start on a hard QP): the exact phases decide
    }
    if (ok) {
      // Accepted, but a phase-0 point may leave the box by up to the primal tolerance: the
      // answer is the clamped point, which must pass too; else the exact phases decide.
      bool out = false;
      for (int i = 0; i < n; ++i) out |= x_[i] < w_.lo0[i] || x_[i] > w_.hi0[i];
      if (!out) return true;
      for (int i = 0; i < n; ++i) w_.xs[i] = Clamp(x_[i], w_.lo0[i], w_.hi0[i]) / w_.dscale[i];
      if (Residual()) return true;
      break;
    }
    std::copy(w_.state.begin(), w_.state.end(), w_.last_state.begin());
    if (!IdentifyActiveSet()) break;  // consistent set that does not pass: exact phases
    if (s > 0 && std::equal(w_.state.begin(), w_.state.end(), w_.two_ago.begin())) break;  // 2-cycle
    std::copy(w_.last_state.begin(), w_.last_state.end(), w_.two_ago.begin());
  }
  return false;
}

// Out of reach: the rows' target becomes the reachable J x_ls (phase 1's point).
void LviSolver::TargetD() {
  const QpProblem& qp = *qp_;
  for (int k = 0; k < m_; ++k) {
    w_.target[k] = qp.d[k];
    w_.ds[k] = w_.rscale[k] * qp.d[k];
  }
}

void LviSolver::RelaxTarget() {
  const QpProblem& qp = *qp_;
  for (int k = 0; k < m_; ++k) {
    double s = 0.0;
    for (int j = 0; j < n_; ++j) s += qp.J(k, j) * w_.dscale[j] * w_.xls[j];
    w_.target[k] = s;
    w_.ds[k] = w_.rscale[k] * s;
  }
}

// Phase 1 from the point in xls; relaxes the target when the QP is out of reach.
void LviSolver::RunBoxLeastSquares(DiscreteRun* run) {
  run->reached = 1;
  run->feasible = BoxLeastSquares(&run->iters);
  if (run->feasible == 0 || run->feasible == 2) RelaxTarget();
}

bool LviSolver::CanContinue(const DiscreteRun& run) const {
  return !run.done && !info_.time_capped && run.iters < settings_.max_iterations;
}

// Phase 1, and once more from the box's interior when it ends infeasible by a small margin
// (|J x - d| within kMarginalMiss of the primal tolerance). Near a thin reachable set
// (cond(J) ~ 1e7, rows nearly parallel) phase 1's face steps and gradient signs are round-off:
// from a start on the box's boundary it can stop on a face whose steps all point out of the
// box, although an interior point meets J x = d (ill_conditioned chunk 2 #4571 of the
// generator: 5.8e-9 against 1.1e-9). The second pass starts where every bound is inactive;
// the better of the two ends (by |J x - d|, the first on a tie) is kept, so the retry never
// loses what the first pass found. A clear miss (the common infeasible tick) is not retried.
void LviSolver::RunFeasibility(DiscreteRun* run) {
  RunBoxLeastSquares(run);
  if (run->feasible != 0 || !CanContinue(*run)) return;
  const QpProblem& qp = *qp_;
  const int n = n_, m = m_;
  auto miss_of_target = [&] {  // max_k |target_k - d_k|; RelaxTarget left target = J x_ls
    double v = 0.0;
    for (int k = 0; k < m; ++k) v = std::max(v, std::abs(w_.target[k] - qp.d[k]));
    return v;
  };
  const double miss = miss_of_target();
  double scale = 0.0;
  for (int k = 0; k < m; ++k) scale = std::max(scale, std::max(std::abs(w_.target[k]), std::abs(qp.d[k])));
  const double ptol = settings_.tolerance + settings_.tolerance_rel * scale;
  if (miss > kMarginalMiss * ptol) return;
  for (int i = 0; i < n; ++i) {  // stash the first pass's end (phase 0 / 2 buffers, free here)
    w_.xcur[i] = w_.xls[i];
    w_.two_ago[i] = w_.ls_state[i];
  }
  TargetD();
  for (int i = 0; i < n; ++i) w_.xls[i] = InteriorPoint(w_.lo[i], w_.hi[i], w_.xls[i]);
  RunBoxLeastSquares(run);
  if (run->feasible > 0) return;
  // Infeasible again: keep the nearer end. Stopped by the cap or budget: the first pass's end
  // (a finished phase 1) is the answer, with the status the stop gives.
  if (run->feasible == 0 && miss_of_target() < miss) return;
  for (int i = 0; i < n; ++i) {  // the first pass was better: its end, its relaxed target
    w_.xls[i] = w_.xcur[i];
    w_.ls_state[i] = w_.two_ago[i];
  }
  if (run->feasible == 0) RelaxTarget();  // (stopped: the target stays d, as for any stop)
}

// The phases in their order. With a feasible start (set_feasible_start): phase 1 from the
// previous point, then phase 2. After an out-of-reach tick (typically so is this one): phase 1
// first, from the previous point, then phase 0 from the previous set on the QP it leaves,
// then phase 2. Else phase 0, then phases 1 and 2 from its best point.
void LviSolver::RunPhases(bool warm, DiscreteRun* run) {
  const int n = n_;
  if (warm && feasible_start_) {  // (set_feasible_start) phase 1 from the last point, phase 2
    for (int i = 0; i < n; ++i) w_.xls[i] = x_[i] / w_.dscale[i];
    RunFeasibility(run);
    if (run->feasible < 0) return;
  } else if (warm && prev_infeasible_) {
    for (int i = 0; i < n; ++i) w_.xls[i] = x_[i] / w_.dscale[i];
    RunFeasibility(run);
    if (run->feasible < 0) return;
    run->done = PhaseZero(run);
    if (!CanContinue(*run)) return;
  } else {
    run->done = PhaseZero(run);
    if (!CanContinue(*run)) return;
    for (int i = 0; i < n; ++i)
      w_.xls[i] = run->best < kInf ? w_.best_x[i] : (warm ? x_[i] / w_.dscale[i] : 0.0);
    RunFeasibility(run);
    if (run->feasible < 0) return;  // (phase 2 runs even if phase 1 met the cap: it stops itself)
  }
  run->reached = 2;
  run->done = PrimalActiveSet(&run->iters);
}

// Stopped (time cap, budget, or round-off): the best point found that is in the box, and the
// active set read off it.
void LviSolver::FallBackToBestPoint(const DiscreteRun& run) {
  const int n = n_;
  if (run.reached == 2) {
    for (int i = 0; i < n; ++i) w_.xs[i] = w_.xcur[i];  // feasible
  } else if (run.reached == 1) {
    for (int i = 0; i < n; ++i) w_.xs[i] = w_.xls[i];  // in the box, |Jx - d| not above the start
    std::fill(w_.ys.begin(), w_.ys.end(), 0.0);
  } else if (run.best < kInf) {
    for (int i = 0; i < n; ++i) w_.xs[i] = Clamp(w_.best_x[i], w_.lo[i], w_.hi[i]);
    std::copy(w_.best_y.begin(), w_.best_y.end(), w_.ys.begin());
  } else {
    for (int i = 0; i < n; ++i) w_.xs[i] = Clamp(0.0, w_.lo[i], w_.hi[i]);
    std::fill(w_.ys.begin(), w_.ys.end(), 0.0);
  }
  for (int i = 0; i < n; ++i) {
    int& s = w_.state[i];
    s = w_.lo[i] == w_.hi[i] || w_.xs[i] <= w_.lo[i] ? -1 : (w_.xs[i] >= w_.hi[i] ? 1 : 0);
    if ((s < 0 && w_.lo[i] == -kInf) || (s > 0 && w_.hi[i] == kInf)) s = 0;
  }
}

// The answer against d (an out-of-reach run solved against the reachable target), inside the
// box, the warm start for the next solve, and the status.
void LviSolver::FinishDiscrete(DiscreteRun* run) {
  const int n = n_;
  const bool out_of_reach = run->feasible == 0 || run->feasible == 2;
  if (out_of_reach) TargetD();  // report against d; y stays the reachable-target QP's
  // An accepted run's last step was an accepting Residual on this very point (x_, y_, nu): only
  // its rows' part changes with the target (RowResidual, the same bits as Residual).
  auto against_d = [this, run] {
    return run->done ? dense::WithFixedSize(n_, [this](auto n_const) {
      return RowResidual<decltype(n_const)::value>();
    }) : Residual();
  };
  if (run->feasible == 2) {
    run->done = against_d() && run->done;  // the edge-of-reach answer must pass the test against d
  } else if (run->feasible == 0 || !run->done) {
    against_d();
  }
  // The answer is always inside the box: an accepted phase-0 point may leave it by up to
  // the primal tolerance; clamp it and re-check (the status is that of the clamped point).
  bool out = false;
  for (int i = 0; i < n; ++i) out |= x_[i] < w_.lo0[i] || x_[i] > w_.hi0[i];
  if (out) {
    for (int i = 0; i < n; ++i) w_.xs[i] = Clamp(x_[i], w_.lo0[i], w_.hi0[i]) / w_.dscale[i];
    const bool ok = Residual();
    for (int i = 0; i < n; ++i) {
      const double c = Clamp(x_[i], w_.lo0[i], w_.hi0[i]);
      if (c != x_[i]) certificate_ok_ = false;  // not the x_ it certified
      x_[i] = c;
    }
    run->done = run->done && ok;
  }
  std::copy(w_.state.begin(), w_.state.end(), w_.prev_state.begin());
  info_.iterations = run->iters;
  info_.active_bounds = 0;
  for (int i = 0; i < n; ++i) info_.active_bounds += w_.state[i] != 0;
  prev_infeasible_ = run->feasible == 0;
  SetStatus(run->done, run->feasible == 0);
}

// The one status rule (status.h): an accepted answer is kSolved (tolerance +inf: any finite
// residual), one not accepted is never (tolerance -1).
void LviSolver::SetStatus(bool accepted, bool infeasible) {
  info_.status = inverted_ || infeasible
                     ? Status::kInfeasible
                     : StatusFromResidual(info_.relative_residual, accepted ? kInf : -1.0,
                                          settings_.inaccurate_tolerance);
}

}  // namespace lvi::qp
