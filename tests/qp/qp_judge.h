#pragma once
// An independent judge of a QP solver's answer, for the property test and the hard-class
// benchmark: written from the definitions, in long double, sharing no code with the library's
// certificate (qp/certificate.h) or its solvers.
//
//   Judge(qp, x, y, lambda, eps): the KKT conditions of the convex QP at (x, y, lambda), limits
//   at or beyond +-1e20 absent (the library's contract, restated here):
//     feasibility    |J x - d|, box and row violations <= eps (1 + max(|x|, |J x|, |d|, |A x|))
//     stationarity   nu = W x + b - J'y - A'lambda;  nu_i >= 0 allowed only at an active lower
//                    bound, <= 0 only at an active upper bound, 0 elsewhere; likewise the sign
//                    of lambda_k at a row's active side; tolerance eps (1 + |W x| + |b| +
//                    |J'y| + |A'lambda|), active = within the feasibility tolerance
//   A convex QP's KKT point is a minimiser, so passing the judge means "a right answer".
//   EnumerateMinimum(qp): for small n + r, the least objective over the feasible
//   equality-constrained stationary points of all 3^(n + r) active sets (for a strictly convex
//   QP exactly the minimiser; with semidefinite W an upper bound on the minimum).
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "qp/qp_problem.h"

namespace lvi::qp::testing {

using LVec = Eigen::Matrix<long double, Eigen::Dynamic, 1>;
constexpr long double kJudgeAbsent = 1e20L;

struct Verdict {
  bool feasible = false;  // the primal part
  bool optimal = false;   // primal and dual parts (a KKT point)
  long double primal = 0, dual = 0;
};

Verdict Judge(const QpProblem& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
              const Eigen::VectorXd& lambda, long double eps);

struct Enumerated {
  bool any_feasible = false;
  double objective = std::numeric_limits<double>::infinity();
  Eigen::VectorXd x;
};

double QpObjective(const QpProblem& qp, const Eigen::VectorXd& x);

// Small n + r only (3^(n + r) KKT solves by complete orthogonal decomposition).
Enumerated EnumerateMinimum(const QpProblem& qp, double feas_tol = 1e-9);

}  // namespace lvi::qp::testing
