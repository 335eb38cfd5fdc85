#include "qp/soft_task.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "qp/projection_solver.h"

namespace lvi::qp {

namespace {

// s = |J|_F^2 / tr(W): the scale that puts eps s W on the scale of J'J. 1 when J = 0.
double TaskScale(const QpProblem& qp) {
  const double tr_w = qp.W.trace();
  const double jj = qp.J.squaredNorm();
  return (jj > 0.0 && tr_w > 0.0) ? jj / tr_w : 1.0;
}

// The relaxation stages use the active-set method whatever the scenario's (its infeasibility
// decision and m = 0 support are what the stages rely on).
Settings ActiveSetSettings(Settings s) {
  s.method = Method::kActiveSet;
  s.inverted_limits_invalid = false;
  return s;
}

// The scheme's solver: a joint past its limit gives an inverted box, which the soft task
// relaxes; so the exact solve reports it kInfeasible (midpoint), not kInvalidInput.
Settings ExactSettings(Settings s) {
  s.inverted_limits_invalid = false;
  return s;
}

// The scheme's solver for a method other than active_set. With the projection's per-tick budget
// (SoftTaskSettings::projection_max_iterations), the projection capped at it and with the
// budget's stall rule (SoftTaskSettings::projection_stall_window).
std::unique_ptr<Solver> MakeOtherSolver(int n, int m, int r, Settings s, const SoftTaskSettings& soft) {
  if (s.method == Method::kActiveSet) return nullptr;
  if (s.method != Method::kProjection || !soft.enabled || soft.projection_max_iterations <= 0)
    return MakeSolver(n, m, r, s);
  s.max_iterations = std::min(s.max_iterations, soft.projection_max_iterations);
  ProjectionSettings p = MakeProjectionSettings(s);
  p.stall_window = soft.projection_stall_window;
  return std::make_unique<ProjectionSolver>(n, m, r, p);
}

}  // namespace

double BuildTaskLeastSquares(const QpProblem& qp, double epsilon, QpProblem& qp1) {
  const double s = TaskScale(qp);
  const double w = epsilon * s;
  qp1.W.noalias() = qp.J.transpose() * qp.J;
  qp1.W += w * qp.W;
  qp1.b.noalias() = -qp.J.transpose() * qp.d;
  qp1.b += w * qp.b;
  qp1.xi_lower = qp.xi_lower;
  qp1.xi_upper = qp.xi_upper;
  qp1.J.setZero();
  qp1.d.setZero();
  return s;
}

void BuildTaskLeastSquaresDerivative(const QpProblem& qp, const QpData& dqp, double epsilon,
                                     QpData& dqp1) {
  const double tr_w = qp.W.trace();
  const double jj = qp.J.squaredNorm();
  double s = 1.0, sdot = 0.0;
  if (jj > 0.0 && tr_w > 0.0) {
    s = jj / tr_w;
    sdot = 2.0 * (qp.J.array() * dqp.J.array()).sum() / tr_w - jj * dqp.W.trace() / (tr_w * tr_w);
  }
  dqp1.W.noalias() = dqp.J.transpose() * qp.J;
  dqp1.W.noalias() += qp.J.transpose() * dqp.J;
  dqp1.W += (epsilon * sdot) * qp.W;
  dqp1.W += (epsilon * s) * dqp.W;
  dqp1.b.noalias() = -dqp.J.transpose() * qp.d;
  dqp1.b.noalias() -= qp.J.transpose() * dqp.d;
  dqp1.b += (epsilon * sdot) * qp.b;
  dqp1.b += (epsilon * s) * dqp.b;
  dqp1.xi_lower = dqp.xi_lower;
  dqp1.xi_upper = dqp.xi_upper;
  dqp1.J.setZero();
  dqp1.d.setZero();
}

SoftTaskSolver::SoftTaskSolver(int n, int m, const Settings& settings, const SoftTaskSettings& soft)
    : SoftTaskSolver(n, m, 0, settings, soft) {}

SoftTaskSolver::SoftTaskSolver(int n, int m, int r, const Settings& settings,
                               const SoftTaskSettings& soft)
    : n_(n),
      m_(m),
      rows_(r),
      soft_(soft),
      settings_(ExactSettings(settings)),
      solver_(n, m, r, ActiveSetSettings(settings)),
      other_(MakeOtherSolver(n, m, r, settings_, soft)),
      qp1_(n, m, r),
      qp2_(n, m, r),
      dqp1_(n, m, r, QpData::Role::kDerivative),
      dqp2_(n, m, r, QpData::Role::kDerivative) {
  x_.setZero(n);
  xdot_.setZero(n);
  x1_.setZero(n);
  x1dot_.setZero(n);
  r_.setZero(m);
  r1_.setZero(n);
  target_.setZero(n);
  jjt_.setZero(m, m);
  eig_ = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m);
  ClearRelaxationBounds();
  full_cap_ = solver_.settings().max_iterations;
  stage2_cap_ = soft_.stage2_max_iterations > 0 && soft_.stage2_max_iterations < full_cap_
                    ? soft_.stage2_max_iterations
                    : full_cap_;
}

