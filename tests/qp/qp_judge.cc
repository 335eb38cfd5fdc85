// Definitions of tests/qp/qp_judge.h (compiled once into lvi_qp_test_support).
#include "tests/qp/qp_judge.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

namespace lvi::qp::testing {

Verdict Judge(const QpProblem& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
              const Eigen::VectorXd& lambda, long double eps) {
  const int n = qp.n(), m = qp.m(), r = qp.r();
  Verdict v;
  if (!x.allFinite() || !y.allFinite() || !lambda.allFinite() || x.size() != n ||
      y.size() != m || lambda.size() != r)
    return v;
  auto lo_present = [](double a) { return static_cast<long double>(a) > -kJudgeAbsent; };
  auto hi_present = [](double a) { return static_cast<long double>(a) < kJudgeAbsent; };
  LVec jx = LVec::Zero(m), ax = LVec::Zero(r), nu = LVec::Zero(n);
  long double ps = 0, ds = 0;
  for (int i = 0; i < n; ++i) ps = std::max(ps, std::fabs(static_cast<long double>(x[i])));
  for (int k = 0; k < m; ++k) {
    for (int j = 0; j < n; ++j) jx[k] += static_cast<long double>(qp.J(k, j)) * x[j];
    ps = std::max({ps, std::fabs(jx[k]), std::fabs(static_cast<long double>(qp.d[k]))});
  }
  for (int k = 0; k < r; ++k) {
    for (int j = 0; j < n; ++j) ax[k] += static_cast<long double>(qp.A(k, j)) * x[j];
    ps = std::max(ps, std::fabs(ax[k]));
  }
  const long double ptol = eps * (1 + ps);
  long double primal = 0;
  for (int k = 0; k < m; ++k) primal = std::max(primal, std::fabs(jx[k] - qp.d[k]));
  for (int i = 0; i < n; ++i) {
    if (lo_present(qp.xi_lower[i])) primal = std::max(primal, qp.xi_lower[i] - static_cast<long double>(x[i]));
    if (hi_present(qp.xi_upper[i])) primal = std::max(primal, static_cast<long double>(x[i]) - qp.xi_upper[i]);
  }
  for (int k = 0; k < r; ++k) {
    if (lo_present(qp.a_lower[k])) primal = std::max(primal, qp.a_lower[k] - ax[k]);
    if (hi_present(qp.a_upper[k])) primal = std::max(primal, ax[k] - qp.a_upper[k]);
  }
  v.primal = primal;
  v.feasible = primal <= ptol;
  for (int i = 0; i < n; ++i) {
    long double wx = 0, jty = 0, aty = 0;
    for (int j = 0; j < n; ++j) wx += static_cast<long double>(qp.W(i, j)) * x[j];
    for (int k = 0; k < m; ++k) jty += static_cast<long double>(qp.J(k, i)) * y[k];
    for (int k = 0; k < r; ++k) aty += static_cast<long double>(qp.A(k, i)) * lambda[k];
    nu[i] = wx + qp.b[i] - jty - aty;
    ds = std::max({ds, std::fabs(wx), std::fabs(static_cast<long double>(qp.b[i])),
                   std::fabs(jty), std::fabs(aty)});
  }
  for (int k = 0; k < r; ++k) ds = std::max(ds, std::fabs(static_cast<long double>(lambda[k])));
  const long double dtol = eps * (1 + ds);
  auto sign_violation = [](long double mult, bool at_lo, bool at_hi) -> long double {
    if (at_lo && at_hi) return 0;
    if (at_lo) return std::max<long double>(0, -mult);
    if (at_hi) return std::max<long double>(0, mult);
    return std::fabs(mult);
  };
  long double dual = 0;
  for (int i = 0; i < n; ++i) {
    const bool at_lo = lo_present(qp.xi_lower[i]) && x[i] - static_cast<long double>(qp.xi_lower[i]) <= ptol;
    const bool at_hi = hi_present(qp.xi_upper[i]) && static_cast<long double>(qp.xi_upper[i]) - x[i] <= ptol;
    dual = std::max(dual, sign_violation(nu[i], at_lo, at_hi));
  }
  for (int k = 0; k < r; ++k) {
    const bool at_lo = lo_present(qp.a_lower[k]) && ax[k] - qp.a_lower[k] <= ptol;
    const bool at_hi = hi_present(qp.a_upper[k]) && qp.a_upper[k] - ax[k] <= ptol;
    dual = std::max(dual, sign_violation(lambda[k], at_lo, at_hi));
  }
  v.dual = dual;
  v.optimal = v.feasible && dual <= dtol;
  return v;
}

double QpObjective(const QpProblem& qp, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(qp.W * x) + qp.b.dot(x);
}

Enumerated EnumerateMinimum(const QpProblem& qp, double feas_tol) {
  const int n = qp.n(), m = qp.m(), r = qp.r(), c = n + r;
  Enumerated best;
  long total = 1;
  for (int i = 0; i < c; ++i) total *= 3;
  for (long code = 0; code < total; ++code) {
    long t = code;
    Eigen::MatrixXd C(m + c, n);
    Eigen::VectorXd e(m + c);
    C.topRows(m) = qp.J;
    e.head(m) = qp.d;
    int rows = m;
    bool skip = false;
    for (int i = 0; i < c && !skip; ++i) {
      const int side = static_cast<int>(t % 3) - 1;
      t /= 3;
      if (side == 0) continue;
      const double bound = i < n ? (side < 0 ? qp.xi_lower[i] : qp.xi_upper[i])
                                 : (side < 0 ? qp.a_lower[i - n] : qp.a_upper[i - n]);
      if (!(std::abs(bound) < 1e20)) {
        skip = true;
        continue;
      }
      C.row(rows) = i < n ? Eigen::RowVectorXd::Unit(n, i) : Eigen::RowVectorXd(qp.A.row(i - n));
      e[rows++] = bound;
    }
    if (skip) continue;
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + rows, n + rows);
    K.topLeftCorner(n, n) = qp.W;
    K.topRightCorner(n, rows) = C.topRows(rows).transpose();
    K.bottomLeftCorner(rows, n) = C.topRows(rows);
    Eigen::VectorXd rhs(n + rows);
    rhs.head(n) = -qp.b;
    rhs.tail(rows) = e.head(rows);
    const Eigen::VectorXd sol = K.completeOrthogonalDecomposition().solve(rhs);
    if (!sol.allFinite()) continue;
    if ((K * sol - rhs).cwiseAbs().maxCoeff() > 1e-8 * (1.0 + rhs.cwiseAbs().maxCoeff())) continue;
    const Eigen::VectorXd x = sol.head(n);
    double viol = m > 0 ? (qp.J * x - qp.d).cwiseAbs().maxCoeff() : 0.0;
    for (int i = 0; i < n; ++i) {
      if (std::abs(qp.xi_lower[i]) < 1e20) viol = std::max(viol, qp.xi_lower[i] - x[i]);
      if (std::abs(qp.xi_upper[i]) < 1e20) viol = std::max(viol, x[i] - qp.xi_upper[i]);
    }
    for (int k = 0; k < r; ++k) {
      const double a = qp.A.row(k).dot(x);
      if (std::abs(qp.a_lower[k]) < 1e20) viol = std::max(viol, qp.a_lower[k] - a);
      if (std::abs(qp.a_upper[k]) < 1e20) viol = std::max(viol, a - qp.a_upper[k]);
    }
    if (viol > feas_tol * (1.0 + x.cwiseAbs().maxCoeff())) continue;
    const double f = QpObjective(qp, x);
    if (f < best.objective) {
      best.any_feasible = true;
      best.objective = f;
      best.x = x;
    }
  }
  return best;
}

}  // namespace lvi::qp::testing
