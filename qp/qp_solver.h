#pragma once
// The controller's QP solver: the solver of Settings::method (scenario key [solver] method),
// built once by MakeSolver (solver.h) and used through the one Solver interface; no switch on
// the method here.
//
//   kActiveSet   "active_set" (default): ActiveSetSolver (active_set_solver.h).
//   kProjection  "projection": ProjectionSolver (projection_solver.h), the paper's
//                discrete-time primal-dual LVI iteration, inversion-free.
//   kNetwork     "network": NetworkSolver (network_solver.h), the paper's network (30)
//                integrated over each tick (network_dt_s, the controller sets 1 / rate_hz).
//
// Every answer is certified (certificate.h) before it is kSolved. No heap allocation in
// Solve; deterministic (the time caps aside, docs/SOLVER.md).

#include <memory>

#include <Eigen/Core>

#include "qp/lvi_network.h"
#include "qp/lvi_solver.h"
#include "qp/pc_solver.h"
#include "qp/qp_problem.h"
#include "qp/schemes.h"
#include "qp/solver.h"

namespace lvi::qp {

class QpSolver {
 public:
  QpSolver(int n, int m, const Settings& settings = Settings());
  // With r inequality rows (QpProblem::A): active_set and projection take them; network
  // throws std::invalid_argument.
  QpSolver(int n, int m, int r, const Settings& settings);
  const Info& Solve(const QpProblem& qp) { return solver_->Solve(qp); }
  const Info& Solve(const QpProblem& qp, const QpData& dqp) { return solver_->Solve(qp, dqp); }
  const Eigen::VectorXd& x() const { return solver_->x(); }
  const Eigen::VectorXd& y() const { return solver_->y(); }
  const Eigen::VectorXd& xdot() const { return solver_->xdot(); }
  const Eigen::VectorXd& lambda() const { return solver_->lambda(); }
  const Info& info() const { return solver_->info(); }
  void Reset() { solver_->Reset(); }
  // After a tick the controller could not use: drop the warm start of active_set/projection;
  // the network keeps its state (a continuous system does not restart from zero).
  void ResetAfterFailure() { solver_->ResetAfterFailure(); }
  Method method() const { return settings_.method; }
  const Settings& settings() const { return settings_; }
  int last_derivative_iterations() const { return solver_->last_derivative_iterations(); }
  long derivative_failures() const { return solver_->derivative_failures(); }
  int r() const { return solver_->r(); }
  Solver& solver() { return *solver_; }

 private:
  Settings settings_;
  std::unique_ptr<Solver> solver_;
};

}  // namespace lvi::qp
