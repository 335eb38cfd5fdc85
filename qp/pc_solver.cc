// Inversion-free projection-contraction solver for the LVI (28). See pc_solver.h and
// docs/SOLVER.md. Only products with M, M' and the clamp onto the box.
#include "qp/pc_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace lvi::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Iterations between two infeasibility tests (PcSolver::CertifiesInfeasible, ~1/3 of an
// iteration's cost each).
constexpr int kFarkasPeriod = 4;
// Iterations between two snapshots of the dual iterate (its increment since the snapshot is
// the third certificate candidate: the direction in which y diverges, without its start).
constexpr int kSnapshotPeriod = 64;
// Accelerated projected-gradient steps on the box least-squares problem behind the third
// candidate (PcSolver::CertifiesInfeasible), run only when the primal residual stalls.
constexpr int kRefineSteps = 100;
// Refinement steps between two certificate tests inside it (a test costs ~2 steps).
constexpr int kRefineCheck = 10;
// Tikhonov term of the Anderson Gram system, relative to each column's squared norm.
constexpr double kAndersonRegularisation = 1e-10;
// Safeguard of an accepted Anderson point (Zhang, O'Donoghue & Boyd 2020, with their
// constants D = 1e6, epsilon = 1e-6): its residual is at most
// kAndersonSafeguardScale * r0 * (k + 1)^-kAndersonSafeguardPower, r0 the residual at the start of
// the Run and k the points accepted so far in it. The bound is summable, so accepted points
// drive the residual to zero, yet it does not ask each accepted point to beat the last one
// (which rejected ~9 of 10 GMRES-like points on the Panda's MTN: docs/dev/SOLVER-methods.md).
constexpr double kAndersonSafeguardScale = 1e6;
constexpr double kAndersonSafeguardPower = 1.0 + 1e-6;
// Accelerated iterations per Iterate call; when they do not reach the target, the plain method
// (He's adaptive step) restarts from the call's start: a safety net for ticks where the
// history does not help (PcSolver::Iterate).
constexpr int kAndersonIterations = 500;

double Clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

// Cholesky factor L (lower, row-major, row stride ld) of a k x k Gram matrix G = L L':
// appends row k for a new column with inner products g (k) and diagonal gkk. False (L
// unchanged beyond row k) when the new diagonal is not positive: the column lies in the span.
bool CholeskyAppend(double* L, int k, int ld, const double* g, double gkk) {
  double* lk = L + static_cast<size_t>(k) * ld;
  double d = gkk;
  for (int j = 0; j < k; ++j) {
    const double* lj = L + static_cast<size_t>(j) * ld;
    double v = g[j];
    for (int c = 0; c < j; ++c) v -= lj[c] * lk[c];
    lk[j] = v / lj[j];
    d -= lk[j] * lk[j];
  }
  if (!(d > 0.0) || !std::isfinite(d)) return false;
  lk[k] = std::sqrt(d);
  return true;
}

// Removes the first column of the factored Gram matrix (k x k -> k - 1): the trailing block
// L22 L22' + l21 l21' refactored by a rank-1 update (stable: an update, not a downdate), then
// shifted to the top left. x: scratch of k doubles.
void CholeskyDropFirst(double* L, int k, int ld, double* x) {
  auto at = [L, ld](int i, int j) -> double& { return L[static_cast<size_t>(i) * ld + j]; };
  for (int i = 1; i < k; ++i) {
    x[i - 1] = at(i, 0);
    for (int j = 1; j <= i; ++j) at(i - 1, j - 1) = at(i, j);
  }
  for (int j = 0; j < k - 1; ++j) {
    const double ljj = at(j, j);
    const double r = std::sqrt(ljj * ljj + x[j] * x[j]);
    const double c = r / ljj, s = x[j] / ljj;
    at(j, j) = r;
    for (int i = j + 1; i < k - 1; ++i) {
      at(i, j) = (at(i, j) + s * x[i]) / c;
      x[i] = c * x[i] - s * at(i, j);
    }
  }
}

// Solves L L' z = rhs in place (rhs: k).
void CholeskySolve(const double* L, int k, int ld, double* z) {
  for (int a = 0; a < k; ++a) {
    const double* la = L + static_cast<size_t>(a) * ld;
    double v = z[a];
    for (int c = 0; c < a; ++c) v -= la[c] * z[c];
    z[a] = v / la[a];
  }
  for (int a = k - 1; a >= 0; --a) {
    double v = z[a];
    for (int c = a + 1; c < k; ++c) v -= L[static_cast<size_t>(c) * ld + a] * z[c];
    z[a] = v / L[static_cast<size_t>(a) * ld + a];
  }
}

}  // namespace

const char* ToString(PcVariant variant) {
  switch (variant) {
    case PcVariant::k94Lvi: return "94lvi";
    case PcVariant::kHeAdaptive: return "he_adaptive";
  }
  return "unknown";
}

