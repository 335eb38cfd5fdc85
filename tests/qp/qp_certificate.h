#pragma once
// Independent optimality certificates for the qp tests, written from the definitions (no
// solver code): the relative KKT residual of (x, y), the optimality of a box-constrained
// least-squares point, and a long projected-gradient reference for the latter.
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "qp/qp_problem.h"

namespace lvi::qp::testing {

struct KktCertificate {
  double primal = 0.0;  // max(|J x - d|_inf, box violation)
  double dual = 0.0;    // |x - P_box(x - nu)|_inf, nu = W x + b - J'y
  double primal_scale = 0.0, dual_scale = 0.0;
  double relative = 0.0;  // max(primal / (1 + primal_scale), dual / (1 + dual_scale))
  // Rounding floor: the largest sum of |terms| in a row of J x - d or of W x + b - J'y, times
  // 4 (n + m + 1) machine epsilon (no residual can be computed more accurately than that).
  double primal_floor = 0.0, dual_floor = 0.0;
  // The acceptance test of docs/SOLVER.md with eps_abs = eps_rel = eps, times `slack`.
  bool Passes(double eps, double slack = 1.0) const {
    return primal <= slack * (eps * (1.0 + primal_scale) + primal_floor) &&
           dual <= slack * (eps * (1.0 + dual_scale) + dual_floor);
  }
};

// The acceptance test of docs/SOLVER.md with eps_abs = eps_rel = eps is relative <= eps.
inline KktCertificate CertifyKkt(const QpProblem& qp, const Eigen::VectorXd& x,
                                 const Eigen::VectorXd& y) {
  KktCertificate c;
  const Eigen::VectorXd wx = qp.W * x, jty = qp.J.transpose() * y, jx = qp.J * x;
  const Eigen::VectorXd nu = wx + qp.b - jty;
  for (int i = 0; i < qp.n(); ++i) {
    c.primal = std::max({c.primal, qp.xi_lower[i] - x[i], x[i] - qp.xi_upper[i]});
    c.dual = std::max(c.dual, std::abs(x[i] - std::clamp(x[i] - nu[i], qp.xi_lower[i],
                                                         qp.xi_upper[i])));
  }
  for (int k = 0; k < qp.m(); ++k) c.primal = std::max(c.primal, std::abs(jx[k] - qp.d[k]));
  const auto amax = [](const Eigen::VectorXd& v) {
    return v.size() > 0 ? v.cwiseAbs().maxCoeff() : 0.0;
  };
  c.primal_scale = std::max(amax(jx), amax(qp.d));
  c.dual_scale = std::max({amax(wx), amax(qp.b), amax(jty)});
  c.relative = std::max(c.primal / (1.0 + c.primal_scale), c.dual / (1.0 + c.dual_scale));
  const double er = 4.0 * (qp.n() + qp.m() + 1) * std::numeric_limits<double>::epsilon();
  const Eigen::MatrixXd wabs = qp.W.cwiseAbs(), jabs = qp.J.cwiseAbs();
  const Eigen::VectorXd xabs = x.cwiseAbs(), yabs = y.cwiseAbs();
  if (qp.m() > 0) c.primal_floor = er * (jabs * xabs + qp.d.cwiseAbs()).maxCoeff();
  c.dual_floor = er * (wabs * xabs + jabs.transpose() * yabs + qp.b.cwiseAbs()).maxCoeff();
  return c;
}

// Optimality of x for min 1/2 |J x - d|^2 over the box (convex: these conditions are
// sufficient): g = J'(J x - d) must be >= 0 at a lower bound, <= 0 at an upper bound and 0
// elsewhere. Returns the largest violation relative to |J|_F |J x - d|_2 (0 = optimal).
inline double CertifyBoxLeastSquares(const QpProblem& qp, const Eigen::VectorXd& x) {
  const Eigen::VectorXd e = qp.J * x - qp.d;
  const Eigen::VectorXd g = qp.J.transpose() * e;
  double worst = 0.0;
  for (int i = 0; i < qp.n(); ++i) {
    const double lo = qp.xi_lower[i], hi = qp.xi_upper[i];
    // "At a bound" within the primal tolerance (1e-9): phase 2 may leave a bound it is not
    // asked to hold by that much along a direction that keeps J x (and so |J x - d|).
    const double tol = 1e-9 * (1.0 + std::abs(x[i]));
    double v;
    if (x[i] <= lo + tol && x[i] >= hi - tol) v = 0.0;  // fixed
    else if (x[i] <= lo + tol) v = std::max(0.0, -g[i]);
    else if (x[i] >= hi - tol) v = std::max(0.0, g[i]);
    else v = std::abs(g[i]);
    worst = std::max(worst, v);
  }
  return worst / (qp.J.norm() * e.norm() + 1e-300);
}

// min over the box of 1/2 |J x - d|^2 by accelerated projected gradient (FISTA with
// restarts), `iters` steps from the box centre: an upper bound on the optimum.
inline double ProjectedGradientLeastSquares(const QpProblem& qp, int iters) {
  const int n = qp.n();
  const Eigen::MatrixXd h = qp.J.transpose() * qp.J;
  const double lip = std::max(1e-300, Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(h)
                                          .eigenvalues().maxCoeff());
  auto proj = [&](Eigen::VectorXd v) {
    for (int i = 0; i < n; ++i) v[i] = std::clamp(v[i], qp.xi_lower[i], qp.xi_upper[i]);
    return v;
  };
  auto f = [&](const Eigen::VectorXd& v) { return 0.5 * (qp.J * v - qp.d).squaredNorm(); };
  Eigen::VectorXd x = proj(0.5 * (qp.xi_lower + qp.xi_upper)), z = x, xp = x;
  double t = 1.0, best = f(x);
  for (int k = 0; k < iters; ++k) {
    xp = x;
    x = proj(z - (h * z - qp.J.transpose() * qp.d) / lip);
    const double fx = f(x);
    if (fx > best) {  // restart
      t = 1.0;
      z = x;
    } else {
      const double tn = 0.5 * (1.0 + std::sqrt(1.0 + 4.0 * t * t));
      z = x + ((t - 1.0) / tn) * (x - xp);
      t = tn;
    }
    best = std::min(best, fx);
  }
  return best;
}

}  // namespace lvi::qp::testing
