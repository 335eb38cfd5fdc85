// Discrete-time LVI primal-dual solver. Design and measurements: docs/SOLVER.md.
//
// Discrete method, in the Jacobi-scaled space xs = D^-1 x (D = diag(W)^-1/2), rows of J
// scaled to unit norm (R), so the box stays a box and W's diagonal is 1:
//   1. Guess the active set (previous tick's when warm-starting, else all free).
//   2. Solve the equality-constrained KKT system on the free variables exactly (dense
//      Cholesky of W_FF and of the Schur complement J_F W_FF^-1 J_F', hand-written loops on
//      preallocated buffers), map back, check the LVI residual (29) in the original space.
//   3. If not accepted, identify the next active set from the LVI projection,
//      P_Omega(u - (M u + q)): x_i - nu_i below/above its bound -> active there (this is
//      the primal-dual active-set / semismooth-Newton step on the projection equation).
//   4. If that cycles or hits a singular reduced system: check feasibility (box-constrained
//      least squares); then run 94LVI projection-contraction steps from the best point and
//      retry 2-3 every projection_period steps.
#include "controller/qp/lvi_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace lvi::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double Clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

// In-place Cholesky of the leading k x k block of a (row stride `ld`), lower triangle.
// Returns false if a pivot is not safely positive (relative to the largest diagonal).
bool Cholesky(double* a, int k, int ld) {
  double dmax = 0.0;
  for (int i = 0; i < k; ++i) dmax = std::max(dmax, a[i * ld + i]);
  const double floor = 1e-13 * dmax;
  for (int j = 0; j < k; ++j) {
    double s = a[j * ld + j];
    for (int p = 0; p < j; ++p) s -= a[j * ld + p] * a[j * ld + p];
    if (!(s > floor)) return false;
    const double l = std::sqrt(s);
    a[j * ld + j] = l;
    const double inv = 1.0 / l;
    for (int i = j + 1; i < k; ++i) {
      double t = a[i * ld + j];
      for (int p = 0; p < j; ++p) t -= a[i * ld + p] * a[j * ld + p];
      a[i * ld + j] = t * inv;
    }
  }
  return true;
}

// Solves L v = r in place (L lower, k x k, stride ld).
void ForwardSub(const double* l, int k, int ld, double* v) {
  for (int i = 0; i < k; ++i) {
    double s = v[i];
    for (int p = 0; p < i; ++p) s -= l[i * ld + p] * v[p];
    v[i] = s / l[i * ld + i];
  }
}

// Solves L' v = r in place.
void BackSub(const double* l, int k, int ld, double* v) {
  for (int i = k - 1; i >= 0; --i) {
    double s = v[i];
    for (int p = i + 1; p < k; ++p) s -= l[p * ld + i] * v[p];
    v[i] = s / l[i * ld + i];
  }
}

}  // namespace

