#include "qp/certificate.h"
#include "qp/certificate_terms.h"

#include "qp/all_finite.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace lvi::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Certify keeps A x and nu of QPs up to this size on the stack (one computation each).
constexpr int kKept = 64;

// How far v lies outside [lo, hi] (absent limits never violated).
double Outside(double v, double lo, double hi) {
  double e = 0.0;
  if (LowerPresent(lo)) e = std::max(e, lo - v);
  if (UpperPresent(hi)) e = std::max(e, v - hi);
  return e;
}

// The multiplier-sign violation of `mult` for a value at lower (within tol) / upper / neither.
double SignViolation(double mult, bool at_lower, bool at_upper) {
  if (at_lower && at_upper) return 0.0;  // fixed: any sign
  if (at_lower) return std::max(0.0, -mult);
  if (at_upper) return std::max(0.0, mult);
  return std::abs(mult);
}

// The tolerances and the sign pass from a certificate's terms (Certify's second half, shared
// with CertifyFromTerms). nu_of(i) / ax_of(k): the stationarity residual / row value.
template <typename NuOf, typename AxOf>
Certificate Finish(const QpProblem& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& lambda,
                   double lmax, const CertificateTerms& t, double eps_abs, double eps_rel,
                   NuOf nu_of, AxOf ax_of) {
  const int n = qp.n(), r = qp.r();
  const double er = 4.0 * (n + qp.m() + r + 1) * std::numeric_limits<double>::epsilon();
  const double pscale = t.pscale, pfloor = t.pfloor, primal = t.primal, dfloor = t.dfloor;
  Certificate c;
  double nu_viol = 0.0;
  const double ptol = eps_abs + eps_rel * pscale + er * pfloor;
  const double dtol = eps_abs + eps_rel * std::max(t.dscale, lmax) + er * dfloor;
  for (int i = 0; i < n; ++i) {
    const double nu = nu_of(i);
    const double lo = qp.xi_lower[i], hi = qp.xi_upper[i];
    const bool at_lo = LowerPresent(lo) && x[i] - lo <= ptol;
    const bool at_hi = UpperPresent(hi) && hi - x[i] <= ptol;
    c.active_bounds += at_lo || at_hi;
    nu_viol = std::max(nu_viol, SignViolation(nu, at_lo, at_hi));
  }
  for (int k = 0; k < r; ++k) {
    const double ax = ax_of(k);
    const double lo = qp.a_lower[k], hi = qp.a_upper[k];
    const bool at_lo = LowerPresent(lo) && ax - lo <= ptol;
    const bool at_hi = UpperPresent(hi) && hi - ax <= ptol;
    c.row_violation = std::max(c.row_violation, Outside(ax, lo, hi));
    c.active_rows += lambda[k] != 0.0;
    nu_viol = std::max(nu_viol, SignViolation(lambda[k], at_lo, at_hi));
  }
  c.primal = primal;
  c.dual = nu_viol;
  c.primal_tol = ptol;
  c.dual_tol = dtol;
  c.primal_scale = pscale;
  c.dual_scale = std::max(t.dscale, lmax);
  c.relative = std::max(primal / (1.0 + c.primal_scale), nu_viol / (1.0 + c.dual_scale));
  // A residual that round-off cannot resolve to kResolvable relative to its scale (e.g. |x|
  // ~1e16 from a singular solve: every residual is then "within rounding") is not evidence:
  // not certified.
  constexpr double kResolvable = 1e-6;
  const bool resolvable = er * pfloor <= kResolvable * (1.0 + pscale) &&
                          er * dfloor <= kResolvable * (1.0 + c.dual_scale);
  c.ok = std::isfinite(c.relative) && resolvable && primal <= ptol && nu_viol <= dtol;
  return c;
}

}  // namespace

