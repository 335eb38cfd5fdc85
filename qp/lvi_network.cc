// The paper's network (30) against the moving QP. See lvi_network.h.
#include "qp/lvi_network.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace lvi::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kNewtonSteps = 12;     // per backward-Euler step (LviNetwork::BackwardEuler)
constexpr int kLineSearchSteps = 12;  // step halvings per Newton step
constexpr int kMaxHalvings = 6;  // a substep is split into at most 2^6 pieces

double Clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

// Linear blend of two bounds; an infinite end keeps the current (this tick's) value.
double BlendBound(double a, double b, double lambda) {
  if (!std::isfinite(a) || !std::isfinite(b)) return b;
  return a + lambda * (b - a);
}

}  // namespace

LviNetwork::LviNetwork(int n, int m, const NetworkSettings& s) : n_(n), m_(m), settings_(s) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("LviNetwork: " + what); };
  if (n < 1) fail("expected n >= 1, got " + std::to_string(n));
  if (m < 0) fail("expected m >= 0, got " + std::to_string(m));
  if (!(s.gamma > 0.0)) fail("expected gamma > 0, got " + std::to_string(s.gamma));
  if (!(s.dt_s > 0.0)) fail("expected dt > 0, got " + std::to_string(s.dt_s));
  if (s.min_substeps < 1) fail("expected min_substeps >= 1, got " + std::to_string(s.min_substeps));
  if (s.max_substeps < s.min_substeps)
    fail("expected max_substeps >= min_substeps, got " + std::to_string(s.max_substeps));
  if (!(s.tolerance > 0.0) || !(s.inaccurate_tolerance > 0.0)) fail("expected tolerances > 0");
  if (s.implicit_substeps < 1)
    fail("expected implicit_substeps >= 1, got " + std::to_string(s.implicit_substeps));
  x_.setZero(n);
  y_.setZero(m);
  xdot_.setZero(n);
  const auto nn = static_cast<size_t>(n), mm = static_cast<size_t>(m);
  for (auto* v : {&w0_, &w1_, &wb_, &cw_, &pw_}) v->assign(nn * nn, 0.0);
  for (auto* v : {&j0_, &j1_, &jb_, &cj_, &pj_}) v->assign(mm * nn, 0.0);
  for (auto* v : {&b0_, &b1_, &bb_, &lo0_, &lo1_, &lob_, &hi0_, &hi1_, &hib_, &ex_, &cb_, &pb_,
                  &clo_, &chi_, &plo_, &phi_, &dsc_})
    v->assign(nn, 0.0);
  for (auto* v : {&d0_, &d1_, &db_, &ey_, &cd_, &pd_, &rsc_}) v->assign(mm, 0.0);
  u_.assign(nn + mm, 0.0);
  du_.assign(nn + mm, 0.0);
  a_.setZero(n + m, n + m);
  k_.setZero(n + m, n + m);
  step_.setZero(n + m);
  rhs_.setZero(n + m);
  bev_.assign(nn + mm, 0.0);
  bet_.assign(nn + mm, 0.0);
  trial_pattern_.assign(nn, 0);
  pattern_.assign(nn, 0);
  lu_ = Eigen::PartialPivLU<Eigen::MatrixXd>(n + m);
}

const char* ToString(NetworkIntegrator integrator) {
  return integrator == NetworkIntegrator::kExplicitEuler ? "explicit_euler" : "implicit_euler";
}

void LviNetwork::Reset() {
  have_prev_ = false;
  std::fill(u_.begin(), u_.end(), 0.0);
  std::fill(du_.begin(), du_.end(), 0.0);
  x_.setZero();
  y_.setZero();
  xdot_.setZero();
}

bool LviNetwork::Validate(const QpProblem& qp) const { return QpInputOk(qp, n_, m_); }

void LviNetwork::ScaleInto(const std::vector<double>& w, const std::vector<double>& j,
                           const std::vector<double>& b, const std::vector<double>& d,
                           const std::vector<double>& lo, const std::vector<double>& hi,
                           std::vector<double>& ws, std::vector<double>& js, std::vector<double>& bs,
                           std::vector<double>& ds, std::vector<double>& los,
                           std::vector<double>& his) const {
  const int n = n_, m = m_;
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < n; ++c) {
      const size_t ic = static_cast<size_t>(i) * n + c;
      ws[ic] = dsc_[i] * w[ic] * dsc_[c];
    }
    bs[i] = dsc_[i] * b[i];
    los[i] = lo[i] / dsc_[i];
    his[i] = hi[i] / dsc_[i];
  }
  for (int k = 0; k < m; ++k) {
    for (int c = 0; c < n; ++c) {
      const size_t kc = static_cast<size_t>(k) * n + c;
      js[kc] = rsc_[k] * j[kc] * dsc_[c];
    }
    ds[k] = rsc_[k] * d[k];
  }
}

