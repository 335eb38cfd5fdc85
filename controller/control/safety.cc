#include "controller/control/safety.h"

#include <cmath>

namespace lvi::control {

bool AllFinite(const Eigen::Ref<const Eigen::VectorXd>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

int ClampTorque(const Eigen::Ref<const Eigen::VectorXd>& tau_max, Eigen::Ref<Eigen::VectorXd> tau) {
  int clamped = 0;
  for (Eigen::Index i = 0; i < tau.size(); ++i) {
    const double lim = std::fabs(tau_max[i]);
    if (std::isnan(tau[i]) || std::isnan(lim)) {
      tau[i] = 0.0;
      ++clamped;
    } else if (tau[i] > lim) {
      tau[i] = lim;
      ++clamped;
    } else if (tau[i] < -lim) {
      tau[i] = -lim;
      ++clamped;
    }
  }
  return clamped;
}

int ZeroNonFinite(Eigen::Ref<Eigen::VectorXd> v) {
  int n = 0;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      v[i] = 0.0;
      ++n;
    }
  }
  return n;
}

}  // namespace lvi::control