void SoftTaskSolver::SetRelaxationBounds(const Eigen::Ref<const Eigen::VectorXd>& lower,
                                         const Eigen::Ref<const Eigen::VectorXd>& upper) {
  relax_lo_ = lower;
  relax_hi_ = upper;
}

void SoftTaskSolver::SetRelaxationTarget(const Eigen::Ref<const Eigen::VectorXd>& x0) {
  target_ = x0;
}

void SoftTaskSolver::ClearRelaxationBounds() {
  relax_lo_.setConstant(n_, -std::numeric_limits<double>::infinity());
  relax_hi_.setConstant(n_, std::numeric_limits<double>::infinity());
}

void SoftTaskSolver::Reset() {
  solver_.Reset();
  if (other_) other_->Reset();
}

void SoftTaskSolver::ResetAfterFailure() {
  Scheme().ResetAfterFailure();
  solver_.Reset();
}

const SoftTaskInfo& SoftTaskSolver::Solve(const QpProblem& qp) { return SolveImpl(qp, nullptr); }

const SoftTaskInfo& SoftTaskSolver::Solve(const QpProblem& qp, const QpData& dqp) {
  return SolveImpl(qp, &dqp);
}

void SoftTaskSolver::Account(const Info& info) {
  info_.iterations += info.iterations;
  info_.solve_us += info.solve_us;
}

double SoftTaskSolver::Epsilon(const QpProblem& qp) {
  if (m_ == 0 || !(soft_.damping_max > soft_.epsilon) || !(soft_.singular_ratio > 0.0)) return soft_.epsilon;
  const double mean = qp.J.squaredNorm() / m_;
  if (!(mean > 0.0)) return soft_.damping_max;
  jjt_.noalias() = qp.J * qp.J.transpose();
  eig_.compute(jjt_, Eigen::EigenvaluesOnly);
  const double rho = std::max(0.0, eig_.eigenvalues()[0]) / mean;  // ascending
  if (rho >= soft_.singular_ratio) return soft_.epsilon;
  const double u = 1.0 - rho / soft_.singular_ratio;
  return soft_.epsilon + (soft_.damping_max - soft_.epsilon) * u * u;
}

int SoftTaskSolver::CopyBox(const QpProblem& from, QpProblem& to) const {
  int inverted = 0;
  for (int i = 0; i < n_; ++i) {
    double lo = from.xi_lower[i], hi = from.xi_upper[i];
    if (lo > hi) {
      lo = hi = 0.5 * (lo + hi);
      ++inverted;
    } else {
      // Tighten by the relaxation bounds, each clipped so that the box stays non-empty.
      const double tlo = std::max(lo, std::min(relax_lo_[i], hi));
      const double thi = std::min(hi, std::max(relax_hi_[i], tlo));
      lo = tlo;
      hi = thi;
    }
    to.xi_lower[i] = lo;
    to.xi_upper[i] = hi;
  }
  return inverted;
}

void SoftTaskSolver::CopyRows(const QpProblem& from, QpProblem& to) const {
  if (rows_ == 0 || from.r() != rows_) return;  // (a mis-sized qp: the exact solve rejected it)
  to.A = from.A;
  to.a_lower = from.a_lower;
  to.a_upper = from.a_upper;
}

void SoftTaskSolver::CopyDerivativeRows(const QpData& from, QpData& to) const {
  if (rows_ == 0) return;
  if (from.A.rows() == rows_ && from.A.cols() == n_) to.A = from.A; else to.A.setZero();
  if (from.a_lower.size() == rows_ && from.a_upper.size() == rows_) {
    to.a_lower = from.a_lower;
    to.a_upper = from.a_upper;
  } else {
    to.a_lower.setZero();
    to.a_upper.setZero();
  }
}

const SoftTaskInfo& SoftTaskSolver::SolveImpl(const QpProblem& qp, const QpData* dqp) {
  info_ = SoftTaskInfo();
  Solver& scheme = Scheme();
  // (e is scheme's Info: with active_set the stages below overwrite it; read it first)
  const Info& e = dqp != nullptr ? scheme.Solve(qp, *dqp) : scheme.Solve(qp);
  Account(e);
  info_.status = e.status;
  info_.kkt_residual = e.kkt_residual;
  info_.status_name = ToString(e.status);
  x_ = scheme.x();
  xdot_ = scheme.xdot();
  info_.usable = e.status == Status::kSolved || e.status == Status::kInaccurate;
  // Infeasibility relaxes. The active-set method decides it exactly; the projection method and
  // the network cannot (an infeasible QP ends at their iteration cap), so for them a capped
  // solve is handed to the relaxation too, whose stage 1 (active set) then decides: a feasible
  // QP comes back as its exact solution (task residual ~0), an infeasible one relaxed. Bad
  // input, and a capped active-set solve, stay failures of the solve.
  const bool undecided = e.status == Status::kMaxIterations && scheme.method() != Method::kActiveSet;
  info_.capped = undecided;
  // The projection's per-tick budget (SoftTaskSettings::projection_max_iterations): a capped
  // tick is solved by the active-set method; relaxed only if that finds it infeasible.
  if (undecided && soft_.enabled && scheme.method() == Method::kProjection &&
      SolveExactly(qp, dqp)) {
    scheme.WarmStart(solver_.result());  // the next tick starts from this tick's optimum
    return info_;
  }
  if ((info_.status == Status::kInfeasible || undecided) && soft_.enabled) Relax(qp, dqp);
  if (undecided && info_.relaxed && scheme.method() == Method::kProjection)
    info_.status_name = kCappedRelaxedName;  // counted apart from certified-infeasible ticks
  // A capped solve: the next tick starts from this tick's answer, not from the capped iterate.
  if (undecided && info_.stage2_used) scheme.WarmStart(solver_.result());
  return info_;
}