const char* ToString(Status status) {
  switch (status) {
    case Status::kSolved: return "solved";
    case Status::kInaccurate: return "inaccurate";
    case Status::kInfeasible: return "infeasible";
    case Status::kMaxIterations: return "max_iterations";
    case Status::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

LviSolver::LviSolver(int n, int m, const Settings& settings) : n_(n), m_(m), settings_(settings) {
  if (n < 1) throw std::invalid_argument("LviSolver: expected n >= 1, got " + std::to_string(n));
  if (m < 0) throw std::invalid_argument("LviSolver: expected m >= 0, got " + std::to_string(m));
  if (!(settings.tolerance > 0.0))
    throw std::invalid_argument("LviSolver: expected tolerance > 0, got " +
                                std::to_string(settings.tolerance));
  if (settings.max_iterations < 1)
    throw std::invalid_argument("LviSolver: expected max_iterations >= 1, got " +
                                std::to_string(settings.max_iterations));
  if (settings.method == Method::kProjection)
    throw std::invalid_argument("LviSolver: method projection is qp::PcSolver / qp::QpSolver");
  if (settings.network_substeps < 1)
    throw std::invalid_argument("LviSolver: expected network_substeps >= 1, got " +
                                std::to_string(settings.network_substeps));
  x_.setZero(n);
  y_.setZero(m);
  xdot_.setZero(n);
  const auto nn = static_cast<size_t>(n), mm = static_cast<size_t>(m);
  ws_.assign(nn * nn, 0.0);
  js_.assign(mm * nn, 0.0);
  for (auto* v : {&bs_, &lo_, &hi_, &dscale_, &xs_, &nu_, &ex_, &gx_, &best_x_, &tvec_, &rhs_f_,
                  &fixed_, &cls_, &xls_})
    v->assign(nn, 0.0);
  for (auto* v : {&ds_, &rscale_, &ys_, &ey_, &gy_, &best_y_, &rhs_m_}) v->assign(mm, 0.0);
  chol_.assign(nn * nn, 0.0);
  qls_.assign(nn * nn, 0.0);
  xmat_.assign(nn * std::max<size_t>(mm, 1), 0.0);
  smat_.assign(std::max<size_t>(mm * mm, 1), 0.0);
  state_.assign(nn, 0);
  prev_state_.assign(nn, 0);
  ls_state_.assign(nn, 0);
  last_state_.assign(nn, 0);
  free_idx_.assign(nn, 0);
  net_u_.assign(nn + mm, 0.0);
  net_du_.assign(nn + mm, 0.0);
}

const Eigen::VectorXd& LviSolver::x() const { return x_; }
const Eigen::VectorXd& LviSolver::y() const { return y_; }
const Eigen::VectorXd& LviSolver::xdot() const { return xdot_; }
const Info& LviSolver::info() const { return info_; }

void LviSolver::Reset() {
  have_warm_ = false;
  net_init_ = false;
  std::fill(prev_state_.begin(), prev_state_.end(), 0);
  x_.setZero();
  y_.setZero();
  xdot_.setZero();
}

const Info& LviSolver::Solve(const QpProblem& qp) { return SolveImpl(qp, nullptr); }
const Info& LviSolver::Solve(const QpProblem& qp, const QpDerivative& dqp) {
  return SolveImpl(qp, &dqp);
}

void LviSolver::FillInvalid() {
  x_.setZero();
  y_.setZero();
  xdot_.setZero();
  info_.status = Status::kInvalidInput;
  info_.kkt_residual = info_.primal_residual = info_.dual_residual = kInf;
}

bool LviSolver::Validate(const QpProblem& qp) {
  if (qp.W.rows() != n_ || qp.W.cols() != n_ || qp.b.size() != n_ || qp.J.rows() != m_ ||
      qp.J.cols() != n_ || qp.d.size() != m_ || qp.xi_lower.size() != n_ ||
      qp.xi_upper.size() != n_)
    return false;
  for (int i = 0; i < n_; ++i) {
    if (!std::isfinite(qp.b[i]) || std::isnan(qp.xi_lower[i]) || std::isnan(qp.xi_upper[i]) ||
        qp.xi_lower[i] == kInf || qp.xi_upper[i] == -kInf)
      return false;
    for (int j = 0; j < n_; ++j)
      if (!std::isfinite(qp.W(i, j))) return false;
    if (!(qp.W(i, i) > 0.0)) return false;  // W must be positive definite
  }
  for (int k = 0; k < m_; ++k) {
    if (!std::isfinite(qp.d[k])) return false;
    for (int j = 0; j < n_; ++j)
      if (!std::isfinite(qp.J(k, j))) return false;
  }
  return true;
}

const Info& LviSolver::SolveImpl(const QpProblem& qp, const QpDerivative* dqp) {
  const auto t0 = std::chrono::steady_clock::now();
  info_ = Info();
  if (!Validate(qp) ||
      (dqp != nullptr &&
       (dqp->W.rows() != n_ || dqp->W.cols() != n_ || dqp->b.size() != n_ ||
        dqp->J.rows() != m_ || dqp->J.cols() != n_ || dqp->d.size() != m_ ||
        dqp->xi_lower.size() != n_ || dqp->xi_upper.size() != n_ || !dqp->W.allFinite() ||
        !dqp->b.allFinite() || !dqp->J.allFinite() || !dqp->d.allFinite()))) {
    FillInvalid();
  } else {
    t_start_ = t0;
    if (settings_.method == Method::kNetwork) {
      SolveNetwork(qp);
    } else {
      SolveDiscrete(qp);
      xdot_.setZero();
      if (dqp != nullptr && (info_.status == Status::kSolved ||
                             info_.status == Status::kInaccurate)) {
        if (!KktSolveDerivative(*dqp)) xdot_.setZero();
      }
    }
  }
  info_.solve_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return info_;
}

bool LviSolver::TimeUp() const {
  if (settings_.time_cap_us <= 0.0) return false;
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t_start_)
             .count() > settings_.time_cap_us;
}

void LviSolver::ScaleProblem(const QpProblem& qp) {
  const int n = n_, m = m_;
  inverted_ = false;
  for (int i = 0; i < n; ++i) dscale_[i] = settings_.scaling ? 1.0 / std::sqrt(qp.W(i, i)) : 1.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) ws_[i * n + j] = dscale_[i] * qp.W(i, j) * dscale_[j];
  for (int k = 0; k < m; ++k) {
    double s = 0.0;
    for (int j = 0; j < n; ++j) {
      const double v = qp.J(k, j) * dscale_[j];
      s += v * v;
    }
    rscale_[k] = (settings_.scaling && s > 0.0) ? 1.0 / std::sqrt(s) : 1.0;
    for (int j = 0; j < n; ++j) js_[k * n + j] = rscale_[k] * qp.J(k, j) * dscale_[j];
    ds_[k] = rscale_[k] * qp.d[k];
  }
  for (int i = 0; i < n; ++i) {
    bs_[i] = dscale_[i] * qp.b[i];
    double lo = qp.xi_lower[i], hi = qp.xi_upper[i];
    if (lo > hi) {
      lo = hi = 0.5 * (lo + hi);
      inverted_ = true;
    }
    lo_[i] = lo / dscale_[i];
    hi_[i] = hi / dscale_[i];
  }
}

