#pragma once
// NetworkSolver (method "network"): the paper's primal-dual network, eq. (30), integrated over
// each tick against the QP interpolated between ticks. The integration is LviNetwork's
// (lvi_network.h / lvi_network.cc); this class is the library's interface to it (solver.h):
// the input gate, the certificate, Result, Info. xdot is the network's own dx/dt. No rows
// (r = 0 only).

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
  Settings settings_;
  InputGate gate_;
  LviNetwork net_;
};

}  // namespace lvi::qp
