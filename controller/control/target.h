#pragma once
// Streamed targets ([targets] in a scenario, docs/CONTROLLER.md): the reference holds the start
// position until a target arrives, then moves to it along a path planned here, at rest at the
// end; a new target replans from the current reference with position, velocity and
// acceleration continuous.
//
// The plan from the reference state (p_c, v_c, a_c) at the arrival time t_a to the target g,
// with the target's speed limit V and acceleration limit A (m/s, m/s^2), is a Blend: the sum of
//   a stop S(tau) over T_b: the velocity is the cubic Hermite from (v_c, a_c) to (0, 0),
//     v_S = (1 - s)^2 (v_c + s w), a_S = (1 - s) (a_c - 3 s w / T_b), w = 2 v_c + T_b a_c,
//     s = tau / T_b; it covers d = v_c T_b / 2 + a_c T_b^2 / 12. T_b is the shortest of
//     max(0.1, |v_c| / A) * 1.2^k (k < 40) with max |a_S| <= A and max |v_S| <= max(V, |v_c|)
//     (exact maxima: BlendStopMax); none: the one nearest to it (best effort, see below);
//     none at all when the reference is at rest;
//   a line L(tau - delay): from 0 to g - p_c - d along a straight line, RampProfile::Fastest with
//     the limits left by the stop over the overlap [delay, T_b]: A_l = A - max |a_S|, V_l = V -
//     max |v_S| there (V_l = V when the line's ramp-up speed on the overlap fits); delay in
//     {0, T_b / 8, ..., T_b}, the one that ends soonest.
// So |a| <= |a_S| + |a_L| <= A and |v| <= V by construction (triangle inequality), p, v and a are
// continuous at the switch (at tau = 0 the line is at rest with zero acceleration) and the plan
// ends at g at rest at max(T_b, delay + line end). From rest it is the line alone (as before). The
// limits cannot both be kept when the start is already beyond them (a plan from the measured
// state faster than V, |a_c| > A) or when a_c pushes a speed at V further (then T_b is the best
// effort and only the stop can exceed them). When the measured position is more than
// kReplanFromMeasuredM away from the reference (a target given up, a fallback), the plan starts
// from the measured position and velocity with a_c = 0 instead.
//
// Orientation (orientation and pose tasks): the same Blend in exponential coordinates about the
// orientation reference R_c at t_a: R(t_a + tau) = Exp(phi(tau)) R_c, phi = S_o + L_o from
// (0, w_c, wd_c) to Log(R_g R_c^T) with the limits V_o and A_o - K (V_o, A_o: [targets]
// max_angular_speed, max_angular_acceleration). Since |J_l| <= 1, |w| <= |phi'| <= V_o; K bounds
// the term (d/dt J_l) phi' of wd: K = (th^2 / 12 + th^3 / 60 + th / 6) max(V_o, |w_c|)^2 with th
// = T_b max(V_o, |w_c|) + |Log(R_g R_c^T) - d_o| bounding |phi| (the stop's path, the line's
// length), recomputed up to 4 times as the plan lengthens, so |wd| <= A_o by construction; K = 0
// from rest (phi and phi' parallel: the term vanishes); A_o - K is kept >= A_o / 4 (beyond that,
// the best effort). The angular velocity and acceleration are analytic: w = J_l(phi) phi', wd = J_l(phi) phi'' + (d/dt J_l(phi)) phi' (J_l the left Jacobian
// of SO(3)); at tau = 0 (phi = 0, J_l = I) they are w_c and wd_c: R, w, wd continuous. From rest
// the motion is a turn about the fixed axis of Log(R_g R_c^T) with |w| <= V_o and |wd| <= A_o.
// A target without a rotation keeps the orientation goal (the last target's rotation, or the
// start orientation). Position and orientation each follow their own timing; the plan ends at
// the later of the two. A position task plans no orientation (the controller rejects a rotation
// for it); an orientation task plans no position (the target's position is not used).
//
// Reached: the plan has ended and |p - g| <= tolerance (position and pose tasks) and
// |Log(R_g R^T)| <= angle_tolerance (orientation and pose tasks), p and R measured. Given up: not
// reached give_up_after s after the plan's end; the reference stays at the target (the soft task
// follows it as far as the limits allow) until the next target.
//
// Allocation-free after construction; never throws after construction.
#include <cstdint>

