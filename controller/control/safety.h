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

}  // namespace lvi::control
