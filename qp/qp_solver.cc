#include "qp/qp_solver.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

namespace lvi::qp {
namespace {

Settings DiscreteOnly(Settings s) {
  s.method = Method::kDiscrete;
  return s;
}

int CheckRows(int r, const Settings& s) {
  if (r < 0) throw std::invalid_argument("QpSolver: expected r >= 0, got " + std::to_string(r));
  if (r > 0 && s.method == Method::kNetwork)
    throw std::invalid_argument(
        "QpSolver: method network does not take inequality rows (r = " + std::to_string(r) +
        "); use discrete or projection");
  return r;
}

}  // namespace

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

Status ToStatus(PcStatus status) {
  switch (status) {
    case PcStatus::kSolved: return Status::kSolved;
    case PcStatus::kInaccurate: return Status::kInaccurate;
    case PcStatus::kInfeasible: return Status::kInfeasible;
    case PcStatus::kMaxIterations: return Status::kMaxIterations;
    case PcStatus::kInvalidInput: return Status::kInvalidInput;
  }
  return Status::kInvalidInput;
}

QpSolver::QpSolver(int n, int m, const Settings& settings) : QpSolver(n, m, 0, settings) {}

QpSolver::QpSolver(int n, int m, int r, const Settings& settings)
    : settings_(settings),
      r_(CheckRows(r, settings)),
      lvi_(n, m, r, DiscreteOnly(settings)),
      pc_(n, m, r, MakePcSettings(settings)),
      net_(n, m, MakeNetworkSettings(settings)) {
  g_.setZero(n);
  h_.setZero(m);
}

const Eigen::VectorXd& QpSolver::lambda() const {
  return settings_.method == Method::kProjection ? pc_.lambda() : lvi_.lambda();
}

const Eigen::VectorXd& QpSolver::x() const {
  switch (settings_.method) {
    case Method::kProjection: return pc_.x();
    case Method::kNetwork: return net_.x();
    default: return lvi_.x();
  }
}
const Eigen::VectorXd& QpSolver::y() const {
  switch (settings_.method) {
    case Method::kProjection: return pc_.y();
    case Method::kNetwork: return net_.y();
    default: return lvi_.y();
  }
}
const Eigen::VectorXd& QpSolver::xdot() const {
  switch (settings_.method) {
    case Method::kProjection: return pc_.xdot();
    case Method::kNetwork: return net_.xdot();
    default: return lvi_.xdot();
  }
}

void QpSolver::Reset() {
  lvi_.Reset();
  pc_.Reset();
  net_.Reset();
  dfail_ = 0;
}

void QpSolver::ResetAfterFailure() {
  lvi_.Reset();
  pc_.Reset();
}

const Info& QpSolver::Solve(const QpProblem& qp) { return SolveImpl(qp, nullptr); }
const Info& QpSolver::Solve(const QpProblem& qp, const QpDerivative& dqp) {
  return SolveImpl(qp, &dqp);
}

void QpSolver::FromPc(const PcInfo& pi) {
  info_ = Info();
  info_.status = ToStatus(pi.status);
  info_.iterations = pi.iterations;
  info_.primal_residual = pi.primal_residual;
  info_.dual_residual = pi.dual_residual;
  info_.kkt_residual = pi.kkt_residual;
  info_.kkt_solves = 0;
  info_.active_bounds = pi.active_bounds;
}

const Info& QpSolver::SolveImpl(const QpProblem& qp, const QpDerivative* dqp) {
  last_dit_ = 0;
  if (settings_.method == Method::kDiscrete) {
    info_ = dqp != nullptr ? lvi_.Solve(qp, *dqp) : lvi_.Solve(qp);
    return info_;
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (settings_.method == Method::kNetwork) {
    FromPc(net_.Step(qp));
  } else {
    FromPc(pc_.Solve(qp));
    if (r_ > 0) {
      if (info_.status != Status::kInvalidInput) {
        info_.active_rows = ActiveRows(pc_.lambda());
        info_.row_violation = RowViolation(qp, pc_.x());
      }
      if (dqp != nullptr &&
          (info_.status == Status::kSolved || info_.status == Status::kInaccurate)) {
        const PcInfo& di = pc_.SolveDerivative(qp, *dqp);
        last_dit_ = di.iterations;
        info_.iterations += di.iterations;
        if (di.status != PcStatus::kSolved && di.status != PcStatus::kInaccurate) ++dfail_;
      }
    } else if (dqp != nullptr &&
               (info_.status == Status::kSolved || info_.status == Status::kInaccurate)) {
      // Differentiated KKT system: g = Wdot x + bdot - Jdot' y, h = ddot - Jdot x.
      const bool sizes_ok = dqp->W.rows() == qp.W.rows() && dqp->W.cols() == qp.W.cols() &&
                            dqp->b.size() == g_.size() && dqp->J.rows() == qp.J.rows() &&
                            dqp->J.cols() == qp.J.cols() && dqp->d.size() == h_.size();
      if (sizes_ok) {
        g_.noalias() = dqp->W * pc_.x();
        g_ += dqp->b;
        g_.noalias() -= dqp->J.transpose() * pc_.y();
        h_ = dqp->d;
        h_.noalias() -= dqp->J * pc_.x();
        const PcInfo& di = pc_.SolveDerivative(qp, g_, h_, dqp->xi_lower, dqp->xi_upper);
        last_dit_ = di.iterations;
        info_.iterations += di.iterations;
        if (di.status != PcStatus::kSolved && di.status != PcStatus::kInaccurate) ++dfail_;
      } else {
        ++dfail_;
      }
    }
  }
  info_.solve_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return info_;
}

}  // namespace lvi::qp