#include <Eigen/Core>

#include "controller/control/path.h"
#include "controller/control/task.h"

namespace lvi::control {

// [targets] defaults.
struct TargetDefaults {
  double max_speed = 0.1;         // m/s, > 0
  double max_acceleration = 0.5;  // m/s^2, > 0
  double tolerance = 1e-3;        // m, > 0: "reached"
  double give_up_after = 2.0;     // s, >= 0, after the plan's end
  double max_angular_speed = 0.5;         // rad/s, > 0
  double max_angular_acceleration = 2.0;  // rad/s^2, > 0
  double angle_tolerance = 1e-3;          // rad, > 0: "reached" (orientation and pose tasks)
};

enum class TargetState : int8_t { kNone = 0, kMoving = 1, kReached = 2, kGivenUp = 3 };
const char* ToString(TargetState s);  // "none", "moving", "reached", "given_up"

// Why a target was not acted on.
enum class TargetReject : int {
  kNone = 0,
  kNonFinite,     // position, rotation, speed or acceleration not finite
  kBadLimit,      // max_speed or max_acceleration < 0 (0 = the scenario's default)
  kUnknownFrame,  // not the task's frame
  kOutOfOrder,    // seq not greater than the last accepted one (a replay or reordering)
  kNotTargets,    // the scenario has no [targets] table
  kRotation,      // a rotation for a position task (its orientation is not controlled)
  kCount
};
// "none", "non_finite", "bad_limit", "unknown_frame", "out_of_order", "not_targets", "rotation"
const char* ToString(TargetReject r);

// A target as it arrives (one message).
struct Target {
  int64_t seq = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, base frame
  bool has_rotation = false;
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();  // rad, rotation vector
  double max_speed = 0.0;         // m/s, 0 = default
  double max_acceleration = 0.0;  // m/s^2, 0 = default
};

inline constexpr double kReplanFromMeasuredM = 1e-3;
inline constexpr double kReplanFromMeasuredRad = 1e-2;

// The measured state of the task frame: position (m), linear velocity J_v qd (m/s), orientation,
// angular velocity J_w qd (rad/s); base frame.
struct FrameState {
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
};

// The header's plan in one space (position, m; or exponential coordinates, rad): from (0, v_c,
// a_c) to `offset` at rest with |v| <= V, |a| <= A (see the header for when they cannot be kept).
struct Blend {
  bool have_stop = false;
  QuinticSegment stop;   // the stop S over [0, T_b] (its velocity is the cubic Hermite)
  double stop_end = 0.0;  // T_b, s
  double delay = 0.0;    // the line starts at tau = delay, s
  RampProfile line;
  Eigen::Vector3d unit = Eigen::Vector3d::Zero();  // the line's direction
  Eigen::Vector3d stop_offset = Eigen::Vector3d::Zero();  // d
  double end = 0.0;      // s: at offset, at rest
  static Blend Make(const Eigen::Vector3d& offset, const Eigen::Vector3d& vc,
                    const Eigen::Vector3d& ac, double V, double A);
  void Eval(double tau, Eigen::Vector3d& x, Eigen::Vector3d& xd, Eigen::Vector3d& xdd) const;
};

// max over s in [s0, 1] of (1 - s)^k |b + s c| (k = 1 or 2; s0 in [0, 1]): the end points and the
// stationary points (roots of a quadratic). The stop's speed: k = 2, b = v_c, c = w; its
// acceleration: k = 1, b = a_c, c = -3 w / T_b. Exact up to rounding; allocation-free.
double BlendStopMax(const Eigen::Vector3d& b, const Eigen::Vector3d& c, int k, double s0);

// The same maximum for one (b, c, k) and many s0: the stationary points and their values are
// found once, so Max(s0) costs one evaluation. Max(s0) == BlendStopMax(b, c, k, s0), bit for bit.
class StopMaxCurve {
 public:
  StopMaxCurve(const Eigen::Vector3d& b, const Eigen::Vector3d& c, int k);
  double Max(double s0) const;

