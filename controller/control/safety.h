#pragma once
// Safety filters applied to every command (libfranka style: small free functions).
// All are allocation-free and never throw.

#include <Eigen/Core>

namespace lvi::control {

// True when every entry is finite (no NaN, no Inf).
bool AllFinite(const Eigen::Ref<const Eigen::VectorXd>& v);

// Clamps tau[i] into [-tau_max[i], tau_max[i]] in place and returns how many entries were
// clamped. A NaN entry becomes 0 (and counts as clamped). tau and tau_max have equal size.
int ClampTorque(const Eigen::Ref<const Eigen::VectorXd>& tau_max, Eigen::Ref<Eigen::VectorXd> tau);

// Replaces non-finite entries by 0; returns how many were replaced.
int ZeroNonFinite(Eigen::Ref<Eigen::VectorXd> v);

// Braking acceleration of the fallback hold: qdd[i] = -kd qd[i], saturated at
// +-fraction * qdd_max[i] (rad/s^2), so a joint moving fast comes to rest on a ramp (constant
// deceleration) instead of a jump beyond its acceleration limit. A non-finite qd[i] gives 0;
// an infinite qdd_max[i] leaves -kd qd[i] unsaturated. Sizes equal; returns the number of
// saturated joints.
int BrakingAcceleration(const Eigen::Ref<const Eigen::VectorXd>& qd,
                        const Eigen::Ref<const Eigen::VectorXd>& qdd_max, double kd,
                        double fraction, Eigen::Ref<Eigen::VectorXd> qdd);

// Velocity guard on a commanded acceleration: where qd[i] + dt qdd[i] would leave
// +-(1 - margin) qd_max[i], qdd[i] is lowered to the value that lands on it, but never to a
// braking beyond +-qdd_max[i] (rad/s^2). Leaves every other entry as it is (bit-identical when
// nothing is near a velocity limit). dt > 0 in s; sizes equal; returns the joints changed.
int GuardVelocityLimit(const Eigen::Ref<const Eigen::VectorXd>& qd,
                       const Eigen::Ref<const Eigen::VectorXd>& qd_max,
                       const Eigen::Ref<const Eigen::VectorXd>& qdd_max, double dt, double margin,
                       Eigen::Ref<Eigen::VectorXd> qdd);

}  // namespace lvi::control
