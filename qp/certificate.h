#pragma once
// The one optimality certificate every solver's answer passes before it is called kSolved
// (ActiveSetSolver, ProjectionSolver, NetworkSolver), and the input gate in front of them.
// docs/SOLVER.md, "The certificate".
//
// For  min 1/2 x'Wx + b'x  s.t.  J x = d,  lo <= x <= hi,  a- <= A x <= a+  and a candidate
// (x, y, lambda), with nu = W x + b - J'y - A'lambda (the box multipliers):
//   primal  max(|J x - d|_inf, box violation, row violation)        <= ptol
//   bounds  nu_i >= -dtol where x_i is at its lower bound (within ptol), nu_i <= dtol at its
//           upper bound, |nu_i| <= dtol where it is at neither (stationarity)
//   rows    lambda_k >= -dtol at an active lower side, <= dtol at an active upper side,
//           |lambda_k| <= dtol on a row at neither side
//   ptol = eps_abs + eps_rel max(|J x|, |d|, |A x|, |x|) + rounding floor
//   dtol = eps_abs + eps_rel max(|W x|, |b|, |J'y|, |A'lambda|) + rounding floor
// (rounding floor: 4 (n + m + r + 1) eps times the largest sum of |terms| of one residual;
// a floor above 1e-6 (1 + scale), where round-off cannot resolve the residual, fails).
// A bound or row limit at or beyond +-kAbsent (1e20), or infinite, is absent: it is never
// active and never violated, and it does not enter any scale.
// Heap-free; O(n (n + m + r)).

#include <Eigen/Core>

#include "qp/qp_problem.h"

namespace lvi::qp {

constexpr double kAbsent = 1e20;
// A lower limit is present when > -kAbsent, an upper limit when < kAbsent.
inline bool LowerPresent(double v) { return v > -kAbsent; }
inline bool UpperPresent(double v) { return v < kAbsent; }

struct Certificate {
  bool ok = false;
  double primal = 0.0, dual = 0.0;        // the largest violations above (absolute)
  double primal_tol = 0.0, dual_tol = 0.0;
  double primal_scale = 0.0, dual_scale = 0.0;
  double relative = 0.0;  // max(primal / (1 + primal_scale), dual / (1 + dual_scale))
  int active_bounds = 0, active_rows = 0;
  // max_k max(a-_k - A_k x, A_k x - a+_k, 0) over the present sides (0 for r = 0), from the
  // A x computed above: row_lift.h's RowViolation bit for bit when absent limits are infinite
  // (as InputGate makes them).
  double row_violation = 0.0;
};

// lambda has qp.r() entries (empty for r = 0). Assumes the sizes match (InputGate).
Certificate Certify(const QpProblem& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                    const Eigen::VectorXd& lambda, double eps_abs, double eps_rel);

// The input check in front of every solver: sizes (n, m, r); W, b, J, d, A finite; no NaN
// limit; a lower limit not at or above +kAbsent, an upper not at or below -kAbsent; no lower
// limit above its upper one (box and rows; unless inverted_ok, for the controller's solvers,
// which fix such a variable at the midpoint and report kInfeasible); W's diagonal >= 0 (W positive semidefinite is
// assumed, not checked here). Limits at or beyond +-kAbsent become +-inf in a copy (sized
// once) so that the solvers behind see only infinite absent limits; Admit returns the QP to
// solve (the caller's, untouched, when nothing needed changing) or nullptr for bad input.
class InputGate {
 public:
  InputGate(int n, int m, int r, bool inverted_ok = false);
  const QpProblem* Admit(const QpProblem& qp);

 private:
  int n_, m_, r_;
  bool inverted_ok_;
  QpProblem copy_;
};

}  // namespace lvi::qp