PcSolver::PcSolver(int n, int m, const PcSettings& s) : n_(n), m_(m), settings_(s) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("PcSolver: " + what); };
  if (n < 1) fail("expected n >= 1, got " + std::to_string(n));
  if (m < 0) fail("expected m >= 0, got " + std::to_string(m));
  if (!(s.tolerance > 0.0)) fail("expected tolerance > 0, got " + std::to_string(s.tolerance));
  if (!(s.inaccurate_tolerance > 0.0))
    fail("expected inaccurate_tolerance > 0, got " + std::to_string(s.inaccurate_tolerance));
  if (s.max_iterations < 1)
    fail("expected max_iterations >= 1, got " + std::to_string(s.max_iterations));
  if (!(s.nu > 0.0 && s.nu < 1.0)) fail("expected 0 < nu < 1, got " + std::to_string(s.nu));
  if (!(s.mu > 0.0 && s.mu <= s.nu)) fail("expected 0 < mu <= nu, got " + std::to_string(s.mu));
  if (!(s.beta_grow >= 1.0)) fail("expected beta_grow >= 1, got " + std::to_string(s.beta_grow));
  if (!(s.beta0 > 0.0)) fail("expected beta0 > 0, got " + std::to_string(s.beta0));
  if (!(s.relaxation > 0.0 && s.relaxation < 2.0))
    fail("expected 0 < relaxation < 2, got " + std::to_string(s.relaxation));
  if (s.stall_window < 0 || s.stall_window > kMaxStallWindow)
    fail("expected 0 <= stall_window <= " + std::to_string(kMaxStallWindow) + ", got " +
         std::to_string(s.stall_window));
  if (s.anderson_memory < 0 || s.anderson_memory > kMaxAndersonMemory)
    fail("expected 0 <= anderson_memory <= " + std::to_string(kMaxAndersonMemory) + ", got " +
         std::to_string(s.anderson_memory));
  x_.setZero(n);
  y_.setZero(m);
  xdot_.setZero(n);
  const auto nn = static_cast<size_t>(n), mm = static_cast<size_t>(m);
  ws_.assign(nn * nn, 0.0);
  js_.assign(mm * nn, 0.0);
  for (auto* v : {&bs_, &lo_, &hi_, &dsc_, &xs_, &fx_, &tx_, &ex_, &mx_, &vx_, &gb_, &vlo_, &vhi_, &dxp_,
                  &lsx_, &lsp_, &lsz_, &lsorig_})
    v->assign(nn, 0.0);
  for (auto* v : {&ds_, &rsc_, &ys_, &fy_, &ty_, &ey_, &my_, &vy_, &gd_, &dyp_, &ysnap_, &lsr_})
    v->assign(mm, 0.0);
  const auto np = static_cast<size_t>(n + m), pp = static_cast<size_t>(s.anderson_memory);
  adg_.assign(np * pp, 0.0);
  adf_.assign(np * pp, 0.0);
  for (auto* v : {&ag_, &af_, &ao_}) v->assign(np, 0.0);
  for (auto* v : {&aux_, &afx_}) v->assign(nn, 0.0);
  for (auto* v : {&auy_, &afy_}) v->assign(mm, 0.0);
  alanc_.assign(pp * pp, 0.0);
  arow_.assign(pp, 0.0);
  adrop_.assign(pp, 0.0);
  a0x_.assign(nn, 0.0);
  a0y_.assign(mm, 0.0);
  agam_.assign(pp, 0.0);
  apat_.assign(nn, 0);
  state_.assign(nn, 0);
  stall_.assign(static_cast<size_t>(s.stall_window), 0.0);
  beta_ = dbeta_ = s.beta0;
  gq_.setZero(n);
  hq_.setZero(m);
}

PcSolver::PcSolver(int n, int m, int r, const PcSettings& s) : PcSolver(n, m, s) {
  if (r < 0) throw std::invalid_argument("PcSolver: expected r >= 0, got " + std::to_string(r));
  r_ = r;
  lambda_.setZero(r);
  if (r > 0) {
    lift_ = std::make_unique<RowLift>(n, m, r);
    inner_ = std::make_unique<PcSolver>(n + r, m + r, s);
  }
}

const Info& PcSolver::SolveDerivative(const QpProblem& qp, const QpData& dqp) {
  if (r_ > 0) {
    xdot_.setZero();
    if (!solved_ || !DerivativeOk(dqp, n_, m_, r_)) {
      dinfo_ = Info();
      dinfo_.status = Status::kInvalidInput;
      return dinfo_;
    }
    lift_->BuildDerivative(qp, dqp);
    dinfo_ = inner_->SolveDerivative(lift_->lifted(), lift_->lifted_derivative());
    xdot_ = inner_->xdot().head(n_);
    return dinfo_;
  }
  if (!DerivativeOk(dqp, n_, m_, 0)) {
    dinfo_ = Info();
    dinfo_.status = Status::kInvalidInput;
    xdot_.setZero();
    return dinfo_;
  }
  for (int i = 0; i < n_; ++i) {
    double g = dqp.b[i];
    for (int j = 0; j < n_; ++j) g += dqp.W(i, j) * x_[j];
    for (int k = 0; k < m_; ++k) g -= dqp.J(k, i) * y_[k];
    gq_[i] = g;
  }
  for (int k = 0; k < m_; ++k) {
    double h = dqp.d[k];
    for (int j = 0; j < n_; ++j) h -= dqp.J(k, j) * x_[j];
    hq_[k] = h;
  }
  return SolveDerivative(qp, gq_, hq_, dqp.xi_lower, dqp.xi_upper);
}

void PcSolver::Reset() {
  have_warm_ = have_dwarm_ = solved_ = last_infeasible_ = false;
  beta_ = dbeta_ = settings_.beta0;
  x_.setZero();
  y_.setZero();
  xdot_.setZero();
  std::fill(dxp_.begin(), dxp_.end(), 0.0);
  std::fill(dyp_.begin(), dyp_.end(), 0.0);
  lambda_.setZero();
  if (inner_) inner_->Reset();
}

