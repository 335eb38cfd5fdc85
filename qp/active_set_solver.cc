#include "qp/active_set_solver.h"

#include "common/clock/clock.h"
#include "qp/dense_kernels.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace lvi::qp {
namespace {

// The proximal weight, relative to W's largest diagonal entry (1 for W = 0): small enough
// that a direction of positive curvature converges in a step or two (contraction rho /
// (rho + mu)), large enough that W + rho I stays well inside Cholesky's pivot floor (1e-13).
constexpr double kProximalRho = 1e-6;

// An unbounded ray's proximal steps keep their length (to rounding); a step shorter than this
// fraction of the one before means positive curvature (mu >= ~1e-3 rho), a bounded direction.
constexpr double kRayNoShrink = 0.999;

// A proximal start farther out than this fraction of the longest step along a flat direction
// (|b|_inf / rho) would hide that step in its round-off: the loop starts nearer 0 instead.
constexpr double kFarStart = 1e-3;

// Refine's rank decision: a pivot at or below this times the system's size times the first
// pivot counts as zero (Eigen's ColPivHouseholderQR default threshold, which it replaces).
constexpr double kRefineRankTolerance = std::numeric_limits<double>::epsilon();

double NowUs() {
  return std::chrono::duration<double, std::micro>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

int CheckedR(int r) {
  if (r < 0) throw std::invalid_argument("ActiveSetSolver: expected r >= 0, got " + std::to_string(r));
  return r;
}

}  // namespace

ActiveSetSolver::ActiveSetSolver(int n, int m, int r, const Settings& settings)
    : Solver(n, m, CheckedR(r)),
      settings_(settings),
      gate_(n, m, r, !settings.inverted_limits_invalid),
      lvi_(n, m, r, settings),
      prox_qp_(n, m, r) {
  if (settings.proximal_max_iterations < 0)
    throw std::invalid_argument("ActiveSetSolver: expected proximal_max_iterations >= 0, got " +
                                std::to_string(settings.proximal_max_iterations));
  xk_.setZero(n);
  dx_.setZero(n);
  kkt_.setZero(n + m + r, n + m + r);
  kkt_rhs_.setZero(n + m + r);
  kkt_sol_.setZero(n + m + r);
  kkt_tau_.setZero(n + m + r + 1);
  kkt_perm_.setZero(n + m + r + 1);
  refine_free_.setZero(n);
  refine_rows_.setZero(r);
  cand_x_.setZero(n);
  cand_y_.setZero(m);
  cand_l_.setZero(r);
}

void ActiveSetSolver::Reset() {
  lvi_.Reset();
  result_.x.setZero();
  result_.y.setZero();
  result_.lambda.setZero();
  result_.xdot.setZero();
}

void ActiveSetSolver::Take(const LviSolver& s, const Info& si, bool with_xdot) {
  const int iters = info_.iterations + si.iterations, kkt = info_.kkt_solves + si.kkt_solves;
  const int prox = info_.proximal_iterations;
  info_ = si;
  info_.iterations = iters;
  info_.kkt_solves = kkt;
  info_.proximal_iterations = prox;
  result_.x = s.x();
  result_.y = s.y();
  result_.lambda = s.lambda();
  if (with_xdot) result_.xdot = s.xdot(); else result_.xdot.setZero();
}

const Info& ActiveSetSolver::SolveImpl(const QpProblem& qp, const QpData* dqp) {
  const bool timed = settings_.measure_solve_time;  // (else solve_us = 0: no clock read)
  const double t0 = timed ? NowUs() : 0.0;
  info_ = Info();
  const QpProblem* q = gate_.Admit(qp);
  if (q == nullptr || (dqp != nullptr && !DerivativeOk(*dqp, n_, m_, r_))) {
    SetInvalid();
  } else {
    const double eps = settings_.tolerance, rel = settings_.tolerance_rel;
    const bool cold = lvi_.fresh() || !settings_.warm_start;  // step 1 is then step 2 already
    Take(lvi_, dqp != nullptr ? lvi_.SolveAdmitted(*q, *dqp) : lvi_.SolveAdmitted(*q), true);
    if (info_.status != Status::kInfeasible && info_.status != Status::kInvalidInput) {
      // (the rows' fast path certified its answer already, with these tolerances: reused)
      CertifyResult(*q, eps, rel, settings_.inaccurate_tolerance, lvi_.certificate());
      if (!info_.certified && !info_.time_capped && !cold) {
        lvi_.Reset();  // step 2: cold
        Take(lvi_, dqp != nullptr ? lvi_.SolveAdmitted(*q, *dqp) : lvi_.SolveAdmitted(*q), true);
        if (info_.status != Status::kInfeasible) CertifyResult(*q, eps, rel, settings_.inaccurate_tolerance);
      }
      if (info_.certified && info_.relative_residual > std::min(eps, rel)) Refine(*q);
      if (!info_.certified && info_.status != Status::kInfeasible && !info_.time_capped &&
          settings_.proximal_max_iterations > 0)
        Proximal(*q);
    }
  }
  info_.solve_us = timed ? NowUs() - t0 : 0.0;
  return info_;
}

// Step 3 (file comment). Starts from the current answer (inside the box: LviSolver's answers
// are); the subproblems are solved by lvi_ itself, warm-started from the failed solve's active
// set and then from the previous proximal step (the next Solve warm-starts from the last).
void ActiveSetSolver::Proximal(const QpProblem& qp) {
  const int n = n_;
  // The loop's time cap counts this thread's CPU time, as LviSolver's (a preempted solve on a
  // loaded machine must not stop early), from the end of the first step (which LviSolver caps
  // itself): a loop that ends in one step, the common case, reads no clock (a system call).
  double cpu0_ns = -1.0;
  double dmax = 0.0;
  for (int i = 0; i < n; ++i) dmax = std::max(dmax, qp.W(i, i));
  const double rho = kProximalRho * (dmax > 0.0 ? dmax : 1.0);
  prox_qp_.W = qp.W;
  for (int i = 0; i < n; ++i) prox_qp_.W(i, i) += rho;
  prox_qp_.J = qp.J;
  prox_qp_.d = qp.d;
  prox_qp_.xi_lower = qp.xi_lower;
  prox_qp_.xi_upper = qp.xi_upper;
  prox_qp_.A = qp.A;
  prox_qp_.a_lower = qp.a_lower;
  prox_qp_.a_upper = qp.a_upper;
  xk_ = result_.x;
  double bmax = 0.0;
  for (int i = 0; i < n; ++i) bmax = std::max(bmax, std::abs(qp.b[i]));
  // A failed solve's x can lie ~1e16 out along a flat direction (a KKT solve on a nearly
  // singular W_FF): from there a proximal step (<= |b| / rho long) is round-off of x, and no
  // step ever looks like a ray. Such a start is replaced by the box's point nearest 0.
  const bool far =
      !xk_.allFinite() || xk_.cwiseAbs().maxCoeff() > kFarStart * std::max(bmax, dmax) / rho;
  if (far) xk_ = Eigen::VectorXd::Zero(n).cwiseMax(qp.xi_lower).cwiseMin(qp.xi_upper);
  x0_max_ = xk_.cwiseAbs().maxCoeff();
  bool ray_before = false;
  double len_before = 0.0;
  info_.phase = 4;
  const double eps = settings_.tolerance, rel = settings_.tolerance_rel;
  for (int k = 0; k < settings_.proximal_max_iterations; ++k) {
    prox_qp_.b = qp.b;
    prox_qp_.b.noalias() -= rho * xk_;
    // The first step from the failed solve's point (feasible, or phase 1 makes it so) by the
    // primal active set, not phase 0: that point's set is what phase 0 would start from, and
    // on W + rho I (cond ~1 / rho) its primal-dual steps wander (docs/SOLVER.md). Not from a
    // far point (phase 1 there works in round-off).
    const bool feasible_start = k == 0 && !far;
    lvi_.set_feasible_start(feasible_start);
    const Info* pi = &lvi_.SolveAdmitted(prox_qp_);  // built from the admitted QP
    lvi_.set_feasible_start(false);
    info_.iterations += pi->iterations;
    info_.kkt_solves += pi->kkt_solves;
    if (feasible_start && pi->status != Status::kSolved && pi->status != Status::kInaccurate &&
        pi->status != Status::kInfeasible) {
      pi = &lvi_.SolveAdmitted(prox_qp_);  // phase 2 stopped (ill-conditioned): with phase 0
      info_.iterations += pi->iterations;
      info_.kkt_solves += pi->kkt_solves;
    }
    ++info_.proximal_iterations;
    if (pi->status == Status::kInfeasible) {
      Take(lvi_, *pi, false);
      info_.phase = 4;
      return;
    }
    if (pi->status != Status::kSolved && pi->status != Status::kInaccurate) break;
    dx_ = lvi_.x();
    dx_ -= xk_;
    result_.x = lvi_.x();
    result_.y = lvi_.y();
    result_.lambda = lvi_.lambda();
    result_.xdot.setZero();
    info_.status = Status::kMaxIterations;
    CertifyResult(qp, eps, rel, settings_.inaccurate_tolerance);
    if (info_.certified) return;
    // The step's stationarity error on the original QP is rho (x_{k+1} - x_k); a Newton step
    // on the original KKT system of its active set usually removes it (any minimiser, when W
    // is singular there: the QR's basic solution), instead of a second proximal step.
    Refine(qp);
    if (info_.certified) return;
    // Two proximal steps in a row along a ray of unbounded descent, the second not shorter
    // than the first (along a flat direction every step is -b'v / rho long; along one of small
    // curvature mu, which |W v| <= 1e-5 cannot tell from zero, each step is shorter by the
    // factor rho / (rho + mu)).
    const bool ray = IsDescentRay(qp);
    const double len = dx_.cwiseAbs().maxCoeff();
    if (ray && ray_before && len >= kRayNoShrink * len_before) {
      info_.status = Status::kUnbounded;
      return;
    }
    ray_before = ray;
    len_before = len;
    xk_ = lvi_.x();
    if (settings_.time_cap_us > 0.0) {
      const double now_ns = static_cast<double>(clock::ThreadCpuNs());
      if (cpu0_ns < 0.0) cpu0_ns = now_ns;
      if (now_ns - cpu0_ns > 1e3 * settings_.time_cap_us) {
        info_.time_capped = true;
        break;
      }
    }
  }
  FinalStatus();
}

// A proximal step of length >> |x| (x at the loop's start) along a direction v (= dx_ / |dx_|)
// with W v = 0, J v = 0, b'v < 0 (to 1e-5, relative), that no present bound or row limit stops:
// the objective decreases without bound along the feasible ray x + t v (the step of a
// proximal method stays ~|b'v| / rho long there, it does not shrink).
bool ActiveSetSolver::IsDescentRay(const QpProblem& qp) const {
  const int n = n_, m = m_, r = r_;
  const double len = dx_.cwiseAbs().maxCoeff();
  if (!(len > 1e2 * (1.0 + x0_max_))) return false;
  constexpr double kTol = 1e-5;
  double bv = 0.0, bmax = 0.0;
  for (int i = 0; i < n; ++i) {
    const double v = dx_[i] / len;
    bv += qp.b[i] * v;
    bmax = std::max(bmax, std::abs(qp.b[i]));
    if ((v < -kTol && LowerPresent(qp.xi_lower[i])) || (v > kTol && UpperPresent(qp.xi_upper[i])))
      return false;
    double wv = 0.0, wmax = 0.0;
    for (int j = 0; j < n; ++j) {
      wv += qp.W(i, j) * dx_[j] / len;
      wmax = std::max(wmax, std::abs(qp.W(i, j)));
    }
    if (std::abs(wv) > kTol * (1.0 + wmax)) return false;
  }
  if (!(bv < -kTol * bmax)) return false;
  for (int k = 0; k < m; ++k) {
    double jv = 0.0, jmax = 0.0;
    for (int j = 0; j < n; ++j) {
      jv += qp.J(k, j) * dx_[j] / len;
      jmax = std::max(jmax, std::abs(qp.J(k, j)));
    }
    if (std::abs(jv) > kTol * (1.0 + jmax)) return false;
  }
  for (int k = 0; k < r; ++k) {
    double av = 0.0, amax = 0.0;
    for (int j = 0; j < n; ++j) {
      av += qp.A(k, j) * dx_[j] / len;
      amax = std::max(amax, std::abs(qp.A(k, j)));
    }
    if ((av < -kTol * amax && LowerPresent(qp.a_lower[k])) ||
        (av > kTol * amax && UpperPresent(qp.a_upper[k])))
      return false;
  }
  return true;
}

// The one status rule (status.h): certified is kSolved; otherwise the residual decides
// (tolerance -1: never kSolved without the certificate).
void ActiveSetSolver::FinalStatus() {
  info_.status = info_.certified ? Status::kSolved
                                 : StatusFromResidual(info_.relative_residual, -1.0,
                                                      settings_.inaccurate_tolerance);
}

// One step of iterative refinement of a certified answer on its active set (the bounds where
// x sits at a present limit, the rows with a nonzero multiplier, on that multiplier's side):
//   W_FF dx_F - J_F'dy - A_aF'dl_a = -(W x + b - J'y - A'lambda)_F   (free variables' rows)
//   J_F dx_F = d - J x,   A_aF dx_F = a_side - A_a x
// with dx = 0 on the fixed variables and dl = 0 on the inactive rows (left out of the system),
// residuals accumulated in long double, solved by the pivoted QR of dense_kernels.h (dependent
// rows: a basic solution). With cond(J) ~1e8 the KKT solve's y carries an error ~cond eps |y|
// whose stationarity residual the certificate's rounding floor (4 (n + m + r + 1) eps
// sum|terms|) still admits; the refined step removes it. Kept only if certified with a smaller
// relative residual, so the answer never gets worse. Heap-free (sizes fixed at construction).
void ActiveSetSolver::Refine(const QpProblem& qp) {
  const int n = n_, m = m_, r = r_;
  const Eigen::VectorXd& x = result_.x;
  const Eigen::VectorXd& y = result_.y;
  const Eigen::VectorXd& l = result_.lambda;
  const double eps = settings_.tolerance, rel = settings_.tolerance_rel;
  int nf = 0, na = 0;
  for (int i = 0; i < n; ++i) {
    const double lo = qp.xi_lower[i], hi = qp.xi_upper[i];
    const bool fixed =
        (LowerPresent(lo) && x[i] - lo <= eps + rel * std::abs(lo)) ||
        (UpperPresent(hi) && hi - x[i] <= eps + rel * std::abs(hi));
    if (!fixed) refine_free_[nf++] = i;
  }
  for (int k = 0; k < r; ++k) {
    if (l[k] == 0.0) continue;
    if (!std::isfinite(l[k] > 0.0 ? qp.a_lower[k] : qp.a_upper[k])) return;  // an absent side
    refine_rows_[na++] = k;
  }
  // Column-major t x t in kkt_'s storage: unknowns (dx_F, dy, dl_a), equations in that order.
  const int t = nf + m + na;
  if (t == 0) return;
  double* a = kkt_.data();
  std::fill(a, a + static_cast<size_t>(t) * t, 0.0);
  auto at = [a, t](int row, int col) -> double& { return a[static_cast<size_t>(col) * t + row]; };
  double* rhs = kkt_rhs_.data();
  for (int p = 0; p < nf; ++p) {
    const int i = refine_free_[p];
    long double g = qp.b[i];
    for (int j = 0; j < n; ++j) g += static_cast<long double>(qp.W(i, j)) * x[j];
    for (int q = 0; q < nf; ++q) at(p, q) = qp.W(i, refine_free_[q]);
    for (int k = 0; k < m; ++k) {
      at(p, nf + k) = -qp.J(k, i);
      g -= static_cast<long double>(qp.J(k, i)) * y[k];
    }
    for (int e = 0; e < na; ++e) {
      const int k = refine_rows_[e];
      at(p, nf + m + e) = -qp.A(k, i);
      g -= static_cast<long double>(qp.A(k, i)) * l[k];
    }
    rhs[p] = static_cast<double>(-g);
  }
  for (int k = 0; k < m; ++k) {
    long double e = qp.d[k];
    for (int j = 0; j < n; ++j) e -= static_cast<long double>(qp.J(k, j)) * x[j];
    for (int q = 0; q < nf; ++q) at(nf + k, q) = qp.J(k, refine_free_[q]);
    rhs[nf + k] = static_cast<double>(e);
  }
  for (int e = 0; e < na; ++e) {
    const int k = refine_rows_[e];
    long double v = l[k] > 0.0 ? qp.a_lower[k] : qp.a_upper[k];
    for (int j = 0; j < n; ++j) v -= static_cast<long double>(qp.A(k, j)) * x[j];
    for (int q = 0; q < nf; ++q) at(nf + m + e, q) = qp.A(k, refine_free_[q]);
    rhs[nf + m + e] = static_cast<double>(v);
  }
  // a P = Q R (rank-revealing, pivots at round-off level of the first count as zero), then
  // Q' rhs and the R11 back substitution: the basic solution.
  const int rank = dense::PivotedQr(a, t, t, t, kRefineRankTolerance * t, kkt_tau_.data(),
                                    kkt_perm_.data());
  for (int j = 0; j < rank; ++j) dense::ApplyReflector(a, t, t, kkt_tau_.data(), j, rhs);
  for (int i = rank - 1; i >= 0; --i) {
    double v = rhs[i];
    for (int j = i + 1; j < rank; ++j) v -= at(i, j) * rhs[j];
    rhs[i] = v / at(i, i);
  }
  kkt_sol_.setZero();
  for (int i = 0; i < rank; ++i) kkt_sol_[kkt_perm_[i]] = rhs[i];
  if (!kkt_sol_.head(t).allFinite()) return;
  cand_x_ = x;
  for (int q = 0; q < nf; ++q) cand_x_[refine_free_[q]] += kkt_sol_[q];
  cand_x_ = cand_x_.cwiseMax(qp.xi_lower).cwiseMin(qp.xi_upper);
  cand_y_ = y + kkt_sol_.segment(nf, m);
  cand_l_ = l;
  for (int e = 0; e < na; ++e) cand_l_[refine_rows_[e]] += kkt_sol_[nf + m + e];
  const Certificate c = Certify(qp, cand_x_, cand_y_, cand_l_, settings_.tolerance,
                                settings_.tolerance_rel);
  if (!c.ok || !(c.relative < info_.relative_residual)) return;
  result_.x = cand_x_;
  result_.y = cand_y_;
  result_.lambda = cand_l_;
  CertifyResult(qp, settings_.tolerance, settings_.tolerance_rel, settings_.inaccurate_tolerance, &c);
  if (r > 0) info_.row_violation = RowViolation(qp, result_.x);
}

}  // namespace lvi::qp
