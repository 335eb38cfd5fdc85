#include "controller/control/target.h"

#include <algorithm>
#include <cmath>
#include <limits>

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

StopMaxCurve::StopMaxCurve(const Eigen::Vector3d& b, const Eigen::Vector3d& c, int k)
    : bb_(b.squaredNorm()), bc_(b.dot(c)), cc_(c.squaredNorm()), k_(k) {
  // d/ds log f = 0: -(1 + k) cc s^2 + (cc - (1 + 2k) bc) s + (bc - k bb) = 0.
  const double qa = -(1.0 + k) * cc_, qb = cc_ - (1.0 + 2.0 * k) * bc_, qc = bc_ - k * bb_;
  const auto add = [&](double s) {
    if (s < 1.0) {  // s > s0 is asked in Max; NaN fails both
      root_[roots_] = s;
      value_[roots_] = F(s);
      ++roots_;
    }
  };
  if (qa != 0.0) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc >= 0.0) {
      const double r = std::sqrt(disc);
      add((-qb + r) / (2.0 * qa));
      add((-qb - r) / (2.0 * qa));
    }
  } else if (qb != 0.0) {
    add(-qc / qb);
  }
}

double StopMaxCurve::F(double s) const {
  const double g = std::max(bb_ + s * (2.0 * bc_ + s * cc_), 0.0);
  const double damp = k_ == 1 ? 1.0 - s : (1.0 - s) * (1.0 - s);
  return damp * std::sqrt(g);
}

double StopMaxCurve::Max(double s0) const {
  double m = F(s0);  // F(1) = 0
  for (int i = 0; i < roots_; ++i) {
    if (root_[i] > s0) m = std::max(m, value_[i]);
  }
  return m;
}

double BlendStopMax(const Eigen::Vector3d& b, const Eigen::Vector3d& c, int k, double s0) {
  return StopMaxCurve(b, c, k).Max(s0);
}

namespace {

constexpr int kStopTries = 40;      // T_b = T_min * 1.2^k, k < kStopTries
constexpr int kDelaySteps = 8;      // delay in {0, T_b / 8, ..., T_b}
constexpr double kLimitSlack = 1e-12;  // relative: a start exactly at a limit keeps it

}  // namespace

Blend Blend::Make(const Eigen::Vector3d& offset, const Eigen::Vector3d& vc,
                  const Eigen::Vector3d& ac, double V, double A) {
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  Blend b;
  b.have_stop = vc.squaredNorm() > 0.0 || ac.squaredNorm() > 0.0;
  double T = 0.0;
  Eigen::Vector3d w = zero;
  if (b.have_stop) {  // the shortest T_b keeping both limits (else the nearest to it)
    const double vmax = std::max(V, vc.norm());
    double t_try = std::max(0.1, vc.norm() / A), best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < kStopTries; ++k, t_try *= 1.2) {
      const Eigen::Vector3d w_try = 2.0 * vc + t_try * ac;
      const double excess = std::max(BlendStopMax(ac, (-3.0 / t_try) * w_try, 1, 0.0) / A,
                                     BlendStopMax(vc, w_try, 2, 0.0) / vmax);
      if (excess < best) {
        best = excess;
        T = t_try;
      }
      if (excess <= 1.0 + kLimitSlack) break;
    }
    w = 2.0 * vc + T * ac;
    b.stop_offset = 0.5 * T * vc + (T * T / 12.0) * ac;
    b.stop = QuinticSegment::Make(0.0, T, zero, vc, ac, b.stop_offset, zero, zero);
    b.stop_end = T;
  }
  const Eigen::Vector3d line = offset - b.stop_offset;
  const double L = line.norm();
  b.unit = L > 0.0 ? Eigen::Vector3d(line / L) : zero;
  b.line = RampProfile::Fastest(L, V, A);
  b.delay = T;
  b.end = T + b.line.end_time();
  const int steps = b.have_stop ? kDelaySteps : 0;
  // The stop's |a| and |v| after s0, for every s0 below: one curve each (BlendStopMax's roots
  // found once). A line with less than (V, A) is no faster than b.line at (V, A): once delay +
  // that line's time reaches the best end, no later start can beat it.
  const StopMaxCurve stop_a(ac, (-3.0 / T) * w, 1), stop_v(vc, w, 2);
  const double full_time = b.line.end_time();
  for (int k = 0; k < steps; ++k) {  // an earlier line start within what the stop leaves
    const double s0 = static_cast<double>(k) / kDelaySteps, delay = s0 * T;
    if (delay + full_time >= b.end) break;
    const double a_s = stop_a.Max(s0), v_s = stop_v.Max(s0);
    if (!(a_s < A && v_s < V)) continue;
    RampProfile l = RampProfile::Fastest(L, V, A - a_s);
    double sg = 1.0, sd = 0.0, sdd = 0.0;  // the line's speed at the overlap's end: rate sigma
    if (L > 0.0) Smoothstep5((T - delay) / l.ramp, sg, sd, sdd);
    if (v_s + l.rate * sg > V) l = RampProfile::Fastest(L, V - v_s, A - a_s);
    const double end = std::max(T, delay + l.end_time());
    if (end < b.end) {
      b.end = end;
      b.delay = delay;
      b.line = l;
    }
  }
  return b;
}

