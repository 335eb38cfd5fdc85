#pragma once
// Discrete-time LVI primal-dual solver for the unified QP (paper eqs. 26-30).
// CONTRACT SKETCH written before the implementation; the solver's author refines it
// (keep these names so the controller can call it).
//
//   u = [x; y], Omega = [xi-, xi+] x R^m, M = [[W, -J'], [J, 0]], q = [b; -d]   (26)-(27)
//   find u* in Omega: (u - u*)'(M u* + q) >= 0 for all u in Omega                (28)
//
// Four parts (OSQP / proxsuite style): Settings (every default here), a workspace sized
// once in the constructor, the solution (x, y, xdot), and Info per solve.
// No heap allocation inside Solve (tested with EIGEN_RUNTIME_NO_MALLOC).

#include <Eigen/Core>

#include "controller/qp/qp_problem.h"

namespace lvi::qp {

enum class Status {
  kSolved,         // KKT residual <= tolerance
  kInaccurate,     // stopped early (time cap or iteration cap) with residual <= inaccurate_tolerance
  kInfeasible,     // J x = d cannot be met inside the box; best effort returned
  kMaxIterations,  // iteration cap reached, residual above inaccurate_tolerance
  kInvalidInput,   // NaN/Inf or inconsistent sizes; no iteration was made
};
const char* ToString(Status status);  // "solved", "inaccurate", "infeasible", "max_iterations", "invalid_input"

enum class Method {
  kDiscrete,   // fast exact discrete-time method (default)
  kNetwork,    // the paper's continuous network (30), integrated in step with the controller
};

struct Settings {
  Method method = Method::kDiscrete;
  double tolerance = 1e-9;             // KKT residual (infinity norm) for kSolved
  double inaccurate_tolerance = 1e-6;
  int max_iterations = 10000;
  double time_cap_us = 0.0;            // 0 = no cap (keeps runs deterministic)
  bool warm_start = true;
  // Network mode (eq. 30): gamma and the integration step per Solve call.
  double gamma = 1e4;
  double network_dt = 1e-3;            // s of network time per controller tick
  int network_substeps = 100;
};

struct Info {
  Status status = Status::kInvalidInput;
  int iterations = 0;
  double primal_residual = 0.0;   // ||Jx - d||_inf and box violation
  double dual_residual = 0.0;     // stationarity of the LVI
  double kkt_residual = 0.0;      // ||u - P_Omega(u - (Mu + q))||_inf
  double solve_us = 0.0;
};

class LviSolver {
 public:
  LviSolver(int n, int m, const Settings& settings = Settings());
  // Solves `qp`, warm-started from the previous solution when settings.warm_start.
  const Info& Solve(const QpProblem& qp);
  const Eigen::VectorXd& x() const;
  const Eigen::VectorXd& y() const;
  // dx/dt of the solution along the problem's motion (for velocity-level schemes,
  // this is the joint acceleration). See the implementation header for how.
  const Eigen::VectorXd& xdot() const;
  const Info& info() const;
  void Reset();  // forget the warm start
};

}  // namespace lvi::qp