// Reduced KKT on the free set: factorises W_FF and S = J_F W_FF^-1 J_F' into chol_/smat_
// (X = L^-1 J_F' kept in xmat_). Returns false if either is singular or nf < m.
bool LviSolver::KktFactor() {
  const int n = n_, m = m_;
  nfree_ = 0;
  for (int i = 0; i < n; ++i)
    if (state_[i] == 0) free_idx_[nfree_++] = i;
  const int nf = nfree_;
  if (nf < m) return false;
  for (int a = 0; a < nf; ++a)
    for (int c = 0; c <= a; ++c) chol_[a * n + c] = ws_[free_idx_[a] * n + free_idx_[c]];
  if (nf > 0 && !Cholesky(chol_.data(), nf, n)) return false;
  if (m == 0) return true;
  // xmat_ column-major by constraint: xmat_[k * n + a].
  for (int k = 0; k < m; ++k) {
    double* col = &xmat_[static_cast<size_t>(k) * n];
    for (int a = 0; a < nf; ++a) col[a] = js_[k * n + free_idx_[a]];
    ForwardSub(chol_.data(), nf, n, col);
  }
  for (int k = 0; k < m; ++k)
    for (int l = 0; l <= k; ++l) {
      double s = 0.0;
      const double* ck = &xmat_[static_cast<size_t>(k) * n];
      const double* cl = &xmat_[static_cast<size_t>(l) * n];
      for (int a = 0; a < nf; ++a) s += ck[a] * cl[a];
      smat_[k * m + l] = s;
    }
  return Cholesky(smat_.data(), m, m);
}

// Solves W_FF xF - J_F' y = rhs_f_ (size nf), J_F xF = rhs_m_ with the factors; writes
// xF into tvec_[0..nf) and y into rhs_m_.
void LviSolver::KktBackSolve() {
  const int n = n_, m = m_, nf = nfree_;
  double* t = tvec_.data();
  for (int a = 0; a < nf; ++a) t[a] = rhs_f_[a];
  if (nf > 0) ForwardSub(chol_.data(), nf, n, t);
  if (m > 0) {
    for (int k = 0; k < m; ++k) {
      const double* ck = &xmat_[static_cast<size_t>(k) * n];
      double s = 0.0;
      for (int a = 0; a < nf; ++a) s += ck[a] * t[a];
      rhs_m_[k] -= s;
    }
    ForwardSub(smat_.data(), m, m, rhs_m_.data());
    BackSub(smat_.data(), m, m, rhs_m_.data());
    for (int k = 0; k < m; ++k) {
      const double* ck = &xmat_[static_cast<size_t>(k) * n];
      const double yk = rhs_m_[k];
      for (int a = 0; a < nf; ++a) t[a] += ck[a] * yk;
    }
  }
  if (nf > 0) BackSub(chol_.data(), nf, n, t);
}

bool LviSolver::KktSolve() {
  const int n = n_, m = m_;
  if (!KktFactor()) return false;
  for (int i = 0; i < n; ++i)
    fixed_[i] = state_[i] < 0 ? lo_[i] : (state_[i] > 0 ? hi_[i] : 0.0);
  const int nf = nfree_;
  for (int a = 0; a < nf; ++a) {
    const int i = free_idx_[a];
    double s = -bs_[i];
    for (int j = 0; j < n; ++j)
      if (state_[j] != 0) s -= ws_[i * n + j] * fixed_[j];
    rhs_f_[a] = s;
  }
  for (int k = 0; k < m; ++k) {
    double s = ds_[k];
    for (int j = 0; j < n; ++j)
      if (state_[j] != 0) s -= js_[k * n + j] * fixed_[j];
    rhs_m_[k] = s;
  }
  KktBackSolve();
  for (int i = 0; i < n; ++i) xs_[i] = fixed_[i];
  for (int a = 0; a < nf; ++a) xs_[free_idx_[a]] = tvec_[a];
  for (int k = 0; k < m; ++k) ys_[k] = rhs_m_[k];
  return true;
}