void LviNetwork::Blend(double lambda) {
  const size_t nn = static_cast<size_t>(n_) * n_, mn = static_cast<size_t>(m_) * n_;
  if (lambda >= 1.0) {
    std::copy(w1_.begin(), w1_.end(), wb_.begin());
    std::copy(j1_.begin(), j1_.end(), jb_.begin());
    std::copy(b1_.begin(), b1_.end(), bb_.begin());
    std::copy(d1_.begin(), d1_.end(), db_.begin());
    std::copy(lo1_.begin(), lo1_.end(), lob_.begin());
    std::copy(hi1_.begin(), hi1_.end(), hib_.begin());
    return;
  }
  const double a = 1.0 - lambda;
  for (size_t i = 0; i < nn; ++i) wb_[i] = a * w0_[i] + lambda * w1_[i];
  for (size_t i = 0; i < mn; ++i) jb_[i] = a * j0_[i] + lambda * j1_[i];
  for (int i = 0; i < n_; ++i) {
    bb_[i] = a * b0_[i] + lambda * b1_[i];
    lob_[i] = BlendBound(lo0_[i], lo1_[i], lambda);
    hib_[i] = BlendBound(hi0_[i], hi1_[i], lambda);
  }
  for (int k = 0; k < m_; ++k) db_[k] = a * d0_[k] + lambda * d1_[k];
}

void LviNetwork::Field(const double* u, double* du) {
  const int n = n_, m = m_;
  const double* y = u + n;
  // e = P(u - (M u + q)) - u:  x part clamp(x - (W x + b - J'y)) - x, y part -(J x - d).
  for (int i = 0; i < n; ++i) {
    double g = bb_[i];
    const double* wr = &wb_[static_cast<size_t>(i) * n];
    for (int j = 0; j < n; ++j) g += wr[j] * u[j];
    ex_[i] = g;
  }
  for (int k = 0; k < m; ++k) {
    const double* jr = &jb_[static_cast<size_t>(k) * n];
    double g = -db_[k];
    for (int j = 0; j < n; ++j) {
      g += jr[j] * u[j];
      ex_[j] -= jr[j] * y[k];
    }
    ey_[k] = -g;
  }
  for (int i = 0; i < n; ++i) ex_[i] = Clamp(u[i] - ex_[i], lob_[i], hib_[i]) - u[i];
  // du = gamma (I + M') e, M' = [[W, J'], [-J, 0]].
  const double gamma = settings_.gamma;
  for (int i = 0; i < n; ++i) {
    double v = ex_[i];
    const double* wr = &wb_[static_cast<size_t>(i) * n];  // W symmetric: row i = column i
    for (int j = 0; j < n; ++j) v += wr[j] * ex_[j];
    du[i] = v;
  }
  for (int k = 0; k < m; ++k) {
    const double* jr = &jb_[static_cast<size_t>(k) * n];
    double v = ey_[k];
    for (int j = 0; j < n; ++j) {
      v -= jr[j] * ex_[j];
      du[j] += jr[j] * ey_[k];
    }
    du[n + k] = v;
  }
  for (int i = 0; i < n + m; ++i) du[i] *= gamma;
}

// The projection's pattern at u (-1 / +1 = x_i clamped at its lower / upper bound, 0 = free)
// with the blended data; returns true if it differs from `pattern` (which it overwrites).
// Each pattern is a set {z_i < lo_i}, {lo_i <= z_i <= hi_i} or {z_i > hi_i} per coordinate,
// z = u - (M u + q) affine in u: a segment whose ends share a pattern stays in it.
bool LviNetwork::ReadPattern(const double* u, std::vector<int>& pattern) const {
  const int n = n_, m = m_;
  bool changed = false;
  for (int i = 0; i < n; ++i) {
    const double* wr = &wb_[static_cast<size_t>(i) * n];
    double g = bb_[i];
    for (int j = 0; j < n; ++j) g += wr[j] * u[j];
    for (int k = 0; k < m; ++k) g -= jb_[static_cast<size_t>(k) * n + i] * u[n + k];
    const double z = u[i] - g;
    const int c = z < lob_[i] ? -1 : (z > hib_[i] ? 1 : 0);
    changed = changed || c != pattern[static_cast<size_t>(i)];
    pattern[static_cast<size_t>(i)] = c;
  }
  return changed;
}