void PcSolver::WarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                         const Eigen::VectorXd& lambda) {
  if (x.size() != n_ || y.size() != m_ || lambda.size() != r_ || !x.allFinite() ||
      !y.allFinite() || !lambda.allFinite())
    return;
  if (r_ > 0) {
    // The inner solver's u = [x; s; y; lambda]; s = A x from the lifted rows [A -I] of J~.
    const QpProblem& lifted = lift_->lifted();
    PcSolver& in = *inner_;
    in.x_.head(n_) = x;
    for (int k = 0; k < r_; ++k) {
      const double s = lifted.J.row(m_ + k).head(n_).dot(x);
      in.x_[n_ + k] = Clamp(s, lifted.xi_lower[n_ + k], lifted.xi_upper[n_ + k]);
    }
    in.y_.head(m_) = y;
    in.y_.tail(r_) = lambda;
    in.have_warm_ = true;
    in.last_infeasible_ = false;
    in.beta_ = settings_.beta0;
    return;
  }
  x_ = x;
  y_ = y;
  have_warm_ = true;
  last_infeasible_ = false;
  beta_ = settings_.beta0;
}

bool PcSolver::Validate(const QpProblem& qp) const { return QpInputOk(qp, n_, m_); }

void PcSolver::Scale(const QpProblem& qp) {
  const int n = n_, m = m_;
  inverted_ = false;
  JacobiScaling(qp, settings_.scaling, dsc_.data(), rsc_.data());
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) ws_[i * n + j] = dsc_[i] * qp.W(i, j) * dsc_[j];
  for (int k = 0; k < m; ++k) {
    for (int j = 0; j < n; ++j) js_[k * n + j] = rsc_[k] * qp.J(k, j) * dsc_[j];
    ds_[k] = rsc_[k] * qp.d[k];
  }
  for (int i = 0; i < n; ++i) {
    bs_[i] = dsc_[i] * qp.b[i];
    double lo = qp.xi_lower[i], hi = qp.xi_upper[i];
    if (lo > hi) {
      lo = hi = 0.5 * (lo + hi);
      inverted_ = true;
    }
    lo_[i] = lo / dsc_[i];
    hi_[i] = hi / dsc_[i];
  }
}

void PcSolver::Apply(const double* xs, const double* ys, const double* bq, const double* dq,
                     double* fx, double* fy) const {
  const int n = n_, m = m_;
  for (int i = 0; i < n; ++i) {
    double s = bq[i];
    const double* wr = &ws_[static_cast<size_t>(i) * n];
    for (int j = 0; j < n; ++j) s += wr[j] * xs[j];
    fx[i] = s;
  }
  for (int k = 0; k < m; ++k) {
    const double* jr = &js_[static_cast<size_t>(k) * n];
    double s = -dq[k];
    for (int j = 0; j < n; ++j) {
      s += jr[j] * xs[j];
      fx[j] -= jr[j] * ys[k];
    }
    fy[k] = s;
  }
}

// With x = D xs, y = R ys: nu = W x + b - J'y = fx / D and J x - d = fy / R (row scaling).
double PcSolver::ScaledResidual(const double* xs, const double* fx, const double* fy,
                                const double* lo, const double* hi, double* primal,
                                double* dual) const {
  double p = 0.0, du = 0.0;
  for (int i = 0; i < n_; ++i) {
    const double d = dsc_[i];
    const double x = d * xs[i], nu = fx[i] / d, l = d * lo[i], h = d * hi[i];
    du = std::max(du, std::abs(x - Clamp(x - nu, l, h)));
    p = std::max(p, std::max(l - x, x - h));
  }
  for (int k = 0; k < m_; ++k) p = std::max(p, std::abs(fy[k] / rsc_[k]));
  *primal = p;
  *dual = du;
  return std::max(p, du);
}

// Farkas: if some x in [lo, hi] had Js x = ds, then for every w, w'ds = g'x <= sigma(g) :=
// sum_i max(lo_i g_i, hi_i g_i), g = Js'w. So w'ds - sigma(g) > 0 proves that no feasible x
// exists, whatever w is and however it was found. The test must beat the rounding of its own
// terms: margin = 16 eps (n + m) (sum_k |w_k ds_k| + sum_i sum_k |J_ki w_k| |b_i|), b_i the bound
// sigma uses for i (hi_i for g_i > 0, lo_i for g_i < 0). (With max(|lo_i|, |hi_i|) there, the
// margin was +inf for any variable with one infinite side, e.g. the slack of a one-sided row,
// and no certificate could ever hold: the obstacle scenarios' infeasible ticks ran to the cap.)
bool PcSolver::FarkasHolds(const double* w, const double* lo, const double* hi) const {
  const int n = n_, m = m_;
  double wd = 0.0, scale = 0.0;
  for (int k = 0; k < m; ++k) {
    wd += w[k] * ds_[k];
    scale += std::abs(w[k] * ds_[k]);
  }
  double sigma = 0.0;
  for (int i = 0; i < n; ++i) {
    double g = 0.0, ga = 0.0;
    for (int k = 0; k < m; ++k) {
      const double t = js_[static_cast<size_t>(k) * n + i] * w[k];
      g += t;
      ga += std::abs(t);
    }
    if (g == 0.0) continue;
    const double b = g > 0.0 ? hi[i] : lo[i];
    if (!std::isfinite(b)) return false;  // sigma = +inf: no certificate from this w
    sigma += g * b;
    scale += ga * std::abs(b);  // the bound used (the other side may be infinite)
  }
  const double margin = 16.0 * std::numeric_limits<double>::epsilon() * (n + m) * scale;
  return wd - sigma > margin && wd - sigma > 0.0;
}