// Differentiating the KKT system on the final active set in time (scaled space, D and R
// held fixed): Ws xsd - Js' ysd = -(Wsd xs + bsd - Jsd' ys) on free rows,
// Js xsd = dsd - Jsd xs, xsd_i = dxi_i / D_i on active bounds.
bool LviSolver::KktSolveDerivative(const QpDerivative& dqp) {
  const int n = n_, m = m_;
  for (int i = 0; i < n; ++i) state_[i] = prev_state_[i];
  if (!KktFactor()) return false;
  // fixed_ holds the active bounds' scaled derivatives.
  for (int i = 0; i < n; ++i) {
    double v = 0.0;
    if (state_[i] < 0) v = dqp.xi_lower[i];
    if (state_[i] > 0) v = dqp.xi_upper[i];
    if (inverted_ && lo_[i] == hi_[i]) v = 0.5 * (dqp.xi_lower[i] + dqp.xi_upper[i]);
    fixed_[i] = std::isfinite(v) ? v / dscale_[i] : 0.0;
  }
  const int nf = nfree_;
  for (int a = 0; a < nf; ++a) {
    const int i = free_idx_[a];
    // -(Wdot x + bdot - Jdot' y)_i in the original space, times D_i.
    double s = dqp.b[i];
    for (int j = 0; j < n; ++j) s += dqp.W(i, j) * x_[j];
    for (int k = 0; k < m; ++k) s -= dqp.J(k, i) * y_[k];
    s = -dscale_[i] * s;
    for (int j = 0; j < n; ++j)
      if (state_[j] != 0) s -= ws_[i * n + j] * fixed_[j];
    rhs_f_[a] = s;
  }
  for (int k = 0; k < m; ++k) {
    double s = dqp.d[k];
    for (int j = 0; j < n; ++j) s -= dqp.J(k, j) * x_[j];
    s *= rscale_[k];
    for (int j = 0; j < n; ++j)
      if (state_[j] != 0) s -= js_[k * n + j] * fixed_[j];
    rhs_m_[k] = s;
  }
  KktBackSolve();
  for (int i = 0; i < n; ++i) xdot_[i] = dscale_[i] * fixed_[i];
  for (int a = 0; a < nf; ++a) xdot_[free_idx_[a]] = dscale_[free_idx_[a]] * tvec_[a];
  return true;
}

// LVI residual (29) in the original space for the scaled iterate (xs_, ys_); writes x_, y_
// and nu_ (scaled bound multipliers D (W x + b - J' y)).
double LviSolver::Residual(const QpProblem& qp) {
  const int n = n_, m = m_;
  for (int i = 0; i < n; ++i) x_[i] = dscale_[i] * xs_[i];
  for (int k = 0; k < m; ++k) y_[k] = rscale_[k] * ys_[k];
  double dual = 0.0, primal = 0.0;
  for (int i = 0; i < n; ++i) {
    double nu = qp.b[i];
    for (int j = 0; j < n; ++j) nu += qp.W(i, j) * x_[j];
    for (int k = 0; k < m; ++k) nu -= qp.J(k, i) * y_[k];
    nu_[i] = dscale_[i] * nu;
    const double lo = lo_[i] * dscale_[i], hi = hi_[i] * dscale_[i];
    dual = std::max(dual, std::abs(x_[i] - Clamp(x_[i] - nu, lo, hi)));
    primal = std::max(primal, std::max(lo - x_[i], x_[i] - hi));
  }
  for (int k = 0; k < m; ++k) {
    double r = -qp.d[k];
    for (int j = 0; j < n; ++j) r += qp.J(k, j) * x_[j];
    primal = std::max(primal, std::abs(r));
  }
  info_.primal_residual = primal;
  info_.dual_residual = dual;
  info_.kkt_residual = std::max(primal, dual);
  return info_.kkt_residual;
}

bool LviSolver::IdentifyActiveSet() {
  bool changed = false;
  double worst = -1.0;
  worst_idx_ = -1;
  for (int i = 0; i < n_; ++i) {
    const double z = xs_[i] - nu_[i];
    int s = 0;
    if (lo_[i] == hi_[i] || z <= lo_[i]) {
      s = -1;
    } else if (z >= hi_[i]) {
      s = 1;
    }
    if (s != state_[i]) {
      changed = true;
      // Size of the violation that makes i change: a bound crossed or a wrong-sign multiplier.
      const double v = state_[i] == 0 ? std::max(lo_[i] - xs_[i], xs_[i] - hi_[i])
                                      : std::abs(nu_[i]);
      if (v > worst) {
        worst = v;
        worst_idx_ = i;
        worst_state_ = s;
      }
    }
    state_[i] = s;
  }
  return changed;
}

