#include "qp/row_lift.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace lvi::qp {

RowLift::RowLift(int n, int m, int r) : n_(n), m_(m), r_(r) {
  if (n < 1 || m < 0 || r < 0)
    throw std::invalid_argument("RowLift: expected n >= 1, m >= 0, r >= 0, got n = " +
                                std::to_string(n) + ", m = " + std::to_string(m) +
                                ", r = " + std::to_string(r));
  lifted_.Resize(n + r, m + r);
  dlifted_.ResizeDerivative(n + r, m + r);
  rho_.setOnes(r);
}

void RowLift::Build(const QpProblem& qp) {
  const int n = n_, m = m_, r = r_;
  for (int k = 0; k < r; ++k) {
    double s = 0.0;
    for (int j = 0; j < n; ++j) s += qp.A(k, j) * qp.A(k, j) / qp.W(j, j);
    rho_[k] = s > 0.0 ? 1.0 / s : 1.0;
  }
  QpProblem& l = lifted_;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      double v = qp.W(i, j);
      for (int k = 0; k < r; ++k) v += rho_[k] * qp.A(k, i) * qp.A(k, j);
      l.W(i, j) = v;
    }
  for (int k = 0; k < r; ++k) {
    for (int i = 0; i < n; ++i) {
      l.W(i, n + k) = -rho_[k] * qp.A(k, i);
      l.W(n + k, i) = -rho_[k] * qp.A(k, i);
    }
    for (int c = 0; c < r; ++c) l.W(n + k, n + c) = c == k ? rho_[k] : 0.0;
  }
  for (int i = 0; i < n; ++i) {
    l.b[i] = qp.b[i];
    l.xi_lower[i] = qp.xi_lower[i];
    l.xi_upper[i] = qp.xi_upper[i];
  }
  for (int k = 0; k < r; ++k) {
    l.b[n + k] = 0.0;
    l.xi_lower[n + k] = qp.a_lower[k];
    l.xi_upper[n + k] = qp.a_upper[k];
  }
  for (int e = 0; e < m; ++e) {
    for (int j = 0; j < n; ++j) l.J(e, j) = qp.J(e, j);
    for (int k = 0; k < r; ++k) l.J(e, n + k) = 0.0;
    l.d[e] = qp.d[e];
  }
  for (int k = 0; k < r; ++k) {
    for (int j = 0; j < n; ++j) l.J(m + k, j) = qp.A(k, j);
    for (int c = 0; c < r; ++c) l.J(m + k, n + c) = c == k ? -1.0 : 0.0;
    l.d[m + k] = 0.0;
  }
}

void RowLift::BuildDerivative(const QpProblem& qp, const QpData& dqp) {
  const int n = n_, m = m_, r = r_;
  const bool moving = dqp.A.rows() == r && r > 0;
  const bool dbounds = dqp.a_lower.size() == r && dqp.a_upper.size() == r;
  QpData& l = dlifted_;
  auto da = [&](int k, int j) { return moving ? dqp.A(k, j) : 0.0; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      double v = dqp.W(i, j);
      for (int k = 0; k < r; ++k) v += rho_[k] * (qp.A(k, i) * da(k, j) + da(k, i) * qp.A(k, j));
      l.W(i, j) = v;
    }
  for (int k = 0; k < r; ++k) {
    for (int i = 0; i < n; ++i) {
      l.W(i, n + k) = -rho_[k] * da(k, i);
      l.W(n + k, i) = -rho_[k] * da(k, i);
    }
    for (int c = 0; c < r; ++c) l.W(n + k, n + c) = 0.0;
  }
  for (int i = 0; i < n; ++i) {
    l.b[i] = dqp.b[i];
    l.xi_lower[i] = dqp.xi_lower[i];
    l.xi_upper[i] = dqp.xi_upper[i];
  }
  for (int k = 0; k < r; ++k) {
    l.b[n + k] = 0.0;
    l.xi_lower[n + k] = dbounds ? dqp.a_lower[k] : 0.0;
    l.xi_upper[n + k] = dbounds ? dqp.a_upper[k] : 0.0;
  }
  for (int e = 0; e < m; ++e) {
    for (int j = 0; j < n; ++j) l.J(e, j) = dqp.J(e, j);
    for (int k = 0; k < r; ++k) l.J(e, n + k) = 0.0;
    l.d[e] = dqp.d[e];
  }
  for (int k = 0; k < r; ++k) {
    for (int j = 0; j < n; ++j) l.J(m + k, j) = da(k, j);
    for (int c = 0; c < r; ++c) l.J(m + k, n + c) = 0.0;
    l.d[m + k] = 0.0;
  }
}

bool DerivativeOk(const QpData& dqp, int n, int m, int r) {
  if (dqp.W.rows() != n || dqp.W.cols() != n || dqp.b.size() != n || dqp.J.rows() != m ||
      dqp.J.cols() != n || dqp.d.size() != m || dqp.xi_lower.size() != n ||
      dqp.xi_upper.size() != n || !dqp.W.allFinite() || !dqp.b.allFinite() ||
      !dqp.J.allFinite() || !dqp.d.allFinite())
    return false;
  if (dqp.A.rows() != 0 && (dqp.A.rows() != r || dqp.A.cols() != n || !dqp.A.allFinite()))
    return false;
  if (dqp.a_lower.size() != dqp.a_upper.size()) return false;
  if (dqp.a_lower.size() != 0 && dqp.a_lower.size() != r) return false;
  return true;
}

double RowViolation(const QpProblem& qp, const Eigen::VectorXd& x) {
  double v = 0.0;
  for (int k = 0; k < qp.r(); ++k) {
    double ax = 0.0;
    for (int j = 0; j < qp.n(); ++j) ax += qp.A(k, j) * x[j];
    v = std::max(v, std::max(qp.a_lower[k] - ax, ax - qp.a_upper[k]));
  }
  return v;
}

int ActiveRows(const Eigen::VectorXd& lambda) {
  int c = 0;
  for (int k = 0; k < lambda.size(); ++k) c += lambda[k] != 0.0;
  return c;
}

}  // namespace lvi::qp
