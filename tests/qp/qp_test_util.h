#pragma once
// Helpers for the qp tests: random QPs built from a known KKT point, and an independent
// LVI residual (eq. 29) written directly from the definition with Eigen.
#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Core>

#include "qp/qp_problem.h"

namespace lvi::qp::testing {

// ||u - P_Omega(u - (M u + q))||_inf, u = [x; y], Omega = box x R^m (eqs. 26-29).
double LviResidual(const QpProblem& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& y);

struct KnownQp {
  QpProblem qp;
  Eigen::VectorXd x, y;  // the exact solution (unique, W positive definite)
};

// Random QP with cond(W) = `cond`, an active set of n_lower + n_upper bounds of which
// n_degenerate have a zero multiplier (degenerate), and a known solution.
KnownQp MakeKnownQp(std::mt19937& rng, int n, int m, double cond, int n_lower, int n_upper,
                    int n_degenerate);

}  // namespace lvi::qp::testing
