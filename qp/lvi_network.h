#pragma once
// The paper's primal-dual network (Zhang, Ge & Lee 2004, eq. 30) run in step with the
// controller against the moving QP:
//
//   du/dt = gamma (I + M(t)') (P_Omega(t)(u - (M(t) u + q(t))) - u),   u = [x; y]
//
// One Step(qp) advances the network by `dt` seconds of network time (the controller sets
// dt = 1 / rate_hz, the length of a tick). Over that interval the QP data (W, b, J, d and the
// bounds) are interpolated linearly from the previous Step's QP to this one's (first-order hold
// of the sampled QP), so the network tracks a QP that moves during the tick instead of
// relaxing towards one held constant. The state u persists across Steps and is never reset by
// an unsolved tick (only Reset() clears it): it is a continuous system that keeps running.
// x() is the first n components of u at the end of the tick; xdot() is the network's own
// dx/dt there (the first n components of du/dt evaluated with this tick's QP), which the
// velocity-level schemes use as the joint acceleration, as in the paper (after eq. 30).
//
// Integration (NetworkSettings::integrator):
//   kImplicitEuler (default): linearly implicit (Rosenbrock) Euler with implicit_substeps
//     substeps per tick. The right-hand side f(u) = gamma (I + M')(P(u - (Mu + q)) - u) is
//     piecewise affine: where the projection's pattern (x_i clamped at a bound or free) is
//     fixed, f(u) = -G u + r with G = gamma (I + M') A, A's rows those of M (free x_i and y)
//     or of the identity (clamped x_i). Each substep (QP interpolated to the substep's end)
//     is a backward-Euler step v = u + h f(v), solved by Newton's method with the pattern
//     read at each iterate, (I + h G) dv = v - u - h f(v): a Newton step that lands in the
//     pattern it was built with solves the step exactly (f is affine there); a step that
//     leaves it is accepted only if it lowers |v - u - h f(v)| (backtracking). If neither
//     settles within 12 Newton steps, the substep is halved, down to 1/64. Backward Euler is L-stable and exact at the equilibrium, so any gamma is
//     integrated with a fixed number of substeps. This is NOT inversion-free: each Newton
//     step solves one (n + m) x (n + m) linear system (Eigen's PartialPivLU, sized in the
//     constructor); Info::matvecs counts those solves.
//   kExplicitEuler: explicit Euler with S substeps, S >= min_substeps and
//     S >= ceil(dt gamma (1 + |M|) |M|) (|M| the largest absolute row sum of the integrated M
//     over both end QPs, which keeps explicit Euler stable for a large gamma),
//     S <= max_substeps. Inversion-free (products with M and the projection only), but the
//     substep count grows with gamma (MTN needs gamma ~ 1e6: > 1 ms per 1 ms tick).
// No heap allocation in Step, no clock, deterministic.
//
// Status (Info, status.h; StatusFromResidual): residual (29) of the end state with this tick's QP <= tolerance: kSolved;
// <= inaccurate_tolerance: kInaccurate (usable); else kMaxIterations. Inverted box: x_i's
// bound is the midpoint, kInfeasible. Bad input: kInvalidInput, the state is left unchanged.

#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "qp/pc_solver.h"
#include "qp/qp_problem.h"