void Blend::Eval(double tau, Eigen::Vector3d& x, Eigen::Vector3d& xd, Eigen::Vector3d& xdd) const {
  x.setZero();
  xd.setZero();
  xdd.setZero();
  if (have_stop) stop.Eval(tau, x, xd, xdd);
  double l = 0.0, ld = 0.0, ldd = 0.0;
  line.Eval(tau - delay, l, ld, ldd);
  x += l * unit;
  xd += ld * unit;
  xdd += ldd * unit;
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
  rest_ = goal_;
  rest_R_ = goal_R_;
  return from_measured;
}

void TargetPlanner::Drop(double t, const FrameState& measured) {
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const auto stop = [](const Eigen::Vector3d& v, double V, double A) {
    const Blend to_start = Blend::Make(Eigen::Vector3d::Zero(), v, Eigen::Vector3d::Zero(), V, A);
    return Blend::Make(to_start.stop_offset, v, Eigen::Vector3d::Zero(), V, A);  // no line
  };
  double end_p = 0.0, end_o = 0.0;
  pos_ = Blend::Make(zero, zero, zero, defaults_.max_speed, defaults_.max_acceleration);  // none
  rest_ = base_;  // an orientation task holds its position reference
  if (plan_position_) {
    pos_ = stop(measured.v, defaults_.max_speed, defaults_.max_acceleration);
    base_ = measured.p;
    rest_ = measured.p + pos_.stop_offset;
    end_p = pos_.end;
  }
  if (plan_orientation_) {  // a position task keeps its held orientation base_R_
    rot_ = stop(measured.w, defaults_.max_angular_speed, defaults_.max_angular_acceleration);
    base_R_ = measured.R;
    rest_R_ = ExpSO3(rot_.stop_offset) * measured.R;
    end_o = rot_.end;
  }
  t0_ = t;
  duration_ = std::max(end_p, end_o);
  state_ = TargetState::kGivenUp;
}

void TargetPlanner::PlanPosition(const Target& target, const Eigen::Vector3d& pc,
                                 const Eigen::Vector3d& vc, const Eigen::Vector3d& ac, double& end) {
  const double V = target.max_speed > 0.0 ? target.max_speed : defaults_.max_speed;
  const double A = target.max_acceleration > 0.0 ? target.max_acceleration : defaults_.max_acceleration;
  pos_ = Blend::Make(target.position - pc, vc, ac, V, A);
  end = pos_.end;
  base_ = pc;
  goal_ = target.position;
}

namespace {

// Bound of |(d/dt J_l(phi)) phi'| / |phi'|^2 for |phi| <= th (header; |a_r| <= 1/12,
// |b_r| <= 1/60, b <= 1/6 for every angle).
double RateTermBound(double th) { return th * th / 12.0 + th * th * th / 60.0 + th / 6.0; }

// A bound of |phi| over the blend: the stop's path length plus the line's.
double PhiBound(const Blend& b, double vmax) {
  return (b.have_stop ? b.stop_end * vmax : 0.0) + b.line.total;
}

}  // namespace

void TargetPlanner::PlanOrientation(const Target& target, const OrientationReference& cur,
                                    double& end) {
  const double V = defaults_.max_angular_speed, A = defaults_.max_angular_acceleration;
  if (target.has_rotation) goal_R_ = ExpSO3(target.rotation);
  const Eigen::Vector3d offset = LogSO3(goal_R_ * cur.R.transpose());
  // phi'(0) = w_c, phi''(0) = wd_c at phi = 0 (J_l(0) = I, its rate 0). From rest phi and phi'
  // stay parallel and the rate term vanishes; else plan with A - K (header).
  rot_ = Blend::Make(offset, cur.w, cur.wd, V, A);
  if (rot_.have_stop) {
    const double vmax = std::max(V, cur.w.norm());
    double A_used = A;
    for (int i = 0; i < 4; ++i) {
      const double K = RateTermBound(PhiBound(rot_, vmax)) * vmax * vmax;
      if (A - K >= A_used) break;  // |wd| <= (A - K) + K at most: kept
      A_used = std::max(A - K, 0.25 * A);
      rot_ = Blend::Make(offset, cur.w, cur.wd, V, A_used);
    }
  }
  end = rot_.end;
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
    ref.r = rest_;
    rot.R = plan_orientation_ ? rest_R_ : base_R_;
    return;
  }
  Eigen::Vector3d x, xd, xdd;
  pos_.Eval(tau, x, xd, xdd);
  ref.r = base_ + x;
  ref.rd = xd;
  ref.rdd = xdd;
  rot.R = base_R_;
  if (!plan_orientation_) return;
  rot_.Eval(tau, x, xd, xdd);
  rot.R = ExpSO3(x) * base_R_;
  ExpCoordinateRates(x, xd, xdd, rot.w, rot.wd);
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
