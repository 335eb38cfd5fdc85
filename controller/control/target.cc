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

void ExpCoordinateRates(const Eigen::Vector3d& phi, const Eigen::Vector3d& phid,
                        const Eigen::Vector3d& phidd, Eigen::Vector3d& w, Eigen::Vector3d& wd) {
  // J_l = I + a [phi]x + b [phi]x^2, a = (1 - cos th) / th^2, b = (th - sin th) / th^3;
  // d/dt J_l phi' = a_r (phi . phi') phi x phi' + b_r (phi . phi') phi x (phi x phi')
  //                 + b phi' x (phi x phi'),  a_r = a'(th) / th, b_r = b'(th) / th.
  const double th2 = phi.squaredNorm();
  const double th = std::sqrt(th2);
  double a = 0.0, b = 0.0, ar = 0.0, br = 0.0;
  if (th < 1e-2) {
    a = 0.5 - th2 / 24.0;
    b = 1.0 / 6.0 - th2 / 120.0;
    ar = -1.0 / 12.0 + th2 / 180.0;
    br = -1.0 / 60.0 + th2 / 1260.0;
  } else {
    const double s = std::sin(th), c = std::cos(th), th3 = th2 * th;
    a = (1.0 - c) / th2;
    b = (th - s) / th3;
    ar = s / th3 - 2.0 * (1.0 - c) / (th2 * th2);
    br = (1.0 - c) / (th2 * th2) - 3.0 * (th - s) / (th3 * th2);
  }
  const auto jl = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d {
    const Eigen::Vector3d px = phi.cross(x);
    return x + a * px + b * phi.cross(px);
  };
  w = jl(phid);
  const Eigen::Vector3d pxd = phi.cross(phid);
  const double dot = phi.dot(phid);
  wd = jl(phidd) + (ar * dot) * pxd + (br * dot) * phi.cross(pxd) + b * phid.cross(pxd);
}

TargetPlanner::TargetPlanner(const Eigen::Vector3d& start, const TargetDefaults& defaults)
    : defaults_(defaults), base_(start), goal_(start) {}

TargetPlanner::TargetPlanner(const Eigen::Vector3d& start, const Eigen::Matrix3d& start_R,
                             const TargetDefaults& defaults, TaskType type)
    : defaults_(defaults), base_(start), goal_(start),
      plan_position_(type != TaskType::kOrientation),
      plan_orientation_(type != TaskType::kPosition), base_R_(start_R), goal_R_(start_R) {}

bool TargetPlanner::Plan(const Target& target, double t, const Eigen::Vector3d& p,
                         const Eigen::Vector3d& v) {
  TaskReference cur;
  OrientationReference rot;
  At(t, cur, rot);
  FrameState m;
  m.p = p;
  m.v = v;
  m.R = rot.R;
  m.w = rot.w;
  return Plan(target, t, m);
}

bool TargetPlanner::Plan(const Target& target, double t, const FrameState& measured) {
  TaskReference cur;
  OrientationReference rot;
  At(t, cur, rot);
  Eigen::Vector3d pc = cur.r, vc = cur.rd, ac = cur.rdd;
  const bool from_measured =
      (plan_position_ && (measured.p - pc).norm() > kReplanFromMeasuredM) ||
      (plan_orientation_ && OrientationError(rot.R, measured.R).norm() > kReplanFromMeasuredRad);
  if (from_measured) {  // far from the reference: start from the arm
    pc = measured.p;
    vc = measured.v;
    ac.setZero();
    rot.R = measured.R;
    rot.w = measured.w;
    rot.wd.setZero();
  }
  double end_p = 0.0, end_o = 0.0;
  if (plan_position_) PlanPosition(target, pc, vc, ac, end_p);
  if (plan_orientation_) PlanOrientation(target, rot, end_o);
  t0_ = t;
  duration_ = std::max(end_p, end_o);
  seq_ = target.seq;
  state_ = TargetState::kMoving;
  reached_after_ = 0.0;
  return from_measured;
}

void TargetPlanner::PlanPosition(const Target& target, const Eigen::Vector3d& pc,
                                 const Eigen::Vector3d& vc, const Eigen::Vector3d& ac, double& end) {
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
  end = std::max(Tb, line_.end_time());
  base_ = pc;
  goal_ = target.position;
}

void TargetPlanner::PlanOrientation(const Target& target, const OrientationReference& cur,
                                    double& end) {
  const double V = defaults_.max_angular_speed, A = defaults_.max_angular_acceleration;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  if (target.has_rotation) goal_R_ = ExpSO3(target.rotation);
  have_stop_o_ = cur.w.squaredNorm() > 0.0 || cur.wd.squaredNorm() > 0.0;
  double Tb = 0.0;
  Eigen::Vector3d d = zero;
  if (have_stop_o_) {  // phi' = w_c, phi'' = wd_c at phi = 0 (J_l(0) = I, its rate 0)
    Tb = std::max(1.875 * cur.w.norm() / A, 0.1);
    d = 0.5 * Tb * cur.w;
    stop_o_ = QuinticSegment::Make(0.0, Tb, zero, cur.w, cur.wd, d, zero, zero);
  }
  const Eigen::Vector3d line = LogSO3(goal_R_ * cur.R.transpose()) - d;
  const double L = line.norm();
  unit_o_ = L > 0.0 ? Eigen::Vector3d(line / L) : zero;
  line_o_ = RampProfile::Fastest(L, V, A);
  end = std::max(Tb, line_o_.end_time());
  base_R_ = cur.R;
}

void TargetPlanner::At(double t, TaskReference& ref) const {
  OrientationReference rot;
  At(t, ref, rot);
}

void TargetPlanner::At(double t, TaskReference& ref, OrientationReference& rot) const {
  ref = TaskReference();
  rot = OrientationReference();
  const double tau = std::isfinite(t) ? t - t0_ : 0.0;
  if (state_ == TargetState::kNone) {
    ref.r = base_;
    rot.R = base_R_;
    return;
  }
  if (tau >= duration_) {
    ref.r = goal_;
    rot.R = plan_orientation_ ? goal_R_ : base_R_;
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
  rot.R = base_R_;
  if (!plan_orientation_) return;
  Eigen::Vector3d phi = Eigen::Vector3d::Zero(), phid = phi, phidd = phi;
  if (have_stop_o_) stop_o_.Eval(tau, phi, phid, phidd);
  line_o_.Eval(tau, x, xd, xdd);
  phi += x * unit_o_;
  phid += xd * unit_o_;
  phidd += xdd * unit_o_;
  rot.R = ExpSO3(phi) * base_R_;
  ExpCoordinateRates(phi, phid, phidd, rot.w, rot.wd);
}

TargetState TargetPlanner::Update(double t, const Eigen::Vector3d& p) {
  return Update(t, p, plan_orientation_ ? goal_R_ : base_R_);
}

TargetState TargetPlanner::Update(double t, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  if (state_ != TargetState::kMoving || !(t >= plan_end())) return state_;
  const bool at_p = !plan_position_ || (p - goal_).norm() <= defaults_.tolerance;
  const bool at_R =
      !plan_orientation_ || OrientationError(goal_R_, R).norm() <= defaults_.angle_tolerance;
  if (at_p && at_R) {
    state_ = TargetState::kReached;
    reached_after_ = t - t0_;
  } else if (t >= plan_end() + defaults_.give_up_after) {
    state_ = TargetState::kGivenUp;
  }
  return state_;
}

}  // namespace lvi::control