// Candidates w for FarkasHolds, each a guess at the direction d - J x_ls of the box
// least-squares residual (the exact certificate when the QP is infeasible):
//   1. w = ds - Js xs, the current iterate's residual;
//   2. w = ys - (ys at the last snapshot), the direction in which the dual iterate grows;
//   3. when the primal residual has stalled (not halved since the last snapshot):
//      w = ds - Js xl after kRefineSteps steps of accelerated projected gradient on
//      min 1/2 |Js x - ds|^2 over the box (step 1 / |Js|_F^2; only products with Js and Js'
//      and the clamp: inversion-free), from xs at the first stall of a Solve and from the
//      previous xl at the next ones (xs itself is not changed).
bool PcSolver::CertifiesInfeasible(const double* xs, const double* ys, const double* fy,
                                   const double* lo, const double* hi, bool stalled) {
  const int n = n_, m = m_;
  if (m == 0) return false;  // a nonempty box is always feasible
  double* w = lsr_.data();
  for (int k = 0; k < m; ++k) w[k] = -fy[k];
  if (FarkasHolds(w, lo, hi)) return true;
  for (int k = 0; k < m; ++k) w[k] = ys[k] - ysnap_[k];
  if (FarkasHolds(w, lo, hi)) return true;
  if (!stalled) return false;
  if (!refining_) std::copy(xs, xs + n, lsx_.begin());  // later stalls continue from xl
  refining_ = true;
  return RefineCertifies(lo, hi);
}

// Accelerated projected gradient (FISTA) on min 1/2 |Js x - ds|^2 over the box from lsx_, for
// kRefineSteps steps; at the start and every kRefineCheck steps w = ds - Js xl is tried as a
// certificate (the refinement stops at the first that holds).
bool PcSolver::RefineCertifies(const double* lo, const double* hi) {
  const int n = n_, m = m_;
  double* w = lsr_.data();
  double lip = 0.0;
  for (double v : js_) lip += v * v;
  if (!(lip > 0.0)) return false;
  const double step = 1.0 / lip;
  double* xa = lsx_.data();   // iterate
  double* xp = lsp_.data();   // previous iterate
  double* z = lsz_.data();    // extrapolated point
  std::copy(xa, xa + n, xp);
  double t = 1.0;
  for (int s = 0;; ++s) {
    if (s % kRefineCheck == 0) {  // w = ds - Js xl, also at the start point (a warm start)
      for (int k = 0; k < m; ++k) {
        const double* jr = &js_[static_cast<size_t>(k) * n];
        double v = ds_[k];
        for (int j = 0; j < n; ++j) v -= jr[j] * xa[j];
        w[k] = v;
      }
      if (FarkasHolds(w, lo, hi)) return true;
    }
    if (s == kRefineSteps) break;
    const double tn = 0.5 * (1.0 + std::sqrt(1.0 + 4.0 * t * t));
    const double mom = (t - 1.0) / tn;
    t = tn;
    for (int i = 0; i < n; ++i) z[i] = xa[i] + mom * (xa[i] - xp[i]);
    for (int k = 0; k < m; ++k) {  // w = Js z - ds
      const double* jr = &js_[static_cast<size_t>(k) * n];
      double v = -ds_[k];
      for (int j = 0; j < n; ++j) v += jr[j] * z[j];
      w[k] = v;
    }
    std::copy(xa, xa + n, xp);
    for (int i = 0; i < n; ++i) {
      double g = 0.0;
      for (int k = 0; k < m; ++k) g += js_[static_cast<size_t>(k) * n + i] * w[k];
      xa[i] = Clamp(z[i] - step * g, lo[i], hi[i]);
    }
  }
  return false;
}

// With Anderson: first at most kAndersonIterations accelerated iterations; if they neither
// converge nor certify, the plain method restarts from the call's start (u, beta, the dual
// snapshot), so a tick costs at most kAndersonIterations more than without acceleration.
int PcSolver::Iterate(const double* bq, const double* dq, const double* lo, const double* hi,
                      double* xs, double* ys, double* beta_io, double target, int budget,
                      Info* info, bool detect) {
  if (settings_.anderson_memory == 0 || budget <= kAndersonIterations)
    return Run(bq, dq, lo, hi, xs, ys, beta_io, target, budget, info, detect,
               settings_.anderson_memory > 0);
  const int n = n_, m = m_;
  std::copy(xs, xs + n, a0x_.begin());
  std::copy(ys, ys + m, a0y_.begin());
  const double beta0 = *beta_io;
  const int a = Run(bq, dq, lo, hi, xs, ys, beta_io, target, kAndersonIterations, info, detect,
                    true);
  if (a < kAndersonIterations || certified_infeasible_ || stalled_) return a;  // stopped
  std::copy(a0x_.begin(), a0x_.end(), xs);
  std::copy(a0y_.begin(), a0y_.end(), ys);
  std::copy(a0y_.begin(), a0y_.end(), ysnap_.begin());
  *beta_io = beta0;
  refining_ = false;
  return a + Run(bq, dq, lo, hi, xs, ys, beta_io, target, budget - a, info, detect, false);
}