// K = I + h gamma (I + M') A for the pattern in pattern_, factorised into lu_. A: rows of M
// for free x_i and for y, of the identity for clamped x_i (f's Jacobian is -gamma (I + M') A).
void LviNetwork::FactorStepMatrix(double h) {
  const int n = n_, m = m_, N = n + m;
  for (int i = 0; i < n; ++i) {
    const double* wr = &wb_[static_cast<size_t>(i) * n];
    for (int j = 0; j < N; ++j) a_(i, j) = 0.0;
    if (pattern_[static_cast<size_t>(i)] != 0) {
      a_(i, i) = 1.0;
    } else {
      for (int j = 0; j < n; ++j) a_(i, j) = wr[j];
      for (int k = 0; k < m; ++k) a_(i, n + k) = -jb_[static_cast<size_t>(k) * n + i];
    }
  }
  for (int k = 0; k < m; ++k) {
    const double* jr = &jb_[static_cast<size_t>(k) * n];
    for (int j = 0; j < n; ++j) a_(n + k, j) = jr[j];
    for (int l = 0; l < m; ++l) a_(n + k, n + l) = 0.0;
  }
  // (I + M') = [[I + W, J'], [-J, I]].
  const double hg = h * settings_.gamma;
  for (int c = 0; c < N; ++c) {
    for (int i = 0; i < n; ++i) {
      const double* wr = &wb_[static_cast<size_t>(i) * n];
      double v = a_(i, c);
      for (int j = 0; j < n; ++j) v += wr[j] * a_(j, c);
      for (int k = 0; k < m; ++k) v += jb_[static_cast<size_t>(k) * n + i] * a_(n + k, c);
      k_(i, c) = hg * v;
    }
    for (int k = 0; k < m; ++k) {
      const double* jr = &jb_[static_cast<size_t>(k) * n];
      double v = a_(n + k, c);
      for (int j = 0; j < n; ++j) v -= jr[j] * a_(j, c);
      k_(n + k, c) = hg * v;
    }
    k_(c, c) += 1.0;
  }
  lu_.compute(k_);
}

// R(v) = v - u0 - h f(v) into rhs_ (the blended data); returns |R|^2.
double LviNetwork::BackwardEulerResidual(double h, const double* u0, const double* v, double* dv) {
  const int N = n_ + m_;
  Field(v, dv);
  double r = 0.0;
  for (int i = 0; i < N; ++i) {
    rhs_[i] = v[i] - u0[i] - h * dv[i];
    r += rhs_[i] * rhs_[i];
  }
  return r;
}

// Backward Euler v = u0 + h f(v) by Newton's method on R(v) = v - u0 - h f(v), with the
// pattern read at each iterate and a backtracking line search on |R|. Within one pattern R
// is affine, so a full Newton step that stays in the pattern it was built for solves R(v) = 0
// exactly; otherwise the step is accepted only if it decreases |R| (the kinks of P otherwise
// make the iteration cycle between patterns when gamma h is large). Returns false if neither
// the exact landing nor |R| <= 1e-13 (1 + |u0|) happened within kNewtonSteps (v holds the
// best iterate then).
bool LviNetwork::BackwardEuler(double h, const double* u0, double* v, double* dv) {
  const int N = n_ + m_;
  double unorm = 0.0;
  for (int i = 0; i < N; ++i) {
    v[i] = u0[i];
    unorm = std::max(unorm, std::abs(u0[i]));
  }
  const double tiny = 1e-13 * (1.0 + unorm);
  double* trial = bet_.data();
  double rn = BackwardEulerResidual(h, u0, v, dv);
  for (int it = 0; it < kNewtonSteps; ++it) {
    if (rn <= tiny * tiny) return true;
    ReadPattern(v, pattern_);
    FactorStepMatrix(h);
    step_.noalias() = lu_.solve(rhs_);
    ++newton_steps_;
    double t = 1.0;
    bool accepted = false;
    for (int ls = 0; ls < kLineSearchSteps && !accepted; ++ls, t *= 0.5) {
      for (int i = 0; i < N; ++i) trial[i] = v[i] - t * step_[i];
      if (t == 1.0) {
        trial_pattern_ = pattern_;
        if (!ReadPattern(trial, trial_pattern_)) {  // landed in its own pattern: exact
          for (int i = 0; i < N; ++i) v[i] = trial[i];
          return true;
        }
      }
      const double r = BackwardEulerResidual(h, u0, trial, dv);
      if (r <= (1.0 - 1e-4 * t) * rn) {
        for (int i = 0; i < N; ++i) v[i] = trial[i];
        rn = r;
        accepted = true;
      }
    }
    if (!accepted) return false;
  }
  return rn <= tiny * tiny;
}