namespace lvi::qp {

enum class NetworkIntegrator { kImplicitEuler, kExplicitEuler };
const char* ToString(NetworkIntegrator integrator);  // "implicit_euler", "explicit_euler"

struct NetworkSettings {
  double gamma = 1e4;            // 1/s, eq. (30)
  NetworkIntegrator integrator = NetworkIntegrator::kImplicitEuler;
  int implicit_substeps = 10;    // kImplicitEuler: substeps per Step (>= 1)
  double dt_s = 1e-3;             // s of network time per Step (controller: 1 / rate_hz)
  int min_substeps = 100;        // kExplicitEuler only
  int max_substeps = 100000;     // kExplicitEuler only
  double tolerance = 1e-9;
  double inaccurate_tolerance = 1e-6;
  bool interpolate = true;       // false: hold this Step's QP constant over dt (the old mode)
  // false (default) = the paper's network on the original LVI. true = the same dynamics on the
  // Jacobi-scaled LVI (x = D xs, D = diag(W)^-1/2, unit rows of J D; same solution, the box
  // stays a box), which is far better conditioned for MTN/IWT (not in the paper).
  bool scaling = false;
  // s of network time, first Step after construction / Reset only: the network first runs on
  // that QP (held) until its residual (in the integrated, possibly scaled, variables; checked
  // every 100 substeps) is <= tolerance or this much time has passed, so the
  // task starts from a settled network (the paper starts it from an arbitrary state). 0 = off.
  double settle_time_s = 0.0;
};

class LviNetwork {
 public:
  // Throws std::invalid_argument for n < 1, m < 0, gamma <= 0, dt <= 0, bad substep counts.
  LviNetwork(int n, int m, const NetworkSettings& settings = NetworkSettings());

  const Info& Step(const QpProblem& qp);
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& y() const { return y_; }
  const Eigen::VectorXd& xdot() const { return xdot_; }
  const Info& info() const { return info_; }
  void Reset();  // u = 0, no previous QP
  const NetworkSettings& settings() const { return settings_; }

 private:
  bool Validate(const QpProblem& qp) const;
  // The blended (scaled) data at lambda in [0, 1] between the previous tick's QP and this one's.
  void Blend(double lambda);
  // du = gamma (I + M')(P(u - F(u)) - u) with the blended data.
  void Field(const double* u, double* du);
  // kImplicitEuler (lvi_network.cc): the projection's pattern at u, the substep matrix
  // I + h G factorised, one backward-Euler step by Newton, one substep (halved on a kink).
  bool ReadPattern(const double* u, std::vector<int>& pattern) const;
  void FactorStepMatrix(double h);
  double BackwardEulerResidual(double h, const double* u0, const double* v, double* dv);
  bool BackwardEuler(double h, const double* u0, double* v, double* dv);
  void ImplicitSubstep(double h, double* u, double* du, int depth);
  // The substeps of one tick (after the optional settle phase); returns their count.
  int IntegrateExplicit(bool interp, double* u, double* du, double h, int substeps);
  int IntegrateImplicit(bool interp, double* u, double* du);
  // Raw data scaled with this tick's D, R.
  void ScaleInto(const std::vector<double>& w, const std::vector<double>& j,
                 const std::vector<double>& b, const std::vector<double>& d,
                 const std::vector<double>& lo, const std::vector<double>& hi,
                 std::vector<double>& ws, std::vector<double>& js, std::vector<double>& bs,
                 std::vector<double>& ds, std::vector<double>& los, std::vector<double>& his) const;

  int n_, m_;
  NetworkSettings settings_;
  Info info_;
  Eigen::VectorXd x_, y_, xdot_;
  // Previous and current QP (row-major), blended copy, state and scratch.
  std::vector<double> w0_, w1_, wb_, j0_, j1_, jb_, b0_, b1_, bb_, d0_, d1_, db_;
  std::vector<double> lo0_, lo1_, lob_, hi0_, hi1_, hib_;
  // Raw (unscaled) data of this tick's QP (c*) and of the previous one (p*); scaling D, R.
  std::vector<double> cw_, cj_, cb_, cd_, clo_, chi_, pw_, pj_, pb_, pd_, plo_, phi_, dsc_, rsc_;
  std::vector<double> u_, du_, ex_, ey_;
  // kImplicitEuler: A (the affine field's matrix), K = I + h G, the step; LU of K.
  Eigen::MatrixXd a_, k_;
  Eigen::VectorXd step_, rhs_;
  std::vector<double> bev_, bet_;  // backward-Euler iterate and line-search trial
  std::vector<int> pattern_, trial_pattern_;  // -1 / +1 = x_i clamped below / above, 0 = free
  int newton_steps_ = 0;      // this Step's Newton steps (Info::matvecs in implicit mode)
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
  bool have_prev_ = false, inverted_ = false;
};

}  // namespace lvi::qp