// One 94LVI projection-contraction step on u = [xs; ys] (scaled problem):
//   e = u - P_Omega(u - (M u + q)),  u <- u - (|e|^2 / |(I + M')e|^2) (I + M') e.
void LviSolver::ProjectionStep() {
  const int n = n_, m = m_;
  for (int i = 0; i < n; ++i) {
    double g = bs_[i];
    for (int j = 0; j < n; ++j) g += ws_[i * n + j] * xs_[j];
    for (int k = 0; k < m; ++k) g -= js_[k * n + i] * ys_[k];
    ex_[i] = xs_[i] - Clamp(xs_[i] - g, lo_[i], hi_[i]);
  }
  for (int k = 0; k < m; ++k) {
    double g = -ds_[k];
    for (int j = 0; j < n; ++j) g += js_[k * n + j] * xs_[j];
    ey_[k] = g;
  }
  double ee = 0.0, hh = 0.0;
  for (int i = 0; i < n; ++i) {
    double h = ex_[i];
    for (int j = 0; j < n; ++j) h += ws_[j * n + i] * ex_[j];
    for (int k = 0; k < m; ++k) h += js_[k * n + i] * ey_[k];
    gx_[i] = h;
    ee += ex_[i] * ex_[i];
    hh += h * h;
  }
  for (int k = 0; k < m; ++k) {
    double h = ey_[k];
    for (int j = 0; j < n; ++j) h -= js_[k * n + j] * ex_[j];
    gy_[k] = h;
    ee += ey_[k] * ey_[k];
    hh += h * h;
  }
  if (!(hh > 0.0)) return;
  const double step = ee / hh;
  for (int i = 0; i < n; ++i) xs_[i] -= step * gx_[i];
  for (int k = 0; k < m; ++k) ys_[k] -= step * gy_[k];
}

// Box-constrained least squares of J x = d in the scaled space, ties broken by the smallest
// scaled norm: min 1/2 |Js xs - ds|^2 + eps/2 |xs|^2, by a primal active-set method from a
// box point (monotone: every step stays in the box and does not increase the objective).
// Leaves the point in xs_ (ys_ = 0) and returns true if J x = d is met there.
bool LviSolver::SolveBoundedLeastSquares(const QpProblem& qp) {
  const int n = n_, m = m_;
  double tr = 0.0;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < m; ++k) tr += js_[k * n + i] * js_[k * n + i];
  const double eps = 1e-12 * std::max(tr / n, 1.0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      double s = i == j ? eps : 0.0;
      for (int k = 0; k < m; ++k) s += js_[k * n + i] * js_[k * n + j];
      qls_[i * n + j] = s;
    }
    double c = 0.0;
    for (int k = 0; k < m; ++k) c -= js_[k * n + i] * ds_[k];
    cls_[i] = c;
  }
  // Start: the box point nearest the warm/zero point; bounds it touches are active.
  for (int i = 0; i < n; ++i) {
    xls_[i] = Clamp(0.0, lo_[i], hi_[i]);
    ls_state_[i] = lo_[i] == hi_[i] ? -1 : (xls_[i] == lo_[i] ? -1 : (xls_[i] == hi_[i] ? 1 : 0));
  }
  ls_converged_ = false;
  for (int step = 0; step < 4 * n + 10; ++step) {
    int nf = 0;
    for (int i = 0; i < n; ++i)
      if (ls_state_[i] == 0) free_idx_[nf++] = i;
    // Newton step on the free set: Q_FF p = -(Q x + c)_F.
    for (int a2 = 0; a2 < nf; ++a2) {
      const int i = free_idx_[a2];
      for (int c2 = 0; c2 <= a2; ++c2) chol_[a2 * n + c2] = qls_[i * n + free_idx_[c2]];
      double g = cls_[i];
      for (int j = 0; j < n; ++j) g += qls_[i * n + j] * xls_[j];
      tvec_[a2] = -g;
    }
    double pmax = 0.0;
    if (nf > 0) {
      if (!Cholesky(chol_.data(), nf, n)) break;
      ForwardSub(chol_.data(), nf, n, tvec_.data());
      BackSub(chol_.data(), nf, n, tvec_.data());
      for (int a2 = 0; a2 < nf; ++a2) pmax = std::max(pmax, std::abs(tvec_[a2]));
    }
    double xmax = 1.0;
    for (int i = 0; i < n; ++i) xmax = std::max(xmax, std::abs(xls_[i]));
    if (pmax > 1e-14 * xmax) {
      double alpha = 1.0;
      int block = -1, block_state = 0;
      for (int a2 = 0; a2 < nf; ++a2) {
        const int i = free_idx_[a2];
        const double p = tvec_[a2];
        if (p < 0.0 && xls_[i] + alpha * p < lo_[i]) {
          alpha = (lo_[i] - xls_[i]) / p;
          block = i;
          block_state = -1;
        } else if (p > 0.0 && xls_[i] + alpha * p > hi_[i]) {
          alpha = (hi_[i] - xls_[i]) / p;
          block = i;
          block_state = 1;
        }
      }
      for (int a2 = 0; a2 < nf; ++a2) {
        const int i = free_idx_[a2];
        xls_[i] = Clamp(xls_[i] + alpha * tvec_[a2], lo_[i], hi_[i]);
      }
      if (block >= 0) {
        xls_[block] = block_state < 0 ? lo_[block] : hi_[block];
        ls_state_[block] = block_state;
        continue;
      }
    }
    // At the minimum on this set: release the bound with the most wrong-signed multiplier.
    int release = -1;
    double worst = 1e-13;
    for (int i = 0; i < n; ++i) {
      if (ls_state_[i] == 0 || lo_[i] == hi_[i]) continue;
      double g = cls_[i];
      for (int j = 0; j < n; ++j) g += qls_[i * n + j] * xls_[j];
      const double v = ls_state_[i] < 0 ? -g : g;  // > 0: moving inward decreases the objective
      if (v > worst) {
        worst = v;
        release = i;
      }
    }
    if (release < 0) {
      ls_converged_ = true;
      break;
    }
    ls_state_[release] = 0;
  }
  for (int i = 0; i < n; ++i) xs_[i] = Clamp(xls_[i], lo_[i], hi_[i]);
  for (int k = 0; k < m; ++k) ys_[k] = 0.0;
  double dmax = 0.0, rmax = 0.0;
  for (int k = 0; k < m; ++k) {
    double r = -qp.d[k];
    for (int j = 0; j < n; ++j) r += qp.J(k, j) * dscale_[j] * xs_[j];
    rmax = std::max(rmax, std::abs(r));
    dmax = std::max(dmax, std::abs(qp.d[k]));
  }
  // Only a converged least-squares solution can prove infeasibility.
  return !ls_converged_ || rmax <= 1e-6 * (1.0 + dmax);
}

