#pragma once
// The QP solvers of this library, one class per method, chosen at construction
// (docs/SOLVER.md, "The three solvers"):
//
//   ActiveSetSolver   (active_set_solver.h, method "active_set", the default): primal-dual
//                     active set with exact KKT solves, a proximal outer loop for semidefinite W.
//   ProjectionSolver  (projection_solver.h, "projection"): the paper's discrete-time primal-dual
//                     iteration, inversion-free (pc_solver.cc).
//   NetworkSolver     (network_solver.h, "network"): the paper's network (30) integrated over
//                     each tick (lvi_network.cc).
//
// All three solve  min 1/2 x'Wx + b'x  s.t.  J x = d,  xi- <= x <= xi+,  a- <= A x <= a+
// (qp_problem.h; W symmetric positive semidefinite) and share this interface: Solve fills one
// Result (x, y, lambda, xdot) and one Info (status.h). Every answer is checked by the one
// certificate (certificate.h) before it is called kSolved. Limits at or beyond +-1e20 are
// absent. Bad input (InputGate): kInvalidInput, x = y = lambda = xdot = 0, never an exception
// and never a NaN. No heap allocation in Solve after construction (lvi_solver_alloc_test).

#include <memory>

#include <Eigen/Core>

#include "qp/certificate.h"
#include "qp/lvi_solver.h"
#include "qp/qp_problem.h"
#include "qp/status.h"

namespace lvi::qp {

struct Result {
  Eigen::VectorXd x;       // n   the solution
  Eigen::VectorXd y;       // m   multipliers of J x = d
  Eigen::VectorXd lambda;  // r   rows' multipliers: >= 0 at an active lower side, <= 0 upper
  Eigen::VectorXd xdot;    // n   dx/dt along the QP's motion (Solve(qp, dqp)); 0 otherwise
};

class Solver {
 public:
  virtual ~Solver() = default;
  virtual const Info& Solve(const QpProblem& qp) = 0;
  // Also xdot, from the QP's time derivative dqp (velocity-level schemes).
  virtual const Info& Solve(const QpProblem& qp, const QpData& dqp) = 0;
  virtual void Reset() = 0;              // forget everything (warm start, network state)
  virtual void ResetAfterFailure() = 0;  // after an unusable tick (the network keeps its state)
  virtual Method method() const = 0;
  // Projection only: start the next Solve from `from` (x, y, lambda of the same sizes: another
  // solver's answer to this tick's QP, e.g. the soft task's relaxation after a capped tick),
  // with the step size reset; no allocation. The others ignore it.
  virtual void WarmStart(const Result& from) { (void)from; }
  // Projection only: the derivative system's iterations in the last Solve(qp, dqp) and how
  // many of those did not converge since construction / Reset (0 for the other methods).
  virtual int last_derivative_iterations() const { return 0; }
  virtual long derivative_failures() const { return 0; }

  const Result& result() const { return result_; }
  const Eigen::VectorXd& x() const { return result_.x; }
  const Eigen::VectorXd& y() const { return result_.y; }
  const Eigen::VectorXd& lambda() const { return result_.lambda; }
  const Eigen::VectorXd& xdot() const { return result_.xdot; }
  const Info& info() const { return info_; }
  int n() const { return n_; }
  int m() const { return m_; }
  int r() const { return r_; }

 protected:
  Solver(int n, int m, int r);
  // The certificate on (result_.x, y, lambda) against qp; sets info_.certified, the residuals,
  // and downgrades a kSolved that does not pass (kInaccurate / kMaxIterations). known: that
  // same certificate (same qp, answer and tolerances) already computed by the solve, used
  // instead of computing it again (then info_.row_violation is the solve's, of the same x).
  void CertifyResult(const QpProblem& qp, double eps_abs, double eps_rel,
                     double inaccurate_tolerance, const Certificate* known = nullptr);
  void SetInvalid();  // kInvalidInput, zero result

  int n_, m_, r_;
  Result result_;
  Info info_;
};

// The solver of settings.method. Throws std::invalid_argument for bad sizes or settings (at
// construction only; network with r > 0 is refused).
std::unique_ptr<Solver> MakeSolver(int n, int m, int r, const Settings& settings);

}  // namespace lvi::qp