int PcSolver::Run(const double* bq, const double* dq, const double* lo, const double* hi,
                  double* xs, double* ys, double* beta_io, double target, int budget, Info* info,
                  bool detect, bool anderson) {
  const int m = m_;
  aon_ = anderson;
  double* fx = fx_.data();
  double* fy = fy_.data();
  Apply(xs, ys, bq, dq, fx, fy);
  ++info->matvecs;
  double beta = *beta_io;
  int it = 0;
  double primal = 0.0, dual = 0.0, primal_snap = kInf;
  double r = ScaledResidual(xs, fx, fy, lo, hi, &primal, &dual);
  ahead_ = acount_ = 0;
  aprev_ = false;
  ar0_ = r;
  aaccepted_ = 0;
  for (;;) {
    if (r <= target || it >= budget) break;
    if (detect && it % kFarkasPeriod == kFarkasPeriod - 1 && primal > target) {
      const bool snapshot = it % kSnapshotPeriod == kFarkasPeriod - 1;
      const bool stalled =
          refine_first_ || (snapshot && it > kSnapshotPeriod && primal > 0.5 * primal_snap);
      refine_first_ = false;
      if (CertifiesInfeasible(xs, ys, fy, lo, hi, stalled)) {
        certified_infeasible_ = true;
        break;
      }
      if (snapshot) {
        std::copy(ys, ys + m, ysnap_.begin());
        primal_snap = primal;
      }
    }
    ++it;
    if (aon_) {
      std::copy(xs, xs + n_, ao_.begin());
      std::copy(ys, ys + m, ao_.begin() + n_);
    }
    if (!Step(lo, hi, xs, ys, &beta, info)) break;
    Apply(xs, ys, bq, dq, fx, fy);
    ++info->matvecs;
    r = ScaledResidual(xs, fx, fy, lo, hi, &primal, &dual);
    if (aon_) Accelerate(bq, dq, lo, hi, beta, xs, ys, &r, &primal, &dual, info);
    if (detect && Stalls(r, it)) {
      // The stall is where the box least-squares certificate helps (an infeasible QP's
      // iterates stop moving too): tried once more before the solve gives up.
      if (primal > target && CertifiesInfeasible(xs, ys, fy, lo, hi, true))
        certified_infeasible_ = true;
      else
        stalled_ = r > target;
      break;
    }
  }
  *beta_io = beta;
  info->iterations += it;
  info->primal_residual = primal;
  info->dual_residual = dual;
  info->kkt_residual = std::max(primal, dual);
  return it;
}

bool PcSolver::Stalls(double r, int it) {
  const int w = settings_.stall_window;
  if (w == 0) return false;
  stall_[static_cast<size_t>(it % w)] = r;  // it >= 1: the residual after iteration it
  // Only where the answer would be unusable: in the inaccurate band the iteration goes on.
  if (it < std::max(w, kStallMinIterations) || !(r > settings_.inaccurate_tolerance)) return false;
  const auto [lo, hi] = std::minmax_element(stall_.begin(), stall_.end());
  return *hi <= (1.0 + kStallSpread) * *lo;
}

bool PcSolver::Step(const double* lo, const double* hi, double* xs, double* ys, double* beta_io,
                    Info* info) {
  const int n = n_, m = m_;
  const PcSettings& s = settings_;
  const bool anderson = aon_;
  const double* fx = fx_.data();
  const double* fy = fy_.data();
  double* tx = tx_.data();
  double* ty = ty_.data();
  double* ex = ex_.data();
  double* ey = ey_.data();
  double* mx = mx_.data();
  double* my = my_.data();
  if (s.variant == PcVariant::k94Lvi) {
    // e = u - P(u - F(u)); g = (I + M') e; u <- u - (|e|^2 / |g|^2) g.
    double ee = 0.0;
    for (int i = 0; i < n; ++i) {
      ex[i] = xs[i] - Clamp(xs[i] - fx[i], lo[i], hi[i]);
      ee += ex[i] * ex[i];
    }
    for (int k = 0; k < m; ++k) {
      ey[k] = fy[k];  // y is unconstrained: e_y = F_y
      ee += ey[k] * ey[k];
    }
    // M' = [[W, J'], [-J, 0]] (W symmetric): (M'e)_x = W ex + J' ey, (M'e)_y = -J ex.
    for (int i = 0; i < n; ++i) {
      double v = ex[i];
      const double* wr = &ws_[static_cast<size_t>(i) * n];
      for (int j = 0; j < n; ++j) v += wr[j] * ex[j];
      tx[i] = v;
    }
    for (int k = 0; k < m; ++k) {
      const double* jr = &js_[static_cast<size_t>(k) * n];
      double v = ey[k];
      for (int j = 0; j < n; ++j) {
        v -= jr[j] * ex[j];
        tx[j] += jr[j] * ey[k];
      }
      ty[k] = v;
    }
    ++info->matvecs;
    double gg = 0.0;
    for (int i = 0; i < n; ++i) gg += tx[i] * tx[i];
    for (int k = 0; k < m; ++k) gg += ty[k] * ty[k];
    if (!(gg > 0.0)) return false;
    const double rho = ee / gg;
    for (int i = 0; i < n; ++i) xs[i] -= rho * tx[i];
    for (int k = 0; k < m; ++k) ys[k] -= rho * ty[k];
    return true;
  }
  // He's PC method with self-adaptive beta.
  double beta = *beta_io;
  double ratio = 0.0, ee = 0.0;
  for (int trial = 0; trial < 60; ++trial) {
    ee = 0.0;
    for (int i = 0; i < n; ++i) {
      ex[i] = xs[i] - Clamp(xs[i] - beta * fx[i], lo[i], hi[i]);
      ee += ex[i] * ex[i];
    }
    for (int k = 0; k < m; ++k) {
      ey[k] = beta * fy[k];
      ee += ey[k] * ey[k];
    }
    // M e: (M e)_x = W ex - J' ey, (M e)_y = J ex.
    for (int i = 0; i < n; ++i) {
      double v = 0.0;
      const double* wr = &ws_[static_cast<size_t>(i) * n];
      for (int j = 0; j < n; ++j) v += wr[j] * ex[j];
      mx[i] = v;
    }
    for (int k = 0; k < m; ++k) {
      const double* jr = &js_[static_cast<size_t>(k) * n];
      double v = 0.0;
      for (int j = 0; j < n; ++j) {
        v += jr[j] * ex[j];
        mx[j] -= jr[j] * ey[k];
      }
      my[k] = v;
    }
    ++info->matvecs;
    double me = 0.0;
    for (int i = 0; i < n; ++i) me += mx[i] * mx[i];
    for (int k = 0; k < m; ++k) me += my[k] * my[k];
    if (!(ee > 0.0)) break;
    ratio = beta * std::sqrt(me / ee);
    if (ratio <= s.nu) break;
    beta *= 0.9 * s.nu / ratio;
  }
  *beta_io = beta;
  if (!(ee > 0.0)) return false;
  // d = e - beta M e, alpha = e'd / |d|^2; u <- P(u - relaxation alpha beta F(u~)),
  // F(u~) = F(u) - M e.
  double ed = 0.0, dd = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = ex[i] - beta * mx[i];
    ed += ex[i] * d;
    dd += d * d;
  }
  for (int k = 0; k < m; ++k) {
    const double d = ey[k] - beta * my[k];
    ed += ey[k] * d;
    dd += d * d;
  }
  if (!(dd > 0.0) || !(ed > 0.0)) return false;
  // With Anderson, the fixed step alpha relaxation = 1 (u+ = P(u - beta F(u~)), the
  // extragradient member of the family): then T is affine while beta and the clamp pattern
  // stay, which is where the acceleration is exact (pc_solver.h).
  const double step = anderson ? beta : s.relaxation * (ed / dd) * beta;
  for (int i = 0; i < n; ++i) xs[i] = Clamp(xs[i] - step * (fx[i] - mx[i]), lo[i], hi[i]);
  for (int k = 0; k < m; ++k) ys[k] -= step * (fy[k] - my[k]);
  if (ratio < s.mu && !anderson) *beta_io = beta * s.beta_grow;
  return true;
}