// Primal active-set method on the QP from a feasible point in xs_ (J x = d, inside the box)
// with working set state_: minimise on the working set (reduced KKT), step towards that
// minimiser until a bound blocks (add it), or, at the minimiser, release the bound whose
// multiplier has the wrong sign. Finite; every iterate stays feasible. True when optimal.
bool LviSolver::PrimalActiveSet(const QpProblem& qp, int* iters) {
  const int n = n_;
  std::copy(xs_.begin(), xs_.end(), xls_.begin());  // current feasible point
  for (int step = 0; step < 6 * n + 20 && *iters < settings_.max_iterations; ++step) {
    ++*iters;
    ++info_.kkt_solves;
    if (!KktSolve()) {
      // Working set too large for J: free the first removable bound and retry.
      int rel = -1;
      for (int i = 0; i < n && rel < 0; ++i)
        if (state_[i] != 0 && lo_[i] != hi_[i]) rel = i;
      if (rel < 0) return false;
      state_[rel] = 0;
      continue;
    }
    // xs_ is the minimiser on the working set; p = xs_ - xls_.
    double alpha = 1.0;
    int block = -1, block_state = 0;
    double pmax = 0.0, xmax = 1.0;
    for (int i = 0; i < n; ++i) {
      const double p = xs_[i] - xls_[i];
      pmax = std::max(pmax, std::abs(p));
      xmax = std::max(xmax, std::abs(xls_[i]));
      if (state_[i] != 0) continue;
      if (p < 0.0 && xls_[i] + alpha * p < lo_[i]) {
        alpha = (lo_[i] - xls_[i]) / p;
        block = i;
        block_state = -1;
      } else if (p > 0.0 && xls_[i] + alpha * p > hi_[i]) {
        alpha = (hi_[i] - xls_[i]) / p;
        block = i;
        block_state = 1;
      }
    }
    if (block >= 0 && pmax > 1e-15 * xmax) {
      for (int i = 0; i < n; ++i) xls_[i] = Clamp(xls_[i] + alpha * (xs_[i] - xls_[i]), lo_[i], hi_[i]);
      xls_[block] = block_state < 0 ? lo_[block] : hi_[block];
      state_[block] = block_state;
      continue;
    }
    std::copy(xs_.begin(), xs_.end(), xls_.begin());
    const double r = Residual(qp);  // fills nu_
    if (r <= settings_.tolerance) return true;
    int rel = -1;
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
      if (state_[i] == 0 || lo_[i] == hi_[i]) continue;
      const double v = state_[i] < 0 ? -nu_[i] : nu_[i];
      if (v > worst) {
        worst = v;
        rel = i;
      }
    }
    if (rel < 0) return false;  // optimal set, residual above tolerance (round-off)
    state_[rel] = 0;
  }
  return false;
}

