#include "controller/control/target.h"

#include <algorithm>
#include <cmath>

namespace lvi::control {

const char* ToString(TargetState s) {
  switch (s) {
    case TargetState::kNone: return "none";
    case TargetState::kMoving: return "moving";
    case TargetState::kReached: return "reached";
    case TargetState::kGivenUp: return "given_up";
  }
  return "unknown";
}

const char* ToString(TargetReject r) {
  switch (r) {
    case TargetReject::kNone: return "none";
    case TargetReject::kNonFinite: return "non_finite";
    case TargetReject::kBadLimit: return "bad_limit";
    case TargetReject::kUnknownFrame: return "unknown_frame";
    case TargetReject::kOutOfOrder: return "out_of_order";
    case TargetReject::kNotTargets: return "not_targets";
    case TargetReject::kRotation: return "rotation";
    case TargetReject::kCount: break;
  }
  return "unknown";
}

TargetPlanner::TargetPlanner(const Eigen::Vector3d& start, const TargetDefaults& defaults)
    : defaults_(defaults), base_(start), goal_(start) {}

bool TargetPlanner::Plan(const Target& target, double t, const Eigen::Vector3d& p,
                         const Eigen::Vector3d& v) {
  TaskReference cur;
  At(t, cur);
  Eigen::Vector3d pc = cur.r, vc = cur.rd, ac = cur.rdd;
  const bool from_measured = (p - pc).norm() > kReplanFromMeasuredM;
  if (from_measured) {  // far from the reference: start from the arm
    pc = p;
    vc = v;
    ac.setZero();
  }
  const double V = target.max_speed > 0.0 ? target.max_speed : defaults_.max_speed;
  const double A = target.max_acceleration > 0.0 ? target.max_acceleration : defaults_.max_acceleration;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  have_stop_ = vc.squaredNorm() > 0.0 || ac.squaredNorm() > 0.0;
  double Tb = 0.0;
  Eigen::Vector3d d = zero;
  if (have_stop_) {
    Tb = std::max(1.875 * vc.norm() / A, 0.1);
    d = 0.5 * Tb * vc;
    stop_ = QuinticSegment::Make(0.0, Tb, zero, vc, ac, d, zero, zero);
  }
  const Eigen::Vector3d line = target.position - pc - d;
  const double L = line.norm();
  unit_ = L > 0.0 ? Eigen::Vector3d(line / L) : zero;
  line_ = RampProfile::Fastest(L, V, A);
  t0_ = t;
  duration_ = std::max(Tb, line_.end_time());
  base_ = pc;
  goal_ = target.position;
  seq_ = target.seq;
  state_ = TargetState::kMoving;
  reached_after_ = 0.0;
  return from_measured;
}

void TargetPlanner::At(double t, TaskReference& ref) const {
  ref = TaskReference();
  const double tau = std::isfinite(t) ? t - t0_ : 0.0;
  if (state_ == TargetState::kNone) {
    ref.r = base_;
    return;
  }
  if (tau >= duration_) {
    ref.r = goal_;
    return;
  }
  ref.r = base_;
  if (have_stop_) {
    Eigen::Vector3d p, v, a;
    stop_.Eval(tau, p, v, a);
    ref.r += p;
    ref.rd = v;
    ref.rdd = a;
  }
  double x = 0.0, xd = 0.0, xdd = 0.0;
  line_.Eval(tau, x, xd, xdd);
  ref.r += x * unit_;
  ref.rd += xd * unit_;
  ref.rdd += xdd * unit_;
}

TargetState TargetPlanner::Update(double t, const Eigen::Vector3d& p) {
  if (state_ != TargetState::kMoving || !(t >= plan_end())) return state_;
  if ((p - goal_).norm() <= defaults_.tolerance) {
    state_ = TargetState::kReached;
    reached_after_ = t - t0_;
  } else if (t >= plan_end() + defaults_.give_up_after) {
    state_ = TargetState::kGivenUp;
  }
  return state_;
}

}  // namespace lvi::control
