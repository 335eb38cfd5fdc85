#pragma once
// NetworkSolver (method "network"): the paper's primal-dual network, eq. (30), integrated over
// each tick against the QP interpolated between ticks. The integration is LviNetwork's
// (lvi_network.h / lvi_network.cc); this class is the library's interface to it (solver.h):
// the input gate, the certificate, Result, Info. xdot is the network's own dx/dt. No rows
// (r = 0 only).
// The answer (Result::x) is the network's state x read off on the projection's active set:
// x_i is set on its bound where x_i - nu_i (nu = W x + b - J'y, this tick's QP) lies beyond
// that bound, i.e. where P_Omega(u - (M u + q)) clamps it; every other x_i is the state's
// clamped into the box (a transient can take the state outside), y is the state's. The change
// of each x_i is at most the residual (29) of the state (its box violation is part of it).
// Without it a state a distance delta inside an active bound (the network approaches the
// bound continuously) is "at neither bound" for the certificate, whose stationarity test then
// sees the bound's multiplier nu_i (tens on tool MTN) instead of delta: docs/SOLVER.md,
// "Network: the answer on the active set". The network's state itself is not changed. An
// inverted box component keeps the state's value (the network's midpoint; kInfeasible).

#include "qp/certificate.h"
#include "qp/lvi_network.h"
#include "qp/solver.h"

namespace lvi::qp {

struct NetworkSolverSettings : NetworkSettings {
  double tolerance_rel = 1e-9;           // the certificate's eps_rel (eps_abs = tolerance)
  bool inverted_limits_invalid = true;   // as Settings::inverted_limits_invalid
};

class NetworkSolver : public Solver {
 public:
  using Settings = NetworkSolverSettings;
  // Throws std::invalid_argument for n < 1, m < 0, r != 0 or settings out of range.
  NetworkSolver(int n, int m, int r = 0, const Settings& settings = Settings());
  const Info& Solve(const QpProblem& qp) override;
  const Info& Solve(const QpProblem& qp, const QpData& dqp) override;
  void Reset() override;
  // The network is a continuous system: an unusable tick does not restart it.
  void ResetAfterFailure() override {}
  Method method() const override { return Method::kNetwork; }
  const Settings& settings() const { return settings_; }

 private:
  // Result::x and y from the network's state on the projection's active set (above).
  void ReadAnswer(const QpProblem& qp);

  Settings settings_;
  InputGate gate_;
  LviNetwork net_;
  Eigen::VectorXd nu_;  // n: W x + b - J'y at the state (the readout)
};

}  // namespace lvi::qp
