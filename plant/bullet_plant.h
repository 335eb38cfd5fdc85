#pragma once
// Bullet (double precision) simulation of a serial arm of revolute and prismatic joints, built
// from lvi::model::Model.
//
// Pure code: no LCM, no clock. Time is the simulation time advanced by Step().
//
// The plant behaves as
//     (H_b(q) + diag(Ia)) qdd + n_b(q, qd) = tau_joint (+ friction, when enabled)     (paper eq. (3))
// where H_b, n_b are Bullet's rigid-body terms (links only), Ia = G^2 Jm is the reflected rotor
// inertia (model.armature) and tau_joint is the joint torque the controller commands, after
// saturation at +-model.tau_max. Bullet has no armature; the plant adds it with an actuator model
// exact in Bullet's own terms (docs/PLANT.md): per substep it computes qdd0 = H_b^-1 (tau - n_b)
// with Bullet's articulated-body algorithm, the columns of H_b^-1 with
// btMultiBody::calcAccelerationDeltasMultiDof, solves (I + H_b^-1 Ia) qdd = qdd0 and hands Bullet
// the link torque tau_b = tau - Ia qdd. Bullet's step is semi-implicit Euler:
//     qd1 = qd0 + h qdd(q0, qd0),  q1 = q0 + h qd1,
// so (qd1 - qd0) / h is exactly the acceleration of the step when no position limit is active.
//
// Position limits are hard stops (btMultiBodyJointLimitConstraint in a btMultiBodyDynamicsWorld).
// Friction (motor viscous B and Coulomb Tc, reflected through G) is off by default.
//
// Units: SI (rad, rad/s, N*m, s). Joint order = model joint order (URDF chain order).
// Errors: the constructor throws PlantError for a model it cannot simulate (nq < 1, inconsistent
// sizes, negative mass, non-positive-definite inertia that cannot be regularised, bad settings);
// Reset() and Step() throw PlantError for a wrong-size or non-finite vector ("expected 6 joint
// torques, got 7", "tau[2] is nan"), and Reset() for a start position outside the limits when
// limits are on. After construction nothing allocates: Step() and the accessors are heap-free.
// Not thread-safe; one thread owns a BulletPlant.

#include <cstdint>
#include <memory>
#include <stdexcept>

#include <Eigen/Core>

#include "model/arm_model.h"

namespace lvi::plant {

class PlantError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Every default in one place.
struct PlantSettings {
  double dt = 1e-3;               // s, one Step()
  int substeps = 1;               // Bullet steps per Step() (h = dt / substeps), >= 1
  bool gravity = true;            // model.gravity if true, zero otherwise
  bool rotor_inertia = true;      // add diag(G^2 Jm); false = Bullet's links only (for tests)
  bool position_limits = true;    // hard stops at [q_min, q_max]
  bool torque_saturation = true;  // clamp the commanded torque to +-tau_max
  bool friction = false;          // motor viscous + Coulomb, reflected to the joint
  // Coulomb friction is regularised linearly for |qd| below this speed (rad/s) to avoid chatter.
  double coulomb_smoothing = 1e-3;
  // Bullet's solver settings for the hard stops.
  int solver_iterations = 50;
  double limit_erp = 0.2;         // fraction of a penetration corrected per substep
  // Positive mass given to a link whose URDF mass is 0 (kg), and the floor (kg*m^2) for a
  // principal moment of inertia. Placed at the link's COM; see docs/PLANT.md for why this does
  // not change the joint-space dynamics of the PUMA560's link 1.
  double min_link_mass = 1e-6;
  double min_link_inertia = 1e-9;
};

// Result bits of the last Step().
struct StepInfo {
  bool torque_saturated = false;  // at least one commanded torque was clamped
  bool at_position_limit = false; // at least one joint is at (or past) a hard stop after the step
  uint32_t saturated_mask = 0;    // bit i = joint i saturated
  uint32_t limit_mask = 0;        // bit i = joint i at its stop
};

class BulletPlant {
 public:
  // Builds the btMultiBody from the model's joint placements, axes, masses, COMs and inertias.
  // Starts at q = 0 clamped into the limits, qd = 0, time 0.
  explicit BulletPlant(const model::Model& model, const PlantSettings& settings = PlantSettings());
  ~BulletPlant();
  BulletPlant(const BulletPlant&) = delete;
  BulletPlant& operator=(const BulletPlant&) = delete;

  // Sets the state and time 0. Throws PlantError on wrong size, NaN/Inf, or (limits on) q0
  // outside [q_min, q_max].
  void Reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0);

  // Advances dt with the joint torque tau (N*m, size nq) held constant: saturation (if on),
  // friction (if on), rotor inertia, hard stops. Throws PlantError on wrong size or NaN/Inf.
  const StepInfo& Step(const Eigen::VectorXd& tau);

  int nq() const;
  double time() const;              // s, since Reset()
  int64_t step_count() const;       // Step() calls since Reset()
  const Eigen::VectorXd& q() const;
  const Eigen::VectorXd& qd() const;
  // Joint torque applied in the last step after saturation (what the state reports), N*m.
  const Eigen::VectorXd& applied_tau() const;
  // Torque Bullet's links received in the last substep (tau - Ia qdd + friction), N*m.
  const Eigen::VectorXd& link_tau() const;
  // Acceleration of the last substep, (qd1 - qd0) / h, rad/s^2 (includes limit impulses).
  const Eigen::VectorXd& qdd() const;
  const StepInfo& last_step() const;
  bool at_limit() const { return last_step().at_position_limit; }
  const Eigen::VectorXd& armature() const;  // Ia = G^2 Jm used, kg*m^2 (zeros if rotor_inertia off)
  const PlantSettings& settings() const;

  // Energy of the current state from Bullet's own kinematics: sum over links of
  // 1/2 m v.v + 1/2 w.I w + 1/2 qd' diag(Ia) qd (kinetic) and -sum m g.p_com (potential,
  // zero at the base origin). J. Heap-free.
  double KineticEnergy() const;
  double PotentialEnergy() const;

  // Forward dynamics of the plant at (q, qd) with joint torque tau, no limits, no saturation,
  // no friction: qdd = (H_b + Ia)^-1 (tau - n_b), through the same actuator model as Step().
  // Restores the state (q, qd, time); link_tau() afterwards holds this call's link torque. Resizes
  // qdd if it is not of size nq. For tests and cross-checks.
  void Acceleration(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                    const Eigen::VectorXd& tau, Eigen::VectorXd& qdd);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lvi::plant
