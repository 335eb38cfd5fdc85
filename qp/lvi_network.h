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
// Integration: explicit Euler with S substeps, S >= min_substeps and
// S >= ceil(dt gamma (1 + |M|) |M|) (|M| the largest absolute row sum of the integrated M over
// both end QPs, which keeps explicit Euler stable for a large gamma), S <= max_substeps.
// No factorisation (pc_solver.h's rule; inversion_free_check.h is included last in the .cc),
// no heap allocation in Step, no clock, deterministic.
//
// Status (PcInfo): residual (29) of the end state with this tick's QP <= tolerance: kSolved;
// <= inaccurate_tolerance: kInaccurate (usable); else kMaxIterations. Inverted box: x_i's
// bound is the midpoint, kInfeasible. Bad input: kInvalidInput, the state is left unchanged.

#include <vector>

#include <Eigen/Core>

#include "qp/pc_solver.h"
#include "qp/qp_problem.h"

namespace lvi::qp {

struct NetworkSettings {
  double gamma = 1e4;            // 1/s, eq. (30)
  double dt_s = 1e-3;             // s of network time per Step (controller: 1 / rate_hz)
  int min_substeps = 100;
  int max_substeps = 100000;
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

  const PcInfo& Step(const QpProblem& qp);
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& y() const { return y_; }
  const Eigen::VectorXd& xdot() const { return xdot_; }
  const PcInfo& info() const { return info_; }
  void Reset();  // u = 0, no previous QP
  const NetworkSettings& settings() const { return settings_; }

 private:
  bool Validate(const QpProblem& qp) const;
  // The blended (scaled) data at lambda in [0, 1] between the previous tick's QP and this one's.
  void Blend(double lambda);
  // du = gamma (I + M')(P(u - F(u)) - u) with the blended data.
  void Field(const double* u, double* du);
  // Raw data scaled with this tick's D, R.
  void ScaleInto(const std::vector<double>& w, const std::vector<double>& j,
                 const std::vector<double>& b, const std::vector<double>& d,
                 const std::vector<double>& lo, const std::vector<double>& hi,
                 std::vector<double>& ws, std::vector<double>& js, std::vector<double>& bs,
                 std::vector<double>& ds, std::vector<double>& los, std::vector<double>& his) const;

  int n_, m_;
  NetworkSettings settings_;
  PcInfo info_;
  Eigen::VectorXd x_, y_, xdot_;
  // Previous and current QP (row-major), blended copy, state and scratch.
  std::vector<double> w0_, w1_, wb_, j0_, j1_, jb_, b0_, b1_, bb_, d0_, d1_, db_;
  std::vector<double> lo0_, lo1_, lob_, hi0_, hi1_, hib_;
  // Raw (unscaled) data of this tick's QP (c*) and of the previous one (p*); scaling D, R.
  std::vector<double> cw_, cj_, cb_, cd_, clo_, chi_, pw_, pj_, pb_, pd_, plo_, phi_, dsc_, rsc_;
  std::vector<double> u_, du_, ex_, ey_;
  bool have_prev_ = false, inverted_ = false;
};

}  // namespace lvi::qp