Certificate Certify(const QpProblem& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                    const Eigen::VectorXd& lambda, double eps_abs, double eps_rel) {
  const int n = qp.n(), m = qp.m(), r = qp.r();
  double pscale = 0.0, pfloor = 0.0, dscale = 0.0, dfloor = 0.0, primal = 0.0;
  for (int i = 0; i < n; ++i) {
    pscale = std::max(pscale, std::abs(x[i]));
    primal = std::max(primal, Outside(x[i], qp.xi_lower[i], qp.xi_upper[i]));
  }
  for (int k = 0; k < m; ++k) {
    double jx = 0.0, sum_abs = std::abs(qp.d[k]);
    for (int j = 0; j < n; ++j) {
      const double t = qp.J(k, j) * x[j];
      jx += t;
      sum_abs += std::abs(t);
    }
    pscale = std::max(pscale, std::max(std::abs(jx), std::abs(qp.d[k])));
    pfloor = std::max(pfloor, sum_abs);
    primal = std::max(primal, std::abs(jx - qp.d[k]));
  }
  // A x (rows) and nu (stationarity) are each computed once, kept in these buffers for the
  // sign pass below (sizes up to kKept; a larger QP recomputes them there, the same
  // expression in the same order, so the same bits).
  double ax_kept[kKept], nu_kept[kKept];
  const bool keep_ax = r <= kKept, keep_nu = n <= kKept;
  auto row_value = [&](int k, double* sum_abs) {
    double ax = 0.0;
    *sum_abs = 0.0;
    for (int j = 0; j < n; ++j) {
      const double t = qp.A(k, j) * x[j];
      ax += t;
      *sum_abs += std::abs(t);
    }
    return ax;
  };
  for (int k = 0; k < r; ++k) {
    double sa = 0.0;
    const double ax = row_value(k, &sa);
    if (keep_ax) ax_kept[k] = ax;
    pscale = std::max(pscale, std::abs(ax));
    pfloor = std::max(pfloor, sa);
    primal = std::max(primal, Outside(ax, qp.a_lower[k], qp.a_upper[k]));
  }
  // Stationarity: nu = W x + b - J'y - A'lambda and its scale terms, in one pass (the
  // tolerance must be known before the sign tests).
  double lmax = 0.0;
  for (int k = 0; k < r; ++k) lmax = std::max(lmax, std::abs(lambda[k]));
  // nu accumulated term by term from b (its own sum, not wx + b - jty - aty: the same bits as
  // the certificate has always computed).
  auto stationarity = [&](int i, double* wx, double* jty, double* aty, double* sum_abs) {
    double nu = qp.b[i];
    *wx = *jty = *aty = 0.0;
    *sum_abs = std::abs(qp.b[i]);
    for (int j = 0; j < n; ++j) {
      const double t = qp.W(i, j) * x[j];
      *wx += t;
      nu += t;
      *sum_abs += std::abs(t);
    }
    for (int k = 0; k < m; ++k) {
      const double t = qp.J(k, i) * y[k];
      *jty += t;
      nu -= t;
      *sum_abs += std::abs(t);
    }
    for (int k = 0; k < r; ++k) {
      const double t = qp.A(k, i) * lambda[k];
      *aty += t;
      nu -= t;
      *sum_abs += std::abs(t);
    }
    return nu;
  };
  for (int i = 0; i < n; ++i) {
    double wx = 0.0, jty = 0.0, aty = 0.0, sum_abs = 0.0;
    const double nu = stationarity(i, &wx, &jty, &aty, &sum_abs);
    if (keep_nu) nu_kept[i] = nu;
    dscale = std::max({dscale, std::abs(wx), std::abs(qp.b[i]), std::abs(jty), std::abs(aty)});
    dfloor = std::max(dfloor, sum_abs);
  }
  CertificateTerms t;
  t.pscale = pscale;
  t.pfloor = pfloor;
  t.primal = primal;
  t.dscale = dscale;
  t.dfloor = dfloor;
  auto nu_of = [&](int i) {
    if (keep_nu) return nu_kept[i];
    double wx = 0.0, jty = 0.0, aty = 0.0, sum_abs = 0.0;
    return stationarity(i, &wx, &jty, &aty, &sum_abs);
  };
  auto ax_of = [&](int k) {
    double sa = 0.0;
    return keep_ax ? ax_kept[k] : row_value(k, &sa);
  };
  return Finish(qp, x, lambda, lmax, t, eps_abs, eps_rel, nu_of, ax_of);
}

Certificate CertifyFromTerms(const QpProblem& qp, const Eigen::VectorXd& x,
                             const CertificateTerms& terms, double eps_abs, double eps_rel) {
  return Finish(qp, x, Eigen::VectorXd(), 0.0, terms, eps_abs, eps_rel,
                [&terms](int i) { return terms.nu[i]; }, [](int) { return 0.0; });
}

InputGate::InputGate(int n, int m, int r, bool inverted_ok)
    : n_(n), m_(m), r_(r), inverted_ok_(inverted_ok), copy_(n, m, r) {}

const QpProblem* InputGate::Admit(const QpProblem& qp) {
  const int n = n_, m = m_, r = r_;
  if (qp.W.rows() != n || qp.W.cols() != n || qp.b.size() != n || qp.J.rows() != m ||
      qp.J.cols() != n || qp.d.size() != m || qp.xi_lower.size() != n ||
      qp.xi_upper.size() != n || qp.A.rows() != r || qp.a_lower.size() != r ||
      qp.a_upper.size() != r || (r > 0 && qp.A.cols() != n))
    return nullptr;
  bool change = false;
  auto limits_ok = [&change, this](double lo, double hi) {
    if (std::isnan(lo) || std::isnan(hi) || !(lo < kAbsent) || !(hi > -kAbsent)) return false;
    const bool lp = LowerPresent(lo), up = UpperPresent(hi);
    if (lp && up && lo > hi && !inverted_ok_) return false;
    change |= (!lp && lo != -kInf) || (!up && hi != kInf);
    return true;
  };
  // Finite data: one branch-free pass over each array.
  if (!(AllFinite(qp.W.data(), qp.W.size()) && AllFinite(qp.b.data(), n) &&
        AllFinite(qp.J.data(), qp.J.size()) && AllFinite(qp.d.data(), m) &&
        AllFinite(qp.A.data(), qp.A.size())))
    return nullptr;
  for (int i = 0; i < n; ++i) {
    if (!limits_ok(qp.xi_lower[i], qp.xi_upper[i])) return nullptr;
    if (!(qp.W(i, i) >= 0.0)) return nullptr;
  }
  for (int k = 0; k < r; ++k)
    if (!limits_ok(qp.a_lower[k], qp.a_upper[k])) return nullptr;
  if (!change) return &qp;
  copy_.W = qp.W;  // same sizes: no allocation
  copy_.b = qp.b;
  copy_.J = qp.J;
  copy_.d = qp.d;
  copy_.A = qp.A;
  for (int i = 0; i < n; ++i) {
    copy_.xi_lower[i] = LowerPresent(qp.xi_lower[i]) ? qp.xi_lower[i] : -kInf;
    copy_.xi_upper[i] = UpperPresent(qp.xi_upper[i]) ? qp.xi_upper[i] : kInf;
  }
  for (int k = 0; k < r; ++k) {
    copy_.a_lower[k] = LowerPresent(qp.a_lower[k]) ? qp.a_lower[k] : -kInf;
    copy_.a_upper[k] = UpperPresent(qp.a_upper[k]) ? qp.a_upper[k] : kInf;
  }
  return &copy_;
}

}  // namespace lvi::qp