void LviSolver::SolveDiscrete(const QpProblem& qp) {
  const int n = n_, m = m_;
  ScaleProblem(qp);
  const bool warm = settings_.warm_start && have_warm_;
  for (int i = 0; i < n; ++i) {
    state_[i] = warm ? prev_state_[i] : 0;
    if (lo_[i] == hi_[i]) state_[i] = -1;
    if ((state_[i] < 0 && lo_[i] == -kInf) || (state_[i] > 0 && hi_[i] == kInf)) state_[i] = 0;
    xs_[i] = Clamp(warm ? x_[i] / dscale_[i] : 0.0, lo_[i], hi_[i]);
  }
  for (int k = 0; k < m; ++k) ys_[k] = warm ? y_[k] / rscale_[k] : 0.0;

  const double tol = settings_.tolerance;
  int iters = 0;
  double best = kInf;
  auto keep_best = [&](double r) {
    if (r < best) {
      best = r;
      std::copy(xs_.begin(), xs_.end(), best_x_.begin());
      std::copy(ys_.begin(), ys_.end(), best_y_.begin());
      std::copy(state_.begin(), state_.end(), prev_state_.begin());
    }
  };
  // Active-set attempts from the current state_; true when accepted. When the full
  // primal-dual update gives a singular reduced KKT system (too many bounds at once), fall
  // back to changing only the most violated bound of the last consistent set.
  auto active_set_attempt = [&]() {
    bool have_last = false;
    for (int s = 0; s < settings_.active_set_steps && iters < settings_.max_iterations; ++s) {
      ++iters;
      ++info_.kkt_solves;
      if (!KktSolve()) {
        if (!have_last || last_worst_ < 0) return false;
        std::copy(last_state_.begin(), last_state_.end(), state_.begin());
        state_[last_worst_] = last_worst_state_;
        have_last = false;
        continue;
      }
      const double r = Residual(qp);
      keep_best(r);
      if (r <= tol) return true;
      std::copy(state_.begin(), state_.end(), last_state_.begin());
      if (!IdentifyActiveSet()) return false;  // consistent set, residual from round-off
      have_last = true;
      last_worst_ = worst_idx_;
      last_worst_state_ = worst_state_;
    }
    return false;
  };

  bool done = false;
  if (settings_.active_set) done = active_set_attempt();
  if (!done) {
    // Feasibility first: an infeasible QP never converges, so report it at once.
    if (!SolveBoundedLeastSquares(qp)) {
      ++iters;
      Residual(qp);
      std::fill(state_.begin(), state_.end(), 0);
      for (int i = 0; i < n; ++i) {
        if (xs_[i] <= lo_[i]) state_[i] = -1;
        if (xs_[i] >= hi_[i]) state_[i] = 1;
      }
      std::copy(state_.begin(), state_.end(), prev_state_.begin());
      info_.iterations = iters;
      info_.status = Status::kInfeasible;
      info_.active_bounds = 0;
      for (int i = 0; i < n; ++i) info_.active_bounds += state_[i] != 0;
      for (int i = 0; i < n; ++i) x_[i] = dscale_[i] * xs_[i];
      y_.setZero();
      have_warm_ = true;
      return;
    }
    if (settings_.active_set && ls_converged_) {
      // Exact and finite: a primal active-set method from the feasible least-squares point.
      for (int i = 0; i < n; ++i) state_[i] = ls_state_[i];
      if (PrimalActiveSet(qp, &iters)) {
        done = true;
        keep_best(Residual(qp));
      }
    }
  }
  if (!done) {
    // Start the projection from the best point so far (or the least-squares point).
    if (best < kInf) {
      std::copy(best_x_.begin(), best_x_.end(), xs_.begin());
      std::copy(best_y_.begin(), best_y_.end(), ys_.begin());
    } else if (warm) {
      for (int i = 0; i < n; ++i) xs_[i] = Clamp(x_[i] / dscale_[i], lo_[i], hi_[i]);
      for (int k = 0; k < m; ++k) ys_[k] = y_[k] / rscale_[k];
    }
    if (!settings_.active_set && !warm) {
      std::fill(xs_.begin(), xs_.end(), 0.0);
      for (int i = 0; i < n; ++i) xs_[i] = Clamp(0.0, lo_[i], hi_[i]);
      std::fill(ys_.begin(), ys_.end(), 0.0);
    }
    const int period = std::max(1, settings_.projection_period);
    int since = 0;
    while (iters < settings_.max_iterations) {
      if (TimeUp()) break;
      ProjectionStep();
      ++iters;
      const double r = Residual(qp);
      IdentifyActiveSet();
      keep_best(r);
      if (r <= tol) {
        done = true;
        break;
      }
      if (settings_.active_set && ++since >= period) {
        since = 0;
        // Try the exact finish on the identified set, then resume from the iterate.
        std::copy(xs_.begin(), xs_.end(), ex_.begin());
        std::copy(ys_.begin(), ys_.end(), ey_.begin());
        if (active_set_attempt()) {
          done = true;
          break;
        }
        std::copy(ex_.begin(), ex_.end(), xs_.begin());
        std::copy(ey_.begin(), ey_.end(), ys_.begin());
      }
    }
  }
  if (!done) {
    std::copy(best_x_.begin(), best_x_.end(), xs_.begin());
    std::copy(best_y_.begin(), best_y_.end(), ys_.begin());
  }
  const double r = Residual(qp);
  if (done) {
    std::copy(state_.begin(), state_.end(), prev_state_.begin());
  }
  info_.iterations = iters;
  info_.active_bounds = 0;
  for (int i = 0; i < n; ++i) info_.active_bounds += prev_state_[i] != 0;
  if (inverted_) {
    info_.status = Status::kInfeasible;
  } else if (r <= tol) {
    info_.status = Status::kSolved;
  } else if (r <= settings_.inaccurate_tolerance) {
    info_.status = Status::kInaccurate;
  } else {
    info_.status = Status::kMaxIterations;
  }
  have_warm_ = true;
}