void PcSolver::Accelerate(const double* bq, const double* dq, const double* lo,
                          const double* hi, double beta, double* xs, double* ys, double* r,
                          double* primal, double* dual, Info* info) {
  const int n = n_, m = m_, np = n + m, p = settings_.anderson_memory;
  const auto nz = static_cast<size_t>(np);
  // f = u+ - uo; history columns dG = u+ - (previous u+), dF = f - (previous f).
  double* dg = &adg_[static_cast<size_t>(ahead_) * nz];
  double* df = &adf_[static_cast<size_t>(ahead_) * nz];
  for (int i = 0; i < np; ++i) {
    const double u = i < n ? xs[i] : ys[i - n];
    const double f = u - ao_[static_cast<size_t>(i)];
    dg[i] = u - ag_[static_cast<size_t>(i)];
    df[i] = f - af_[static_cast<size_t>(i)];
    ag_[static_cast<size_t>(i)] = u;
    af_[static_cast<size_t>(i)] = f;
  }
  // T is affine while the clamp pattern of u+ and beta stay the same (where Anderson is
  // exact, as GMRES on the linear system); a change restarts the history.
  bool same = aprev_ && beta == abeta_;
  for (int i = 0; i < n; ++i) {
    const signed char st = xs[i] <= lo[i] ? -1 : (xs[i] >= hi[i] ? 1 : 0);
    if (st != apat_[static_cast<size_t>(i)]) same = false;
    apat_[static_cast<size_t>(i)] = st;
  }
  abeta_ = beta;
  if (!same) {  // the first step of a pattern has no difference yet
    aprev_ = true;
    acount_ = ahead_ = 0;
    return;
  }
  // gamma = argmin |f - dF gamma|: (dF'dF + reg) gamma = dF'f through the Cholesky factor L of
  // the Gram matrix, kept up to date (alanc_, columns in chronological order, stride p): the
  // oldest column leaves by a rank-1 update of the trailing block, the new one enters as a
  // new last row; O(p^2 + p (n + m)) per iteration instead of refactorising (p^3 / 6).
  // reg: each column's diagonal entry times (1 + kAndersonRegularisation).
  const int slot = ahead_;
  double* L = alanc_.data();
  if (acount_ == p) {  // the slot just written held the oldest column
    CholeskyDropFirst(L, p, p, adrop_.data());
    --acount_;
  }
  ahead_ = (ahead_ + 1) % p;
  const int q0 = acount_;                   // columns before the new one
  const int oldest = (slot - q0 + p) % p;   // chronological index j <-> slot (oldest + j) % p
  double* row = arow_.data();
  double gnn = 0.0;
  for (int i = 0; i < np; ++i) gnn += df[i] * df[i];
  for (int j = 0; j < q0; ++j) {
    const double* fb = &adf_[static_cast<size_t>((oldest + j) % p) * nz];
    double v = 0.0;
    for (int i = 0; i < np; ++i) v += df[i] * fb[i];
    row[j] = v;
  }
  if (!(gnn > 0.0) || !std::isfinite(gnn) ||
      !CholeskyAppend(L, q0, p, row, gnn * (1.0 + kAndersonRegularisation))) {
    acount_ = ahead_ = 0;  // the new column depends on the history (or is zero): start over
    return;
  }
  acount_ = q0 + 1;
  const int q = acount_;
  double* gam = agam_.data();
  for (int j = 0; j < q; ++j) {
    const double* fa = &adf_[static_cast<size_t>((oldest + j) % p) * nz];
    double v = 0.0;
    for (int i = 0; i < np; ++i) v += fa[i] * af_[static_cast<size_t>(i)];
    gam[j] = v;
  }
  CholeskySolve(L, q, p, gam);
  // u_a = P(u+ - dG gamma).
  double* ua = ao_.data();  // (the step's start is not needed any more)
  for (int i = 0; i < np; ++i) ua[i] = i < n ? xs[i] : ys[i - n];
  for (int a = 0; a < q; ++a) {
    const double* ga = &adg_[static_cast<size_t>((oldest + a) % p) * nz];
    for (int i = 0; i < np; ++i) ua[i] -= ga[i] * gam[a];
  }
  for (int i = 0; i < n; ++i) aux_[static_cast<size_t>(i)] = Clamp(ua[i], lo[i], hi[i]);
  for (int k = 0; k < m; ++k) auy_[static_cast<size_t>(k)] = ua[n + k];
  Apply(aux_.data(), auy_.data(), bq, dq, afx_.data(), afy_.data());
  ++info->matvecs;
  double pa = 0.0, da = 0.0;
  const double ra = ScaledResidual(aux_.data(), afx_.data(), afy_.data(), lo, hi, &pa, &da);
  // Safeguard: u_a only if it beats u+ and the summable bound above (the plain, convergent
  // step runs in between); NaN fails both tests.
  const double bound =
      kAndersonSafeguardScale * ar0_ * std::pow(aaccepted_ + 1.0, -kAndersonSafeguardPower);
  if (!(ra < *r) || !(ra <= bound)) return;
  ++aaccepted_;
  std::copy(aux_.begin(), aux_.end(), xs);
  std::copy(auy_.begin(), auy_.end(), ys);
  std::copy(afx_.begin(), afx_.end(), fx_.begin());
  std::copy(afy_.begin(), afy_.end(), fy_.begin());
  *r = ra;
  *primal = pa;
  *dual = da;
}

