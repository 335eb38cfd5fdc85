#pragma once
// ActiveSetSolver (method "active_set", the default): the library's exact solver of the
// unified QP (solver.h). Not the paper's method; it solves the paper's LVI (28) exactly.
//
//   1. LviSolver (lvi_solver.h): primal-dual active set from the last tick's set, then box
//      least squares (feasibility) and a primal active set, Cholesky + pivoted-QR KKT solves;
//      with rows, first the last tick's active rows as equalities (fast path), else the lifted
//      QP. Its answer goes through the certificate (certificate.h).
//   2. Not certified (and not infeasible): the same solve cold (no warm start), certified;
//      skipped when step 1 was cold already (the first solve, after Reset, or warm_start off:
//      it would repeat step 1 bit for bit).
//   3. Still not: a proximal outer loop (semidefinite W, docs/SOLVER.md "Semidefinite W"):
//      x_{k+1} = argmin 1/2 x'Wx + b'x + rho/2 |x - x_k|^2 over the same constraints, each a
//      strictly convex QP solved by the same LviSolver (warm-started from the failed solve),
//      until (x, y, lambda) pass the certificate on the original QP (any minimiser, when it is
//      not unique), directly or after one refinement step (below) on the original QP, or a
//      step is a ray of unbounded descent (kUnbounded), or proximal_max_iterations / the time cap.
//   Refine: after steps 1-2, an answer the certificate passed only inside its rounding floor (relative
//   residual above min(tolerance, tolerance_rel): an ill-conditioned J, |y| >> |W x + b|) gets
//   one step of iterative refinement on its active set (Refine; docs/SOLVER.md "Worst case over
//   generated QPs"), kept when it is certified with a smaller residual.
// kSolved only when certified; kInfeasible when LviSolver's phase 1 finds no feasible point.
// xdot: from the KKT sensitivity on the final active set (steps 1-2); 0 after step 3.

#include <Eigen/Core>

#include "qp/certificate.h"
#include "qp/lvi_solver.h"
#include "qp/solver.h"

namespace lvi::qp {

class ActiveSetSolver : public Solver {
 public:
  using Settings = qp::Settings;  // (method and the network_* fields are not read)
  // Throws std::invalid_argument for n < 1, m < 0, r < 0 or settings out of range.
  ActiveSetSolver(int n, int m, int r = 0, const Settings& settings = Settings());
  const Info& Solve(const QpProblem& qp) override { return SolveImpl(qp, nullptr); }
  const Info& Solve(const QpProblem& qp, const QpData& dqp) override {
    return SolveImpl(qp, &dqp);
  }
  void Reset() override;
  void ResetAfterFailure() override { Reset(); }
  Method method() const override { return Method::kActiveSet; }
  const Settings& settings() const { return settings_; }
  // The iteration cap of the next solves (>= 1; LviSolver::set_max_iterations). No allocation.
  void set_max_iterations(int max_iterations) {
    lvi_.set_max_iterations(max_iterations);
    settings_.max_iterations = max_iterations;
  }

 private:
  const Info& SolveImpl(const QpProblem& qp, const QpData* dqp);
  void Take(const LviSolver& s, const Info& si, bool with_xdot);
  void Proximal(const QpProblem& qp);
  bool IsDescentRay(const QpProblem& qp) const;  // dx_ (normalised) is an unbounded ray
  void FinalStatus();
  void Refine(const QpProblem& qp);

  Settings settings_;
  InputGate gate_;
  LviSolver lvi_;
  QpProblem prox_qp_;   // W + rho I, b - rho x_k, the rest as the QP
  Eigen::VectorXd xk_, dx_;
  double x0_max_ = 0.0;  // |x|_inf at the start of the proximal loop
  // Refine: the KKT system of the answer's active set in (dx_F, dy, dlambda_a), at most
  // n + m + r square (column-major in kkt_'s storage), its pivoted QR's coefficients and
  // permutation, the free variables and active rows, and the candidate answer (x, y, lambda)
  // + the step.
  Eigen::MatrixXd kkt_;
  Eigen::VectorXd kkt_rhs_, kkt_sol_, kkt_tau_;
  Eigen::VectorXi kkt_perm_, refine_free_, refine_rows_;
  Eigen::VectorXd cand_x_, cand_y_, cand_l_;
};

}  // namespace lvi::qp
