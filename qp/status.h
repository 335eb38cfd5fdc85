#pragma once
// The one Status and Info every QP solver of this library returns (ActiveSetSolver,
// ProjectionSolver, NetworkSolver, and the iterations inside them: LviSolver, PcSolver,
// LviNetwork), and the method names. docs/SOLVER.md, "What solved promises".

namespace lvi::qp {

enum class Status {
  kSolved,         // x, y, lambda passed the certificate (qp/certificate.h) in this solve
  kInaccurate,     // not certified; relative residual <= inaccurate_tolerance (usable)
  kInfeasible,     // no x meets J x = d, the box and the rows; best effort returned (never NaN)
  kMaxIterations,  // stopped (budget, time cap), relative residual above inaccurate_tolerance
  kInvalidInput,   // NaN/Inf, wrong sizes, a lower limit above its upper one; no iteration
  kUnbounded,      // the objective is unbounded below on the feasible set (a ray certificate)
};
// "solved", "inaccurate", "infeasible", "max_iterations", "invalid_input", "unbounded".
const char* ToString(Status status);

// The one rule from a residual to a status, for an answer that is not infeasible, unbounded or
// invalid: residual <= tolerance kSolved (the method's own stopping test met; a Solver still
// certifies it, solver.h), <= inaccurate_tolerance kInaccurate (usable), else kMaxIterations
// (a NaN residual included). tolerance <= 0 (e.g. -1): never kSolved, the form the certificate
// uses for an answer it did not pass. Every solver and iteration of the library calls this.
Status StatusFromResidual(double residual, double tolerance, double inaccurate_tolerance);

enum class Method {
  kActiveSet,   // "active_set" (default): ActiveSetSolver, exact KKT solves (not the paper's)
  kNetwork,     // "network": NetworkSolver, the paper's network (30) integrated over each tick
  kProjection,  // "projection": ProjectionSolver, the paper's discrete-time iteration
};
const char* ToString(Method method);  // "active_set", "network", "projection"
// Parses a method name. False (and `error` set to one line) for anything else; the old name
// "discrete" is refused with a line that names "active_set".
bool ParseMethod(const char* name, Method* method, const char** error);

struct Info {
  Status status = Status::kInvalidInput;
  int iterations = 0;             // method's own unit: KKT solves + projection steps (active
                                  // set), projection-contraction steps (projection), Euler
                                  // substeps (network)
  int matvecs = 0;                // products with M or M' (projection / network; 0 active set)
  double primal_residual = 0.0;   // ||Jx - d||_inf, box and row violation
  double dual_residual = 0.0;     // stationarity / multiplier signs (certificate.h)
  double kkt_residual = 0.0;      // max(primal, dual) (absolute)
  double relative_residual = 0.0; // max(primal / (1 + pscale), dual / (1 + dscale))
  double solve_us = 0.0;          // wall time of the call, us; 0 when not measured (active
                                  // set with Settings::measure_solve_time = false)
  int kkt_solves = 0;             // exact active-set KKT solves (included in iterations)
  int active_bounds = 0;          // bounds active at the returned solution
  int phase = 0;                  // active set: last phase run (0 primal-dual active set, 1 box
                                  // least squares, 2 primal active set, 4 proximal loop)
  bool time_capped = false;       // the time cap stopped this solve
  bool certified = false;         // the certificate passed (status kSolved iff certified)
  int proximal_iterations = 0;    // active set: outer proximal steps (semidefinite W), 0 usually
  int active_rows = 0;            // rows with a nonzero multiplier at the returned solution
  double row_violation = 0.0;     // max_k max(a-_k - A_k x, A_k x - a+_k, 0) at the returned x
};

}  // namespace lvi::qp