// Status from the residual (29) recomputed from the original data at the returned x, y.
void PcSolver::Finish(const QpProblem& qp, Info* info) const {
  double primal = 0.0, dual = 0.0;
  for (int i = 0; i < n_; ++i) {
    double nu = qp.b[i];
    for (int j = 0; j < n_; ++j) nu += qp.W(i, j) * x_[j];
    for (int k = 0; k < m_; ++k) nu -= qp.J(k, i) * y_[k];
    const double lo = lo_[i] * dsc_[i], hi = hi_[i] * dsc_[i];
    dual = std::max(dual, std::abs(x_[i] - Clamp(x_[i] - nu, lo, hi)));
    primal = std::max(primal, std::max(lo - x_[i], x_[i] - hi));
  }
  for (int k = 0; k < m_; ++k) {
    double r = -qp.d[k];
    for (int j = 0; j < n_; ++j) r += qp.J(k, j) * x_[j];
    primal = std::max(primal, std::abs(r));
  }
  info->primal_residual = primal;
  info->dual_residual = dual;
  info->kkt_residual = std::max(primal, dual);
  info->status = inverted_ || certified_infeasible_
                     ? Status::kInfeasible
                     : StatusFromResidual(info->kkt_residual, settings_.tolerance,
                                          settings_.inaccurate_tolerance);
}

