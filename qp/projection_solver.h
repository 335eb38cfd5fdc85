#pragma once
// ProjectionSolver (method "projection"): the paper's discrete-time primal-dual iteration on
// the LVI (28), inversion-free (matrix-vector products and the projection onto Omega only).
// The iteration is PcSolver's (pc_solver.h / pc_solver.cc); this class is the library's
// interface to it (solver.h): the input gate, the certificate, Result, Info, and xdot from the
// same iteration on the differentiated KKT system.

#include "qp/certificate.h"
#include "qp/pc_solver.h"
#include "qp/solver.h"

namespace lvi::qp {

struct ProjectionSettings : PcSettings {
  double tolerance_rel = 1e-9;           // the certificate's eps_rel (eps_abs = tolerance)
  bool inverted_limits_invalid = true;   // as Settings::inverted_limits_invalid
};

// The projection method's settings from the library's one Settings (what MakeSolver uses).
ProjectionSettings MakeProjectionSettings(const Settings& settings);

class ProjectionSolver : public Solver {
 public:
  using Settings = ProjectionSettings;
  // Throws std::invalid_argument for n < 1, m < 0, r < 0 or settings out of range.
  ProjectionSolver(int n, int m, int r = 0, const Settings& settings = Settings());
  const Info& Solve(const QpProblem& qp) override { return SolveImpl(qp, nullptr); }
  const Info& Solve(const QpProblem& qp, const QpData& dqp) override {
    return SolveImpl(qp, &dqp);
  }
  void Reset() override;
  void ResetAfterFailure() override { pc_.Reset(); }
  void WarmStart(const Result& from) override { pc_.WarmStart(from.x, from.y, from.lambda); }
  Method method() const override { return Method::kProjection; }
  int last_derivative_iterations() const override { return last_dit_; }
  long derivative_failures() const override { return dfail_; }
  // The last Solve ended by the stall rule (PcSettings::stall_window; status kMaxIterations
  // or kInaccurate by its residual).
  bool stalled() const { return pc_.stalled(); }
  const Settings& settings() const { return settings_; }

 private:
  const Info& SolveImpl(const QpProblem& qp, const QpData* dqp);
  void Derivative(const QpProblem& qp, const QpData& dqp);

  Settings settings_;
  InputGate gate_;
  PcSolver pc_;
  Eigen::VectorXd g_, h_;
  int last_dit_ = 0;
  long dfail_ = 0;
};

}  // namespace lvi::qp
