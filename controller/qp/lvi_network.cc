// The paper's network (30) against the moving QP. See lvi_network.h.
#include "controller/qp/lvi_network.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace lvi::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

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
  if (!(s.dt > 0.0)) fail("expected dt > 0, got " + std::to_string(s.dt));
  if (s.min_substeps < 1) fail("expected min_substeps >= 1, got " + std::to_string(s.min_substeps));
  if (s.max_substeps < s.min_substeps)
    fail("expected max_substeps >= min_substeps, got " + std::to_string(s.max_substeps));
  if (!(s.tolerance > 0.0) || !(s.inaccurate_tolerance > 0.0)) fail("expected tolerances > 0");
  x_.setZero(n);
  y_.setZero(m);
  xdot_.setZero(n);
  const auto nn = static_cast<size_t>(n), mm = static_cast<size_t>(m);
  for (auto* v : {&w0_, &w1_, &wb_}) v->assign(nn * nn, 0.0);
  for (auto* v : {&j0_, &j1_, &jb_}) v->assign(mm * nn, 0.0);
  for (auto* v : {&b0_, &b1_, &bb_, &lo0_, &lo1_, &lob_, &hi0_, &hi1_, &hib_, &ex_})
    v->assign(nn, 0.0);
  for (auto* v : {&d0_, &d1_, &db_, &ey_}) v->assign(mm, 0.0);
  u_.assign(nn + mm, 0.0);
  du_.assign(nn + mm, 0.0);
}

void LviNetwork::Reset() {
  have_prev_ = false;
  std::fill(u_.begin(), u_.end(), 0.0);
  std::fill(du_.begin(), du_.end(), 0.0);
  x_.setZero();
  y_.setZero();
  xdot_.setZero();
}

bool LviNetwork::Validate(const QpProblem& qp) const {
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
    if (!(qp.W(i, i) > 0.0)) return false;
  }
  for (int k = 0; k < m_; ++k) {
    if (!std::isfinite(qp.d[k])) return false;
    for (int j = 0; j < n_; ++j)
      if (!std::isfinite(qp.J(k, j))) return false;
  }
  return true;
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

const PcInfo& LviNetwork::Step(const QpProblem& qp) {
  info_ = PcInfo();
  if (!Validate(qp)) {
    info_.status = PcStatus::kInvalidInput;
    info_.kkt_residual = info_.primal_residual = info_.dual_residual = kInf;
    return info_;
  }
  const int n = n_, m = m_;
  // This tick's QP into the "1" buffers; the previous one is in "0" (or this one, first Step).
  inverted_ = false;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) w1_[static_cast<size_t>(i) * n + j] = qp.W(i, j);
    b1_[i] = qp.b[i];
    double lo = qp.xi_lower[i], hi = qp.xi_upper[i];
    if (lo > hi) {
      lo = hi = 0.5 * (lo + hi);
      inverted_ = true;
    }
    lo1_[i] = lo;
    hi1_[i] = hi;
  }
  for (int k = 0; k < m; ++k) {
    for (int j = 0; j < n; ++j) j1_[static_cast<size_t>(k) * n + j] = qp.J(k, j);
    d1_[k] = qp.d[k];
  }
  const bool interp = settings_.interpolate && have_prev_;
  if (!interp) {
    w0_ = w1_;  // same sizes: copies, no allocation
    j0_ = j1_;
    b0_ = b1_;
    d0_ = d1_;
    lo0_ = lo1_;
    hi0_ = hi1_;
  }
  // |M| (max absolute row sum) over both ends, for the stability-driven substep count.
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
  const double dt = settings_.dt;
  const double needed = std::ceil(dt * settings_.gamma * (1.0 + mnorm) * mnorm);
  const int substeps = static_cast<int>(std::min<double>(
      settings_.max_substeps, std::max<double>(settings_.min_substeps, needed)));
  const double h = dt / substeps;
  double* u = u_.data();
  double* du = du_.data();
  for (int s = 0; s < substeps; ++s) {
    if (interp) Blend(static_cast<double>(s) / substeps);
    else if (s == 0) Blend(1.0);
    Field(u, du);
    for (int i = 0; i < n + m; ++i) u[i] += h * du[i];
  }
  // End of the tick: this tick's QP; xdot = the network's dx/dt there.
  Blend(1.0);
  Field(u, du);
  for (int i = 0; i < n; ++i) {
    x_[i] = u[i];
    xdot_[i] = du[i];
  }
  for (int k = 0; k < m; ++k) y_[k] = u[n + k];
  // Residual (29) of the end state, from ex_/ey_ left by Field (P(u - F) - u).
  double primal = 0.0, dual = 0.0;
  for (int i = 0; i < n; ++i) {
    dual = std::max(dual, std::abs(ex_[i]));
    primal = std::max(primal, std::max(lo1_[i] - u[i], u[i] - hi1_[i]));
  }
  for (int k = 0; k < m; ++k) primal = std::max(primal, std::abs(ey_[k]));
  info_.iterations = substeps;
  info_.matvecs = 2 * (substeps + 1);
  info_.primal_residual = primal;
  info_.dual_residual = dual;
  info_.kkt_residual = std::max(primal, dual);
  if (inverted_) info_.status = PcStatus::kInfeasible;
  else if (info_.kkt_residual <= settings_.tolerance) info_.status = PcStatus::kSolved;
  else if (info_.kkt_residual <= settings_.inaccurate_tolerance) info_.status = PcStatus::kInaccurate;
  else info_.status = PcStatus::kMaxIterations;
  // This QP becomes the start of the next tick's interpolation.
  w0_ = w1_;
  j0_ = j1_;
  b0_ = b1_;
  d0_ = d1_;
  lo0_ = lo1_;
  hi0_ = hi1_;
  have_prev_ = true;
  return info_;
}

}  // namespace lvi::qp

#include "controller/qp/inversion_free_check.h"  // last: no decomposition module above
