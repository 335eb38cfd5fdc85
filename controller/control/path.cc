#include "controller/control/path.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace lvi::control {
namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;

[[noreturn]] void Fail(const std::string& what) { throw std::invalid_argument(what); }

void RequireRotation(const Eigen::Matrix3d& R, const char* what) {
  if (!R.allFinite() || !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-9) ||
      !(R.determinant() > 0.0)) {
    Fail(std::string(what) + " must be a finite rotation matrix");
  }
}
}  // namespace

void Smoothstep5(double x, double& s, double& sd, double& sdd) {
  x = std::clamp(x, 0.0, 1.0);
  const double x2 = x * x;
  s = x2 * x * (10.0 + x * (-15.0 + 6.0 * x));
  sd = 30.0 * x2 * (1.0 - x) * (1.0 - x);
  sdd = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x);
}

QuinticSegment QuinticSegment::Make(double t0, double T, const Eigen::Vector3d& p0,
                                    const Eigen::Vector3d& v0, const Eigen::Vector3d& a0,
                                    const Eigen::Vector3d& p1, const Eigen::Vector3d& v1,
                                    const Eigen::Vector3d& a1) {
  QuinticSegment q;
  q.t0 = t0;
  q.T = T;
  const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
  const Eigen::Vector3d dp = p1 - p0;
  q.c[0] = p0;
  q.c[1] = v0;
  q.c[2] = 0.5 * a0;
  q.c[3] = (20.0 * dp - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T2) / (2.0 * T3);
  q.c[4] = (-30.0 * dp + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T4);
  q.c[5] = (12.0 * dp - 6.0 * (v1 + v0) * T + (a1 - a0) * T2) / (2.0 * T5);
  return q;
}

void QuinticSegment::Eval(double tau, Eigen::Vector3d& p, Eigen::Vector3d& v,
                          Eigen::Vector3d& a) const {
  const double s = std::clamp(tau, 0.0, T);
  p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
  v = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
  a = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
}

WaypointPath::WaypointPath(const Eigen::Vector3d& start, const Eigen::Matrix3d& start_R,
                           const WaypointSpec& spec) {
  if (!start.allFinite()) Fail("waypoints: the start position must be finite");
  RequireRotation(start_R, "waypoints: the start orientation");
  const size_t N = spec.points.size();
  if (N == 0) Fail("waypoints: expected at least one point");
  if (spec.times.size() != N) {
    Fail("waypoints: expected one time per point (" + std::to_string(N) + "), got " +
         std::to_string(spec.times.size()));
  }
  if (!spec.rotations.empty() && spec.rotations.size() != N) {
    Fail("waypoints: expected one rotation per point (" + std::to_string(N) + "), got " +
         std::to_string(spec.rotations.size()));
  }
  times_.push_back(0.0);
  points_.push_back(start);
  rotations_.push_back(start_R);
  for (size_t k = 0; k < N; ++k) {
    const double t = spec.times[k];
    if (!std::isfinite(t) || !(t > times_.back())) {
      std::ostringstream os;
      os << "waypoints: times must be finite, > 0 and strictly increasing; times[" << k << "] = " << t;
      Fail(os.str());
    }
    if (!spec.points[k].allFinite()) Fail("waypoints: points[" + std::to_string(k) + "] is not finite");
    times_.push_back(t);
    points_.push_back(spec.points[k]);
    if (spec.rotations.empty()) {
      rotations_.push_back(start_R);
    } else {
      if (!spec.rotations[k].allFinite()) {
        Fail("waypoints: rotations[" + std::to_string(k) + "] is not finite");
      }
      rotations_.push_back(ExpSO3(spec.rotations[k]));
    }
  }
  // Inner velocities (header); zero at both ends.
  velocities_.assign(N + 1, Eigen::Vector3d::Zero());
  for (size_t k = 1; k < N; ++k) {
    const double h0 = times_[k] - times_[k - 1], h1 = times_[k + 1] - times_[k];
    const Eigen::Vector3d m0 = (points_[k] - points_[k - 1]) / h0;
    const Eigen::Vector3d m1 = (points_[k + 1] - points_[k]) / h1;
    for (int i = 0; i < 3; ++i) {
      velocities_[k][i] = m0[i] * m1[i] > 0.0 ? (h1 * m0[i] + h0 * m1[i]) / (h0 + h1) : 0.0;
    }
  }
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < N; ++k) {
    segments_.push_back(QuinticSegment::Make(times_[k], times_[k + 1] - times_[k], points_[k],
                                             velocities_[k], zero, points_[k + 1],
                                             velocities_[k + 1], zero));
    const Eigen::Vector3d w = LogSO3(rotations_[k + 1] * rotations_[k].transpose());
    const double angle = w.norm();
    angles_.push_back(angle);
    axes_.push_back(angle > 0.0 ? Eigen::Vector3d(w / angle) : zero);
  }
}