 private:
  double F(double s) const;  // (1 - s)^k |b + s c|
  double bb_, bc_, cc_;
  int k_;
  int roots_ = 0;
  double root_[2] = {0.0, 0.0}, value_[2] = {0.0, 0.0};
};

class TargetPlanner {
 public:
  TargetPlanner() = default;
  // A position-only planner (the orientation reference is the identity, held).
  TargetPlanner(const Eigen::Vector3d& start, const TargetDefaults& defaults);
  // type: which parts are planned (TaskType: position, orientation or both). start_R must be a
  // rotation matrix (not checked: the controller's forward kinematics gives it).
  TargetPlanner(const Eigen::Vector3d& start, const Eigen::Matrix3d& start_R,
                const TargetDefaults& defaults, TaskType type);

  // A new target planned at task time t from the reference at t (or from the measured state; see
  // the header: when the measured position is more than kReplanFromMeasuredM, or the measured
  // orientation more than kReplanFromMeasuredRad, from the planned one). Limits <= 0 take the
  // defaults. The caller has checked the target. Returns true when the plan starts from the
  // measured state (the reference jumped to the arm).
  bool Plan(const Target& target, double t, const FrameState& measured);
  // Position only (the measured orientation taken as the reference's).
  bool Plan(const Target& target, double t, const Eigen::Vector3d& p, const Eigen::Vector3d& v);
  // Abandons the plan at t (the controller's Reset): the reference stops from the measured state
  // (p, v, R, w; zero acceleration) with the default limits and rests where the stop ends (a
  // Blend with no line); the state becomes kGivenUp, goal() stays the target's (the reported
  // distance is to it).
  void Drop(double t, const FrameState& measured);
  // The reference at t (>= the last Plan's t; earlier t gives the plan's start).
  void At(double t, TaskReference& ref) const;
  void At(double t, TaskReference& ref, OrientationReference& rot) const;
  // Updates the state from the measured pose at t; returns the new state.
  TargetState Update(double t, const Eigen::Vector3d& p, const Eigen::Matrix3d& R);
  TargetState Update(double t, const Eigen::Vector3d& p);  // position only

  TargetState state() const { return state_; }
  int64_t seq() const { return seq_; }
  const Eigen::Vector3d& goal() const { return goal_; }
  const Eigen::Matrix3d& goal_rotation() const { return goal_R_; }
  double plan_start() const { return t0_; }
  double plan_end() const { return t0_ + duration_; }  // s, task time
  double reached_after() const { return reached_after_; }  // s from Plan to reached
  const TargetDefaults& defaults() const { return defaults_; }

 private:
  TargetDefaults defaults_;
  TargetState state_ = TargetState::kNone;
  int64_t seq_ = -1;
  double t0_ = 0.0, duration_ = 0.0, reached_after_ = 0.0;
  Eigen::Vector3d base_ = Eigen::Vector3d::Zero();  // p_c
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d rest_ = Eigen::Vector3d::Zero();  // where the plan ends (goal_ but after Drop)
  Eigen::Matrix3d rest_R_ = Eigen::Matrix3d::Identity();
  Blend pos_;
  // Orientation (header): R = Exp(phi) base_R_, phi = rot_.
  bool plan_position_ = true, plan_orientation_ = false;
  Eigen::Matrix3d base_R_ = Eigen::Matrix3d::Identity(), goal_R_ = Eigen::Matrix3d::Identity();
  Blend rot_;

  void PlanPosition(const Target& target, const Eigen::Vector3d& pc, const Eigen::Vector3d& vc,
                    const Eigen::Vector3d& ac, double& end);
  void PlanOrientation(const Target& target, const OrientationReference& cur, double& end);
};

// The spatial angular velocity and acceleration of R(t) = Exp(phi(t)) R_0 (R_0 constant) from
// phi, phi', phi'': w = J_l(phi) phi', wd = J_l(phi) phi'' + (d/dt J_l(phi)) phi' (closed form,
// series below |phi| = 1e-2 rad). Allocation-free.
void ExpCoordinateRates(const Eigen::Vector3d& phi, const Eigen::Vector3d& phid,
                        const Eigen::Vector3d& phidd, Eigen::Vector3d& w, Eigen::Vector3d& wd);

}  // namespace lvi::control