// One substep of length h: backward Euler; where Newton does not settle on a pattern (the
// step crosses a kink of the field), two half steps, down to kMaxHalvings; at that depth the
// last Newton iterate is taken.
void LviNetwork::ImplicitSubstep(double h, double* u, double* du, int depth) {
  const int N = n_ + m_;
  double* v = bev_.data();
  if (BackwardEuler(h, u, v, du) || depth >= kMaxHalvings) {
    for (int i = 0; i < N; ++i) u[i] = v[i];
    return;
  }
  ImplicitSubstep(0.5 * h, u, du, depth + 1);
  ImplicitSubstep(0.5 * h, u, du, depth + 1);
}

int LviNetwork::IntegrateExplicit(bool interp, double* u, double* du, double h, int substeps) {
  for (int s = 0; s < substeps; ++s) {
    if (interp) Blend(static_cast<double>(s) / substeps);
    else if (s == 0) Blend(1.0);
    Field(u, du);
    for (int i = 0; i < n_ + m_; ++i) u[i] += h * du[i];
  }
  return substeps;
}

int LviNetwork::IntegrateImplicit(bool interp, double* u, double* du) {
  const int substeps = settings_.implicit_substeps;
  const double h = settings_.dt_s / substeps;
  for (int s = 0; s < substeps; ++s) {
    // Backward Euler: the field (and its pattern's matrix) with the data at the substep's end.
    if (interp) Blend(static_cast<double>(s + 1) / substeps);
    else if (s == 0) Blend(1.0);
    ImplicitSubstep(h, u, du, 0);
  }
  return substeps;
}

