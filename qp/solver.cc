#include "qp/solver.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include "qp/active_set_solver.h"
#include "qp/certificate.h"
#include "qp/network_solver.h"
#include "qp/projection_solver.h"

namespace lvi::qp {
namespace {

double NowUs() {
  return std::chrono::duration<double, std::micro>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

Solver::Solver(int n, int m, int r) : n_(n), m_(m), r_(r) {
  if (n < 1) throw std::invalid_argument("qp solver: expected n >= 1, got " + std::to_string(n));
  if (m < 0) throw std::invalid_argument("qp solver: expected m >= 0, got " + std::to_string(m));
  if (r < 0) throw std::invalid_argument("qp solver: expected r >= 0, got " + std::to_string(r));
  result_.x.setZero(n);
  result_.y.setZero(m);
  result_.lambda.setZero(r);
  result_.xdot.setZero(n);
}

void Solver::CertifyResult(const QpProblem& qp, double eps_abs, double eps_rel,
                           double inaccurate_tolerance, const Certificate* known) {
  const Certificate c =
      known != nullptr ? *known : Certify(qp, result_.x, result_.y, result_.lambda, eps_abs, eps_rel);
  info_.certified = c.ok;
  info_.primal_residual = c.primal;
  info_.dual_residual = c.dual;
  info_.kkt_residual = std::max(c.primal, c.dual);
  info_.relative_residual = c.relative;
  info_.active_bounds = c.active_bounds;
  if (r_ > 0) {
    info_.active_rows = c.active_rows;
    if (known == nullptr) info_.row_violation = RowViolation(qp, result_.x);
  }
  const Status s = info_.status;
  if (s == Status::kInfeasible || s == Status::kInvalidInput || s == Status::kUnbounded) return;
  if (c.ok) {
    info_.status = Status::kSolved;
  } else if (s == Status::kSolved || s == Status::kInaccurate) {
    info_.status = StatusFromResidual(c.relative, -1.0, inaccurate_tolerance);  // not certified
  }
}

void Solver::SetInvalid() {
  info_ = Info();
  info_.status = Status::kInvalidInput;
  info_.kkt_residual = info_.primal_residual = info_.dual_residual = info_.relative_residual =
      std::numeric_limits<double>::infinity();
  result_.x.setZero();
  result_.y.setZero();
  result_.lambda.setZero();
  result_.xdot.setZero();
}

// ---- ProjectionSolver ------------------------------------------------------------------

ProjectionSolver::ProjectionSolver(int n, int m, int r, const Settings& settings)
    : Solver(n, m, r),
      settings_(settings),
      gate_(n, m, r, !settings.inverted_limits_invalid),
      pc_(n, m, r, settings) {
  g_.setZero(n);
  h_.setZero(m);
}

void ProjectionSolver::Reset() {
  pc_.Reset();
  dfail_ = 0;
  result_.x.setZero();
  result_.y.setZero();
  result_.lambda.setZero();
  result_.xdot.setZero();
}

const Info& ProjectionSolver::SolveImpl(const QpProblem& qp, const QpData* dqp) {
  const double t0 = NowUs();
  last_dit_ = 0;
  const QpProblem* q = gate_.Admit(qp);
  if (q == nullptr || (dqp != nullptr && !DerivativeOk(*dqp, n_, m_, r_))) {
    SetInvalid();
  } else {
    info_ = pc_.Solve(*q);
    result_.x = pc_.x();
    result_.y = pc_.y();
    result_.lambda = pc_.lambda();
    result_.xdot.setZero();
    if (info_.status != Status::kInvalidInput)
      CertifyResult(*q, settings_.tolerance, settings_.tolerance_rel,
                    settings_.inaccurate_tolerance);
    if (dqp != nullptr &&
        (info_.status == Status::kSolved || info_.status == Status::kInaccurate))
      Derivative(*q, *dqp);
  }
  info_.solve_us = NowUs() - t0;
  return info_;
}

// xdot by the same iteration on the differentiated KKT system (pc_solver.h).
void ProjectionSolver::Derivative(const QpProblem& qp, const QpData& dqp) {
  const Info* di = nullptr;
  if (r_ > 0) {
    di = &pc_.SolveDerivative(qp, dqp);
  } else {
    // g = Wdot x + bdot - Jdot' y, h = ddot - Jdot x.
    g_.noalias() = dqp.W * pc_.x();
    g_ += dqp.b;
    g_.noalias() -= dqp.J.transpose() * pc_.y();
    h_ = dqp.d;
    h_.noalias() -= dqp.J * pc_.x();
    di = &pc_.SolveDerivative(qp, g_, h_, dqp.xi_lower, dqp.xi_upper);
  }
  last_dit_ = di->iterations;
  info_.iterations += di->iterations;
  if (di->status != Status::kSolved && di->status != Status::kInaccurate) ++dfail_;
  result_.xdot = pc_.xdot();
}

// ---- NetworkSolver ---------------------------------------------------------------------

namespace {
int NetworkRows(int r) {
  if (r != 0)
    throw std::invalid_argument("NetworkSolver: method network does not take inequality rows (r = " +
                                std::to_string(r) + "); use active_set or projection");
  return r;
}
}  // namespace

NetworkSolver::NetworkSolver(int n, int m, int r, const Settings& settings)
    : Solver(n, m, NetworkRows(r)),
      settings_(settings),
      gate_(n, m, 0, !settings.inverted_limits_invalid),
      net_(n, m, settings) {
  nu_.setZero(n);
}

// Result::x from the state on the projection's active set (network_solver.h).
void NetworkSolver::ReadAnswer(const QpProblem& qp) {
  result_.x = net_.x();
  result_.y = net_.y();
  nu_.noalias() = qp.W * result_.x;
  nu_ += qp.b;
  nu_.noalias() -= qp.J.transpose() * result_.y;
  for (int i = 0; i < n_; ++i) {
    const double z = result_.x[i] - nu_[i];
    const double lo = qp.xi_lower[i], hi = qp.xi_upper[i];
    if (!(lo <= hi)) continue;  // inverted box: the network's midpoint (status infeasible)
    if (z <= lo) result_.x[i] = lo;
    else if (z >= hi) result_.x[i] = hi;
    else result_.x[i] = std::min(std::max(result_.x[i], lo), hi);  // a transient outside
  }
}

void NetworkSolver::Reset() {
  net_.Reset();
  result_.x.setZero();
  result_.y.setZero();
  result_.xdot.setZero();
}

const Info& NetworkSolver::Solve(const QpProblem& qp, const QpData& dqp) {
  (void)dqp;  // the network's own dx/dt is its xdot
  return Solve(qp);
}

const Info& NetworkSolver::Solve(const QpProblem& qp) {
  const double t0 = NowUs();
  const QpProblem* q = gate_.Admit(qp);
  if (q == nullptr) {
    SetInvalid();
    result_.x = net_.x();  // the network's state is left unchanged by bad input
  } else {
    info_ = net_.Step(*q);
    ReadAnswer(*q);
    result_.xdot = net_.xdot();
    if (info_.status != Status::kInvalidInput)
      CertifyResult(*q, settings_.tolerance, settings_.tolerance_rel,
                    settings_.inaccurate_tolerance);
  }
  info_.solve_us = NowUs() - t0;
  return info_;
}

// ---- MakeSolver ------------------------------------------------------------------------

namespace {

// The per-method settings from the one Settings (the only place that maps them).
PcSettings MakePcSettings(const Settings& s) {
  PcSettings p;
  p.tolerance = s.tolerance;
  p.inaccurate_tolerance = s.inaccurate_tolerance;
  p.max_iterations = s.max_iterations;
  p.warm_start = s.warm_start;
  p.scaling = s.scaling;
  return p;
}

NetworkSettings MakeNetworkSettings(const Settings& s) {
  NetworkSettings p;
  p.gamma = s.gamma;
  p.dt_s = s.network_dt_s;
  p.min_substeps = s.network_substeps;
  p.max_substeps = std::max(s.network_max_substeps, s.network_substeps);
  p.tolerance = s.tolerance;
  p.inaccurate_tolerance = s.inaccurate_tolerance;
  p.settle_time_s = s.network_settle_time_s;
  p.scaling = s.network_scaling;
  return p;
}

}  // namespace

ProjectionSettings MakeProjectionSettings(const Settings& s) {
  ProjectionSettings p;
  static_cast<PcSettings&>(p) = MakePcSettings(s);
  p.tolerance_rel = s.tolerance_rel;
  p.inverted_limits_invalid = s.inverted_limits_invalid;
  return p;
}

std::unique_ptr<Solver> MakeSolver(int n, int m, int r, const Settings& s) {
  switch (s.method) {
    case Method::kProjection:
      return std::make_unique<ProjectionSolver>(n, m, r, MakeProjectionSettings(s));
    case Method::kNetwork: {
      NetworkSolverSettings p;
      static_cast<NetworkSettings&>(p) = MakeNetworkSettings(s);
      p.tolerance_rel = s.tolerance_rel;
      p.inverted_limits_invalid = s.inverted_limits_invalid;
      return std::make_unique<NetworkSolver>(n, m, r, p);
    }
    case Method::kActiveSet: break;
  }
  return std::make_unique<ActiveSetSolver>(n, m, r, s);
}

}  // namespace lvi::qp