void WaypointPath::At(double t, TaskReference& pos, OrientationReference& rot) const {
  pos = TaskReference();
  rot = OrientationReference();
  if (segments_.empty()) return;
  if (!std::isfinite(t) || t <= 0.0) {
    pos.r = points_.front();
    rot.R = rotations_.front();
    return;
  }
  if (t >= times_.back()) {
    pos.r = points_.back();
    rot.R = rotations_.back();
    return;
  }
  // The segment holding t: the last knot <= t (few knots: a linear scan costs less than it reads).
  size_t k = 0;
  while (k + 1 < segments_.size() && t >= times_[k + 1]) ++k;
  const QuinticSegment& seg = segments_[k];
  seg.Eval(t - seg.t0, pos.r, pos.rd, pos.rdd);
  double s = 0.0, sd = 0.0, sdd = 0.0;
  Smoothstep5((t - seg.t0) / seg.T, s, sd, sdd);
  const double phi = angles_[k] * s;
  rot.R = phi > 0.0 ? Eigen::Matrix3d(ExpSO3(axes_[k] * phi) * rotations_[k]) : rotations_[k];
  rot.w = axes_[k] * (angles_[k] * sd / seg.T);
  rot.wd = axes_[k] * (angles_[k] * sdd / (seg.T * seg.T));
}

CirclePath::CirclePath(const Eigen::Vector3d& start, const Eigen::Matrix3d& start_R,
                       const CircleSpec& spec)
    : R0_(start_R) {
  if (!start.allFinite()) Fail("circle: the start position must be finite");
  RequireRotation(start_R, "circle: the start orientation");
  if (!spec.center.allFinite()) Fail("circle: center must be finite");
  const double nn = spec.normal.norm();
  if (!std::isfinite(nn) || nn < 1e-9) Fail("circle: normal must be a finite non-zero vector");
  if (!std::isfinite(spec.turns) || spec.turns <= 0.0) Fail("circle: turns must be > 0");
  if (!std::isfinite(spec.period) || spec.period <= 0.0) Fail("circle: period must be > 0 s");
  if (!std::isfinite(spec.ramp) || spec.ramp <= 0.0 || spec.ramp > spec.turns * spec.period) {
    std::ostringstream os;
    os << "circle: ramp must be in (0, turns * period] = (0, " << spec.turns * spec.period
       << "] s, got " << spec.ramp;
    Fail(os.str());
  }
  const Eigen::Vector3d n = spec.normal / nn;
  center_ = spec.center + ((start - spec.center).dot(n)) * n;
  const Eigen::Vector3d r = start - center_;
  radius_ = r.norm();
  if (!(radius_ > 1e-6)) Fail("circle: the start point is on the axis (radius < 1e-6 m)");
  e1_ = r / radius_;
  e2_ = n.cross(e1_);
  angle_.rate = kTwoPi / spec.period;
  angle_.ramp = spec.ramp;
  angle_.total = kTwoPi * spec.turns;
}

void RampProfile::Eval(double t, double& x, double& xd, double& xdd) const {
  x = xd = xdd = 0.0;
  if (!(total > 0.0) || !std::isfinite(t) || t <= 0.0) return;
  const double end = end_time();
  if (t >= end) {
    x = total;
    return;
  }
  // Speed-up over [0, ramp]: xd = rate sigma(u), x = rate ramp (u^6 - 3 u^5 + 2.5 u^4).
  const auto up = [this](double tau, double& a, double& ad, double& add) {
    const double u = tau / ramp;
    double s = 0.0, sd = 0.0, sdd = 0.0;
    Smoothstep5(u, s, sd, sdd);
    const double u4 = u * u * u * u;
    a = rate * ramp * u4 * (2.5 + u * (-3.0 + u));
    ad = rate * s;
    add = rate * sd / ramp;
  };
  if (t < ramp) {
    up(t, x, xd, xdd);
  } else if (t <= end - ramp) {
    x = rate * (0.5 * ramp + (t - ramp));
    xd = rate;
  } else {
    up(end - t, x, xd, xdd);
    x = total - x;
    xdd = -xdd;
  }
}

RampProfile RampProfile::Fastest(double total, double max_rate, double max_accel) {
  constexpr double kPeak = 1.875;  // max sigma' = 30 / 16
  RampProfile p;
  p.total = total > 0.0 ? total : 0.0;
  p.rate = max_rate;
  p.ramp = kPeak * max_rate / max_accel;
  if (p.total < p.rate * p.ramp) {  // no room to cruise: total = rate * ramp = kPeak rate^2 / a
    p.rate = std::sqrt(p.total * max_accel / kPeak);
    p.ramp = p.rate > 0.0 ? kPeak * p.rate / max_accel : 1.0;
    if (!(p.rate > 0.0)) p.rate = 1.0;
  }
  return p;
}

void CirclePath::Angle(double t, double& th, double& thd, double& thdd) const {
  angle_.Eval(t, th, thd, thdd);
}

void CirclePath::At(double t, TaskReference& pos, OrientationReference& rot) const {
  pos = TaskReference();
  rot = OrientationReference();
  rot.R = R0_;
  double th = 0.0, thd = 0.0, thdd = 0.0;
  Angle(t, th, thd, thdd);
  const double c = std::cos(th), s = std::sin(th);
  const Eigen::Vector3d radial = c * e1_ + s * e2_;
  const Eigen::Vector3d tangent = -s * e1_ + c * e2_;
  pos.r = center_ + radius_ * radial;
  pos.rd = (radius_ * thd) * tangent;
  pos.rdd = (radius_ * thdd) * tangent - (radius_ * thd * thd) * radial;
}

}  // namespace lvi::control