// The paper's network (30), du/dt = gamma (I + M') (P_Omega(u - (M u + q)) - u), integrated
// by explicit Euler over network_dt (at least network_substeps steps, more if needed for
// stability); u persists across calls.
void LviSolver::SolveNetwork(const QpProblem& qp) {
  const int n = n_, m = m_;
  inverted_ = false;
  for (int i = 0; i < n; ++i) {
    dscale_[i] = 1.0;
    double lo = qp.xi_lower[i], hi = qp.xi_upper[i];
    if (lo > hi) {
      lo = hi = 0.5 * (lo + hi);
      inverted_ = true;
    }
    lo_[i] = lo;
    hi_[i] = hi;
  }
  for (int k = 0; k < m; ++k) rscale_[k] = 1.0;
  if (!net_init_ || !settings_.warm_start) {
    std::fill(net_u_.begin(), net_u_.end(), 0.0);
    net_init_ = true;
  }
  double* u = net_u_.data();
  double* du = net_du_.data();
  // Explicit Euler is stable for h gamma |I + M'| |M| < 2: take at least that many substeps
  // (bounded by network_max_substeps), so a large gamma does not blow the network up.
  double mnorm = 0.0;
  for (int i = 0; i < n; ++i) {
    double r = 0.0;
    for (int j = 0; j < n; ++j) r += std::abs(qp.W(i, j));
    for (int k = 0; k < m; ++k) r += std::abs(qp.J(k, i));
    mnorm = std::max(mnorm, r);
  }
  for (int k = 0; k < m; ++k) {
    double r = 0.0;
    for (int j = 0; j < n; ++j) r += std::abs(qp.J(k, j));
    mnorm = std::max(mnorm, r);
  }
  const double gamma = settings_.gamma;
  const double needed = std::ceil(settings_.network_dt * gamma * (1.0 + mnorm) * mnorm);
  const int substeps = static_cast<int>(
      std::min<double>(settings_.network_max_substeps,
                       std::max<double>(settings_.network_substeps, needed)));
  const double h = settings_.network_dt / substeps;
  for (int s = 0; s < substeps; ++s) {
    for (int i = 0; i < n; ++i) {
      double g = qp.b[i];
      for (int j = 0; j < n; ++j) g += qp.W(i, j) * u[j];
      for (int k = 0; k < m; ++k) g -= qp.J(k, i) * u[n + k];
      ex_[i] = Clamp(u[i] - g, lo_[i], hi_[i]) - u[i];  // P(u - (Mu + q)) - u, x part
    }
    for (int k = 0; k < m; ++k) {
      double g = -qp.d[k];
      for (int j = 0; j < n; ++j) g += qp.J(k, j) * u[j];
      ey_[k] = -g;
    }
    for (int i = 0; i < n; ++i) {
      double v = ex_[i];
      for (int j = 0; j < n; ++j) v += qp.W(j, i) * ex_[j];
      for (int k = 0; k < m; ++k) v += qp.J(k, i) * ey_[k];
      du[i] = gamma * v;
    }
    for (int k = 0; k < m; ++k) {
      double v = ey_[k];
      for (int j = 0; j < n; ++j) v -= qp.J(k, j) * ex_[j];
      du[n + k] = gamma * v;
    }
    for (int i = 0; i < n + m; ++i) u[i] += h * du[i];
  }
  for (int i = 0; i < n; ++i) {
    xs_[i] = u[i];
    xdot_[i] = du[i];
  }
  for (int k = 0; k < m; ++k) ys_[k] = u[n + k];
  const double r = Residual(qp);
  info_.iterations = substeps;
  if (inverted_) {
    info_.status = Status::kInfeasible;
  } else if (r <= settings_.tolerance) {
    info_.status = Status::kSolved;
  } else if (r <= settings_.inaccurate_tolerance) {
    info_.status = Status::kInaccurate;
  } else {
    info_.status = Status::kMaxIterations;
  }
}

}  // namespace lvi::qp
