#pragma once
// The controller's QP solver: one interface over the three methods of Settings::method
// (scenario key [solver] method), with LviSolver's Solve / x / y / xdot / info / Reset.
//
//   kDiscrete    "discrete" (default): LviSolver, the primal-dual active-set (semismooth
//                Newton) method on the LVI's projection equation with exact KKT solves by
//                Cholesky factorisation, safeguarded; xdot from the differentiated KKT system.
//                Not the paper's solver; it solves the paper's LVI (28) exactly.
//   kProjection  "projection": PcSolver (pc_solver.h), the paper's discrete-time primal-dual
//                LVI iteration, inversion-free (matrix-vector products and the projection onto
//                Omega only); xdot from the same iteration on the differentiated KKT system.
//   kNetwork     "network": LviNetwork (lvi_network.h), the paper's network (30) integrated
//                over each tick (network_dt_s, the controller sets 1 / rate_hz) against the QP
//                interpolated between ticks; xdot is the network's own dx/dt.
//
// Info is LviSolver's: iterations = projection steps of the solution plus those of the
// derivative system (kProjection), Euler substeps (kNetwork); kkt_solves = 0 for both.
// solve_us is the wall time of the call (the only clock reading; it does not affect x).
// No heap allocation in Solve; deterministic.

#include <Eigen/Core>

#include "qp/lvi_network.h"
#include "qp/lvi_solver.h"
#include "qp/pc_solver.h"
#include "qp/qp_problem.h"
#include "qp/schemes.h"

namespace lvi::qp {

PcSettings MakePcSettings(const Settings& s);
NetworkSettings MakeNetworkSettings(const Settings& s);
Status ToStatus(PcStatus status);

class QpSolver {
 public:
  QpSolver(int n, int m, const Settings& settings = Settings());
  // With r inequality rows (QpProblem::A; r = 0 is the constructor above): kDiscrete and
  // kProjection take them (lifted, row_lift.h); kNetwork throws std::invalid_argument.
  QpSolver(int n, int m, int r, const Settings& settings);
  const Info& Solve(const QpProblem& qp);
  // Velocity-level schemes: also xdot (see the method list above).
  const Info& Solve(const QpProblem& qp, const QpDerivative& dqp);
  const Eigen::VectorXd& x() const;
  const Eigen::VectorXd& y() const;
  const Eigen::VectorXd& xdot() const;
  const Eigen::VectorXd& lambda() const;  // r: the rows' multipliers (kDiscrete, kProjection)
  const Info& info() const { return info_; }
  // Forget everything (warm starts, the network's state).
  void Reset();
  // After a tick the controller could not use: drop the warm start of kDiscrete/kProjection;
  // the network keeps its state (a continuous system does not restart from zero).
  void ResetAfterFailure();
  Method method() const { return settings_.method; }
  const Settings& settings() const { return settings_; }
  // Derivative-system iterations of the last kProjection Solve(qp, dqp), and how many of
  // those solves since construction / Reset did not converge (xdot = 0 then).
  int last_derivative_iterations() const { return last_dit_; }
  long derivative_failures() const { return dfail_; }
  int r() const { return r_; }

 private:
  const Info& SolveImpl(const QpProblem& qp, const QpDerivative* dqp);
  void FromPc(const PcInfo& pi);

  Settings settings_;
  int r_ = 0;
  LviSolver lvi_;
  PcSolver pc_;
  LviNetwork net_;
  Info info_;
  Eigen::VectorXd g_, h_;
  int last_dit_ = 0;
  long dfail_ = 0;
};

}  // namespace lvi::qp