const Info& LviNetwork::Step(const QpProblem& qp) {
  info_ = Info();
  newton_steps_ = 0;
  if (!Validate(qp)) {
    info_.status = Status::kInvalidInput;
    info_.kkt_residual = info_.primal_residual = info_.dual_residual = kInf;
    return info_;
  }
  const int n = n_, m = m_;
  // This tick's QP, raw (inverted boxes fixed at the midpoint), into the c* buffers.
  inverted_ = false;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) cw_[static_cast<size_t>(i) * n + j] = qp.W(i, j);
    cb_[i] = qp.b[i];
    double lo = qp.xi_lower[i], hi = qp.xi_upper[i];
    if (lo > hi) {
      lo = hi = 0.5 * (lo + hi);
      inverted_ = true;
    }
    clo_[i] = lo;
    chi_[i] = hi;
  }
  for (int k = 0; k < m; ++k) {
    for (int j = 0; j < n; ++j) cj_[static_cast<size_t>(k) * n + j] = qp.J(k, j);
    cd_[k] = qp.d[k];
  }
  // Scaling from this tick's QP (D = diag(W)^-1/2, unit rows of J D), or none.
  JacobiScaling(qp, settings_.scaling, dsc_.data(), rsc_.data());
  const bool interp = settings_.interpolate && have_prev_;
  // The two ends of the tick in the scaled variables: "0" = previous QP, "1" = this one.
  ScaleInto(cw_, cj_, cb_, cd_, clo_, chi_, w1_, j1_, b1_, d1_, lo1_, hi1_);
  if (interp) ScaleInto(pw_, pj_, pb_, pd_, plo_, phi_, w0_, j0_, b0_, d0_, lo0_, hi0_);
  else ScaleInto(cw_, cj_, cb_, cd_, clo_, chi_, w0_, j0_, b0_, d0_, lo0_, hi0_);
  // The state persists unscaled; integrate it in this tick's scaling.
  for (int i = 0; i < n; ++i) u_[i] /= dsc_[i];
  for (int k = 0; k < m; ++k) u_[n + k] /= rsc_[k];
  const bool implicit = settings_.integrator == NetworkIntegrator::kImplicitEuler;
  // |M| (max absolute row sum) over both ends, for explicit Euler's stability-driven substep
  // count.
  double mnorm = 0.0;
  for (const auto* w : {&w0_, &w1_}) {
    const auto& jm = (w == &w0_) ? j0_ : j1_;
    for (int i = 0; i < n; ++i) {
      double r = 0.0;
      for (int j = 0; j < n; ++j) r += std::abs((*w)[static_cast<size_t>(i) * n + j]);
      for (int k = 0; k < m; ++k) r += std::abs(jm[static_cast<size_t>(k) * n + i]);
      mnorm = std::max(mnorm, r);
    }
    for (int k = 0; k < m; ++k) {
      double r = 0.0;
      for (int j = 0; j < n; ++j) r += std::abs(jm[static_cast<size_t>(k) * n + j]);
      mnorm = std::max(mnorm, r);
    }
  }
  const double dt = settings_.dt_s;
  const double needed = std::ceil(dt * settings_.gamma * (1.0 + mnorm) * mnorm);
  const int substeps = implicit ? settings_.implicit_substeps
                                : static_cast<int>(std::min<double>(
                                      settings_.max_substeps,
                                      std::max<double>(settings_.min_substeps, needed)));
  const double h = dt / substeps;
  double* u = u_.data();
  double* du = du_.data();
  int settle_steps = 0;
  if (!have_prev_ && settings_.settle_time_s > 0.0) {
    // Start-up: the network runs on the first QP (held) until its residual (29) is at most
    // tolerance or settle_time s of network time have passed, checked every 100 substeps.
    Blend(1.0);
    const long cap = static_cast<long>(std::ceil(settings_.settle_time_s / h));
    for (long s = 0; s < cap; ++s) {
      Field(u, du);
      if (s % 100 == 0) {
        double r = 0.0;
        for (int i = 0; i < n; ++i)
          r = std::max(r, std::max(std::abs(ex_[i]), std::max(lo1_[i] - u[i], u[i] - hi1_[i])));
        for (int k = 0; k < m; ++k) r = std::max(r, std::abs(ey_[k]));
        if (r <= settings_.tolerance) break;
      }
      if (implicit) ImplicitSubstep(h, u, du, 0);
      else for (int i = 0; i < n + m; ++i) u[i] += h * du[i];
      ++settle_steps;
    }
  }
  const int steps = implicit ? IntegrateImplicit(interp, u, du)
                             : IntegrateExplicit(interp, u, du, h, substeps);
  // End of the tick: this tick's QP; xdot = the network's dx/dt there (original variables).
  Blend(1.0);
  Field(u, du);
  for (int i = 0; i < n; ++i) {
    u[i] *= dsc_[i];
    x_[i] = u[i];
    xdot_[i] = dsc_[i] * du[i];
  }
  for (int k = 0; k < m; ++k) {
    u[n + k] *= rsc_[k];
    y_[k] = u[n + k];
  }
  // Residual (29) of the end state with this tick's original data.
  double primal = 0.0, dual = 0.0;
  for (int i = 0; i < n; ++i) {
    double nu = cb_[i];
    for (int j = 0; j < n; ++j) nu += cw_[static_cast<size_t>(i) * n + j] * x_[j];
    for (int k = 0; k < m; ++k) nu -= cj_[static_cast<size_t>(k) * n + i] * y_[k];
    dual = std::max(dual, std::abs(x_[i] - Clamp(x_[i] - nu, clo_[i], chi_[i])));
    primal = std::max(primal, std::max(clo_[i] - x_[i], x_[i] - chi_[i]));
  }
  for (int k = 0; k < m; ++k) {
    double r = -cd_[k];
    for (int j = 0; j < n; ++j) r += cj_[static_cast<size_t>(k) * n + j] * x_[j];
    primal = std::max(primal, std::abs(r));
  }
  info_.iterations = steps + settle_steps;
  info_.matvecs = implicit ? newton_steps_ : 2 * (steps + settle_steps + 1);
  info_.primal_residual = primal;
  info_.dual_residual = dual;
  info_.kkt_residual = std::max(primal, dual);
  info_.status = inverted_ ? Status::kInfeasible
                           : StatusFromResidual(info_.kkt_residual, settings_.tolerance,
                                                settings_.inaccurate_tolerance);
  // This QP (raw) becomes the start of the next tick's interpolation.
  pw_ = cw_;  // same sizes: copies, no allocation
  pj_ = cj_;
  pb_ = cb_;
  pd_ = cd_;
  plo_ = clo_;
  phi_ = chi_;
  have_prev_ = true;
  return info_;
}

}  // namespace lvi::qp

// Not inversion-free since the implicit integrator (one small LU per substep): no
// qp/inversion_free_check.h here. The explicit-Euler path still uses products and the clamp only.
