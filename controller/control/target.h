#pragma once
// Streamed targets ([targets] in a scenario, docs/CONTROLLER.md): the reference holds the start
// position until a target arrives, then moves to it along a path planned here, at rest at the
// end; a new target replans from the current reference with position, velocity and
// acceleration continuous.
//
// The plan from the reference state (p_c, v_c, a_c) at the arrival time t_a to the target g,
// with the target's speed limit V and acceleration limit A (m/s, m/s^2), is the sum of
//   a stop S(tau): the quintic from (0, v_c, a_c) to (d, 0, 0) over T_b, d = v_c T_b / 2, so its
//     velocity is v_c (1 - 3 s^2 + 2 s^3) + (a_c terms), s = tau / T_b; T_b = 1.875 |v_c| / A
//     (at least 0.1 s when v_c or a_c is non-zero; 0 when the reference is at rest);
//   a line L(tau): from 0 to g - p_c - d along a straight line with RampProfile::Fastest(|.|, V, A)
//     (smooth ramps, cruise at V when the distance allows).
// r(t_a + tau) = p_c + S(tau) + L(tau): at tau = 0 it is (p_c, v_c, a_c) (continuous); it ends at
// g at rest at max(T_b, line end). While the stop slows the old motion the line speeds up the new
// one, so a replan in mid-move keeps the speed near max(|v_c|, V) (the sum is not bounded by V
// exactly: measured in tests/control/target_test.cc). When the measured position is more than
// kReplanFromMeasuredM away from the reference (a target given up, a fallback), the plan starts
// from the measured position and velocity with a_c = 0 instead.
//
// Orientation (orientation and pose tasks): the same plan in exponential coordinates about the
// orientation reference R_c at t_a: R(t_a + tau) = Exp(phi(tau)) R_c, phi = S_o + L_o with the
// stop S_o from (0, w_c, wd_c) over T_bo = max(1.875 |w_c| / A_o, 0.1) s and the line L_o to
// Log(R_g R_c^T) - d_o with RampProfile::Fastest(|.|, V_o, A_o) (V_o, A_o: [targets]
// max_angular_speed, max_angular_acceleration). The angular velocity and acceleration are
// analytic: w = J_l(phi) phi', wd = J_l(phi) phi'' + (d/dt J_l(phi)) phi' (J_l the left Jacobian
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
  Eigen::Vector3d unit_ = Eigen::Vector3d::Zero();  // the line's direction
  bool have_stop_ = false;
  QuinticSegment stop_;
  RampProfile line_;
  // Orientation (header): R = Exp(phi) base_R_, phi = stop_o_ + line_o_ unit_o_.
  bool plan_position_ = true, plan_orientation_ = false;
  Eigen::Matrix3d base_R_ = Eigen::Matrix3d::Identity(), goal_R_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d unit_o_ = Eigen::Vector3d::Zero();
  bool have_stop_o_ = false;
  QuinticSegment stop_o_;
  RampProfile line_o_;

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