// A capped projection solve: the same QP by the active-set method. Solved:
// its x (and xdot) is the tick's answer, status kCappedName; otherwise (infeasible) false.
bool SoftTaskSolver::SolveExactly(const QpProblem& qp, const QpData* dqp) {
  const Info& i = dqp != nullptr ? solver_.Solve(qp, *dqp) : solver_.Solve(qp);
  Account(i);
  if (i.status != Status::kSolved && i.status != Status::kInaccurate) return false;
  x_ = solver_.x();
  xdot_ = solver_.xdot();
  info_.usable = true;
  info_.kkt_residual = i.kkt_residual;
  info_.status_name = kCappedName;
  return true;
}

void SoftTaskSolver::Relax(const QpProblem& qp, const QpData* dqp) {
  // Stage 1: the best task approximation inside the box.
  const double eps = Epsilon(qp);
  info_.epsilon = eps;
  BuildTaskLeastSquares(qp, eps, qp1_);
  // Regularise toward the relaxation target x0: + eps s (1/2 (x - x0)'W(x - x0)) adds -eps s W x0.
  r1_.noalias() = qp.W * target_;
  qp1_.b -= (eps * TaskScale(qp)) * r1_;
  info_.inverted_bounds = CopyBox(qp, qp1_);
  CopyRows(qp, qp1_);
  const Info* i1 = nullptr;
  if (dqp != nullptr) {
    BuildTaskLeastSquaresDerivative(qp, *dqp, eps, dqp1_);
    CopyDerivativeRows(*dqp, dqp1_);
    i1 = &solver_.Solve(qp1_, dqp1_);
  } else {
    i1 = &solver_.Solve(qp1_);
  }
  Account(*i1);
  info_.stage1_status = i1->status;
  if (i1->status != Status::kSolved && i1->status != Status::kInaccurate) return;  // not usable
  const double kkt1 = i1->kkt_residual;  // (stage 2 reuses the solver: its Info is i1)
  // Clip into the (repaired) box so that stage 2 is feasible exactly, not up to the tolerance.
  x1_ = solver_.x().cwiseMax(qp1_.xi_lower).cwiseMin(qp1_.xi_upper);
  x1dot_ = solver_.xdot();

  // Stage 2: the scheme's objective among the x with J x = J x1.
  qp2_.W = qp.W;
  qp2_.b = qp.b;
  qp2_.J = qp.J;
  qp2_.d.noalias() = qp.J * x1_;
  CopyBox(qp, qp2_);
  CopyRows(qp, qp2_);
  const Info* i2 = nullptr;
  if (dqp != nullptr) {
    dqp2_.W = dqp->W;
    dqp2_.b = dqp->b;
    dqp2_.J = dqp->J;
    dqp2_.d.noalias() = dqp->J * x1_;
    dqp2_.d.noalias() += qp.J * x1dot_;
    dqp2_.xi_lower = dqp->xi_lower;
    dqp2_.xi_upper = dqp->xi_upper;
    CopyDerivativeRows(*dqp, dqp2_);
    solver_.set_max_iterations(stage2_cap_);
    i2 = &solver_.Solve(qp2_, dqp2_);
  } else {
    solver_.set_max_iterations(stage2_cap_);
    i2 = &solver_.Solve(qp2_);
  }
  solver_.set_max_iterations(full_cap_);  // (Info and x stay the solver's until its next Solve)
  Account(*i2);
  info_.stage2_status = i2->status;
  info_.stage2_used = i2->status == Status::kSolved || i2->status == Status::kInaccurate;
  if (info_.stage2_used) {
    x_ = solver_.x().cwiseMax(qp2_.xi_lower).cwiseMin(qp2_.xi_upper);
    // With fewer than m free joints stage 2's sensitivity is undefined (the solver returns 0).
    xdot_ = (n_ - i2->active_bounds >= m_) ? solver_.xdot() : x1dot_;
    info_.kkt_residual = i2->kkt_residual;
  } else {
    x_ = x1_;
    xdot_ = x1dot_;
    info_.kkt_residual = kkt1;
  }
  r_.noalias() = qp.J * x_;
  r_ -= qp.d;
  info_.task_residual = r_.norm();
  info_.relaxed = true;
  info_.usable = true;
  info_.status_name = kTaskRelaxedName;
}

}  // namespace lvi::qp