const Info& PcSolver::Solve(const QpProblem& qp) {
  info_ = Info();
  solved_ = false;
  if (r_ > 0) {
    if (!QpInputOk(qp, n_, m_, r_)) {
      x_.setZero();
      y_.setZero();
      lambda_.setZero();
      info_.status = Status::kInvalidInput;
      info_.kkt_residual = info_.primal_residual = info_.dual_residual = kInf;
      return info_;
    }
    lift_->Build(qp);
    info_ = inner_->Solve(lift_->lifted());
    x_ = inner_->x().head(n_);
    y_ = inner_->y().head(m_);
    lambda_ = inner_->y().tail(r_);
    int box = 0;
    for (int i = 0; i < n_; ++i) box += x_[i] == qp.xi_lower[i] || x_[i] == qp.xi_upper[i];
    info_.active_bounds = box;
    solved_ = info_.status == Status::kSolved || info_.status == Status::kInaccurate;
    return info_;
  }
  if (!Validate(qp)) {
    x_.setZero();
    y_.setZero();
    xdot_.setZero();
    info_.status = Status::kInvalidInput;
    info_.kkt_residual = info_.primal_residual = info_.dual_residual = kInf;
    return info_;
  }
  const int n = n_, m = m_;
  Scale(qp);
  const bool warm = settings_.warm_start && have_warm_;
  if (!warm) beta_ = settings_.beta0;
  for (int i = 0; i < n; ++i) xs_[i] = Clamp(warm ? x_[i] / dsc_[i] : 0.0, lo_[i], hi_[i]);
  for (int k = 0; k < m; ++k) ys_[k] = warm ? y_[k] / rsc_[k] : 0.0;
  // The loop tests the residual (29) derived from the scaled iterate; Finish recomputes it
  // from the original data. When round-off puts the two on opposite sides of the tolerance,
  // iterate on with a tighter target (at most 3 rounds, within the same iteration cap).
  // The iteration also stops when it proves the QP infeasible (CertifiesInfeasible: a Farkas
  // certificate from its own iterates; never on a feasible QP, whatever the iterates).
  double target = settings_.tolerance;
  certified_infeasible_ = refining_ = refine_first_ = stalled_ = false;
  if (warm && last_infeasible_) {
    // The last tick was proved infeasible: start the refinement from its least-squares point
    // at the first certificate test (consecutive infeasible ticks are the rule, e.g. a torque
    // row out of reach for a while), instead of waiting for a stall.
    for (int i = 0; i < n; ++i) lsx_[i] = Clamp(lsorig_[i] / dsc_[i], lo_[i], hi_[i]);
    refining_ = refine_first_ = true;
  }
  std::copy(ys_.begin(), ys_.end(), ysnap_.begin());
  for (int round = 0; round < 4; ++round) {
    Iterate(bs_.data(), ds_.data(), lo_.data(), hi_.data(), xs_.data(), ys_.data(), &beta_,
            target, settings_.max_iterations - info_.iterations, &info_, true);
    if (certified_infeasible_) {
      // x: the last iterate (in the box, near the box least-squares point); the dual iterate
      // grows without bound on an infeasible LVI: y = 0, also for the next tick's warm start.
      std::fill(ys_.begin(), ys_.end(), 0.0);
    }
    for (int i = 0; i < n; ++i) x_[i] = dsc_[i] * xs_[i];
    for (int k = 0; k < m; ++k) y_[k] = rsc_[k] * ys_[k];
    if (certified_infeasible_)  // x = D xs can leave the box by a rounding
      for (int i = 0; i < n; ++i)
        if (qp.xi_lower[i] <= qp.xi_upper[i]) x_[i] = Clamp(x_[i], qp.xi_lower[i], qp.xi_upper[i]);
    Finish(qp, &info_);
    if (info_.status != Status::kMaxIterations && info_.status != Status::kInaccurate) break;
    if (info_.iterations >= settings_.max_iterations || stalled_) break;
    target *= 0.25;
  }
  last_infeasible_ = certified_infeasible_;
  if (certified_infeasible_)
    for (int i = 0; i < n; ++i) lsorig_[i] = dsc_[i] * (refining_ ? lsx_[i] : xs_[i]);
  // Active set read off the projection (fx_ holds D nu at the returned point).
  info_.active_bounds = 0;
  for (int i = 0; i < n; ++i) {
    const double z = xs_[i] - fx_[i];
    state_[i] = (lo_[i] == hi_[i] || z <= lo_[i]) ? -1 : (z >= hi_[i] ? 1 : 0);
    info_.active_bounds += state_[i] != 0;
  }
  have_warm_ = true;
  solved_ = info_.status == Status::kSolved || info_.status == Status::kInaccurate;
  return info_;
}

const Info& PcSolver::SolveDerivative(const QpProblem& qp, const Eigen::VectorXd& g,
                                        const Eigen::VectorXd& h, const Eigen::VectorXd& dlo,
                                        const Eigen::VectorXd& dhi) {
  const int n = n_, m = m_;
  dinfo_ = Info();
  xdot_.setZero();
  if (r_ > 0 || !solved_ || g.size() != n || h.size() != m || dlo.size() != n || dhi.size() != n ||
      !g.allFinite() || !h.allFinite()) {
    dinfo_.status = Status::kInvalidInput;
    return dinfo_;
  }
  (void)qp;  // the scaled data of the last Solve (same qp) are reused
  // Derivative system in the scaled space: min 1/2 vs'Ws vs + (D g)'vs, Js vs = R h,
  // vs_i = dxi_i / D_i on the active bounds (a degenerate box), free elsewhere.
  for (int i = 0; i < n; ++i) {
    gb_[i] = dsc_[i] * g[i];
    if (state_[i] == 0) {
      vlo_[i] = -kInf;
      vhi_[i] = kInf;
    } else {
      double v = state_[i] < 0 ? dlo[i] : dhi[i];
      if (lo_[i] == hi_[i]) v = 0.5 * (dlo[i] + dhi[i]);
      v = std::isfinite(v) ? v / dsc_[i] : 0.0;
      vlo_[i] = vhi_[i] = v;
    }
  }
  for (int k = 0; k < m; ++k) gd_[k] = rsc_[k] * h[k];
  const bool warm = settings_.warm_start && have_dwarm_;
  if (!warm) dbeta_ = settings_.beta0;
  // Warm start: the previous tick's derivative (original variables) in the current scaling.
  for (int i = 0; i < n; ++i) vx_[i] = Clamp(warm ? dxp_[i] / dsc_[i] : 0.0, vlo_[i], vhi_[i]);
  for (int k = 0; k < m; ++k) vy_[k] = warm ? dyp_[k] / rsc_[k] : 0.0;
  Iterate(gb_.data(), gd_.data(), vlo_.data(), vhi_.data(), vx_.data(), vy_.data(), &dbeta_,
          settings_.tolerance, settings_.max_iterations, &dinfo_);
  for (int i = 0; i < n; ++i) xdot_[i] = dxp_[i] = dsc_[i] * vx_[i];
  for (int k = 0; k < m; ++k) dyp_[k] = rsc_[k] * vy_[k];
  dinfo_.status = StatusFromResidual(dinfo_.kkt_residual, settings_.tolerance,
                                     settings_.inaccurate_tolerance);
  have_dwarm_ = true;
  if (dinfo_.status == Status::kMaxIterations) xdot_.setZero();
  return dinfo_;
}

}  // namespace lvi::qp

#include "qp/inversion_free_check.h"  // last: no decomposition module above
