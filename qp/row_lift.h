#pragma once
// General inequality rows a- <= A x <= a+ (QpProblem::A, r rows) for the LVI solvers, by a
// lift to the paper's QP form (eqs. 23-25) in z = [x; s] (n + r variables):
//
//   min 1/2 x'Wx + b'x + 1/2 (s - A x)' P (s - A x)
//   s.t. [J 0; A -I] z = [d; 0],   [xi-; a-] <= z <= [xi+; a+]
//
// P = diag(rho) > 0 with rho_k = 1 / sum_j A_kj^2 / W_jj (rho_k = 1 for a zero row), so that
// A_k x and s_k have the same scale as x in the Jacobi metric. On the feasible set s = A x and
// the added term is zero: the lifted QP has the same minimiser x and the same multipliers;
// its Hessian [[W + A'PA, -A'P], [-PA, P]] is positive definite whenever W is (the quadratic
// form is x'Wx + |s - A x|_P^2), with a positive diagonal, so every solver takes it as it is.
// Its LVI (26)-(28) is u = [x; s; y; lambda] with Omega = [xi-, xi+] x [a-, a+] x R^(m+r);
// eliminating s gives the direct LVI on u = [x; y; lambda] with the row duals' sign bounds
// (docs/SOLVER.md, "Inequality rows"): lambda_k >= 0 when the lower side is active, <= 0 when
// the upper side is, 0 when the row is inactive.
//
// Sized once; Build / BuildDerivative fill preallocated storage (no heap allocation). Only
// <Eigen/Core> (used by the inversion-free PcSolver too).

#include <Eigen/Core>

#include "qp/qp_problem.h"

namespace lvi::qp {

class RowLift {
 public:
  RowLift(int n, int m, int r);
  // The lifted QP of qp (which must pass QpInputOk(qp, n, m, r)).
  void Build(const QpProblem& qp);
  // The lifted derivative (rho held fixed at Build's value): dW~ = [[dW + A'P dA + dA'P A,
  // -dA'P], [-P dA, 0]], db~ = [db; 0], dJ~ = [[dJ, 0], [dA, 0]], dd~ = [dd; 0],
  // dxi~ = [dxi; da]. dqp's row fields may be empty (rows fixed in time: zero).
  void BuildDerivative(const QpProblem& qp, const QpData& dqp);
  const QpProblem& lifted() const { return lifted_; }
  const QpData& lifted_derivative() const { return dlifted_; }
  const Eigen::VectorXd& rho() const { return rho_; }
  int r() const { return r_; }

 private:
  int n_, m_, r_;
  QpProblem lifted_;
  QpData dlifted_;
  Eigen::VectorXd rho_;
};

// True when dqp's sizes fit a QP of (n, m, r) (row fields empty or r x n / r) and its entries
// are finite. Heap-free.
bool DerivativeOk(const QpData& dqp, int n, int m, int r);

// The rows' violation at x: max over k of max(a-_k - A_k x, A_k x - a+_k, 0). Heap-free.
double RowViolation(const QpProblem& qp, const Eigen::VectorXd& x);

// Rows whose multiplier is not zero (active rows at a solution).
int ActiveRows(const Eigen::VectorXd& lambda);

}  // namespace lvi::qp
