#pragma once
// Task references beyond one straight line: a waypoint path and a circle (scenario tables
// [waypoints] and [circle], docs/CONTROLLER.md). Both start at the frame's pose at q0 at t = 0,
// at rest, and end at rest; velocity and acceleration are analytic (never differenced).
//
// Waypoints (WaypointPath): positions p_0 = start, p_1..p_N at times 0 = t_0 < t_1 < ... < t_N.
//   Each segment k is the quintic with p, v, a given at both ends, so position, velocity and
//   acceleration are continuous at every join (C^2) by construction. v = a = 0 at t_0 and t_N;
//   at an inner point v_k, per axis, is the interval-weighted mean of the two neighbouring chord
//   slopes, (dt_k m_{k-1} + dt_{k-1} m_k) / (dt_{k-1} + dt_k) with m_k = (p_{k+1} - p_k) / dt_k,
//   and 0 where the two slopes differ in sign (the path turns back on that axis: no overshoot);
//   a_k = 0. Why this and not a spline: each segment depends on its neighbours only, no linear
//   system, closed-form derivatives, and the inner-point choice is the one of the issue.
//   Rotations (orientation and pose tasks): R_0 = the frame's orientation at q0, R_k =
//   Exp(rotations[k-1]) (base frame); segment k turns about the fixed axis of Log(R_{k+1} R_k^T)
//   with the rest-to-rest quintic 10 s^3 - 15 s^4 + 6 s^5, so R is C^2 on SO(3) with w = 0 at
//   every waypoint (the orientation pauses at inner points; the position does not).
//
// Circle (CirclePath): the plane through the start point p0 with unit normal n; the centre c'
//   is `center` projected into that plane, the radius R = |p0 - c'| (> 1e-6 m). The angle
//   theta(t) about n (right-handed) runs from 0 to 2 pi turns: it speeds up from rest over `ramp`
//   s with the angular rate w_c sigma(t / ramp), sigma(x) = 10 x^3 - 15 x^4 + 6 x^5 (so the
//   angular acceleration is continuous and zero at both ends of the ramp), cruises at
//   w_c = 2 pi / period, and slows down symmetrically; it is at rest from
//   end_time = turns * period + ramp on. Orientation: the start orientation held.
//
// Evaluation (At) allocates nothing and never throws; t <= 0 gives the start, t >= end_time the
// end, both at rest; a non-finite t gives the start.
// Errors: the constructors throw std::invalid_argument with a one-line message on bad input
// (non-finite numbers, times not strictly increasing, too few points, a zero radius, ...).
#include <vector>

#include <Eigen/Core>

#include "controller/control/task.h"

namespace lvi::control {

// [waypoints] as read from a scenario (m, s, rad; base frame).
struct WaypointSpec {
  std::vector<Eigen::Vector3d> points;     // >= 1
  std::vector<double> times;               // one per point, s from the start, strictly increasing, > 0
  std::vector<Eigen::Vector3d> rotations;  // empty, or one rotation vector per point
};

// [circle] as read from a scenario.
struct CircleSpec {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // m, base frame (projected into the plane)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); // the plane's normal, the rotation axis
  double turns = 1.0;   // > 0
  double period = 1.0;  // s per turn at cruise speed, > 0
  double ramp = 1.0;    // s to speed up (and to slow down), in (0, turns * period]
};

// One quintic segment r(tau) = sum c_i tau^i on [0, T].
struct QuinticSegment {
  double t0 = 0.0, T = 1.0;
  Eigen::Vector3d c[6];
  // Boundary values (position, velocity, acceleration) at both ends.
  static QuinticSegment Make(double t0, double T, const Eigen::Vector3d& p0,
                             const Eigen::Vector3d& v0, const Eigen::Vector3d& a0,
                             const Eigen::Vector3d& p1, const Eigen::Vector3d& v1,
                             const Eigen::Vector3d& a1);
  // tau in [0, T] (clamped).
  void Eval(double tau, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a) const;
};

class WaypointPath {
 public:
  WaypointPath() = default;
  // start_R: the frame's orientation at q0. spec.rotations empty: the orientation is held.
  WaypointPath(const Eigen::Vector3d& start, const Eigen::Matrix3d& start_R, const WaypointSpec& spec);
  void At(double t, TaskReference& pos, OrientationReference& rot) const;
  double end_time() const { return times_.empty() ? 0.0 : times_.back(); }
  // The path's knots: 0 = knot_times()[0] < ... ; knot_positions()[k] at knot_times()[k].
  const std::vector<double>& knot_times() const { return times_; }
  const std::vector<Eigen::Vector3d>& knot_positions() const { return points_; }
  const std::vector<Eigen::Vector3d>& knot_velocities() const { return velocities_; }
  const std::vector<Eigen::Matrix3d>& knot_rotations() const { return rotations_; }

 private:
  std::vector<double> times_;              // N + 1, times_[0] = 0
  std::vector<Eigen::Vector3d> points_;    // N + 1
  std::vector<Eigen::Vector3d> velocities_;
  std::vector<QuinticSegment> segments_;   // N
  std::vector<Eigen::Matrix3d> rotations_; // N + 1 (all start_R when no rotations)
  std::vector<Eigen::Vector3d> axes_;      // N, unit (zero for no turn)
  std::vector<double> angles_;             // N, rad
};

// A rest-to-rest scalar profile with smooth ramps: the rate speeds up from 0 to `rate` over
// `ramp` s as rate * sigma(t / ramp) (sigma = Smoothstep5; the acceleration is continuous and
// zero at both ends of the ramp, its peak 1.875 rate / ramp), cruises, and slows down
// symmetrically, covering `total` (> 0) in end_time = total / rate + ramp. total >= rate * ramp
// is required (else no cruise phase fits). The circle's angle and a target's path coordinate.
struct RampProfile {
  double rate = 1.0, ramp = 1.0, total = 0.0;
  double end_time() const { return total > 0.0 ? total / rate + ramp : 0.0; }
  // The value and its first two derivatives at t (t <= 0: 0; t >= end_time: total; at rest).
  void Eval(double t, double& x, double& xd, double& xdd) const;
  // The fastest profile covering `total` with a rate <= max_rate and an acceleration <=
  // max_accel (peak 1.875 rate / ramp): cruise at max_rate when the distance allows, else a
  // lower peak with no cruise. total = 0 gives end_time 0.
  static RampProfile Fastest(double total, double max_rate, double max_accel);
};

class CirclePath {
 public:
  CirclePath() = default;
  CirclePath(const Eigen::Vector3d& start, const Eigen::Matrix3d& start_R, const CircleSpec& spec);
  void At(double t, TaskReference& pos, OrientationReference& rot) const;
  double end_time() const { return angle_.end_time(); }
  const Eigen::Vector3d& center() const { return center_; }  // c', in the plane
  double radius() const { return radius_; }
  // theta and its derivatives at t (rad, rad/s, rad/s^2).
  void Angle(double t, double& th, double& thd, double& thdd) const;

 private:
  Eigen::Vector3d center_ = Eigen::Vector3d::Zero(), e1_ = Eigen::Vector3d::UnitX(),
                  e2_ = Eigen::Vector3d::UnitY();
  Eigen::Matrix3d R0_ = Eigen::Matrix3d::Identity();
  double radius_ = 0.0;
  RampProfile angle_;
};

// The rest-to-rest quintic smoothstep on [0, 1]: s = 10 x^3 - 15 x^4 + 6 x^5 and its first two
// derivatives in x (x clamped to [0, 1]).
void Smoothstep5(double x, double& s, double& sd, double& sdd);

}  // namespace lvi::control
