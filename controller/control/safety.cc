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

int BrakingAcceleration(const Eigen::Ref<const Eigen::VectorXd>& qd,
                        const Eigen::Ref<const Eigen::VectorXd>& qdd_max, double kd,
                        double fraction, Eigen::Ref<Eigen::VectorXd> qdd) {
  int saturated = 0;
  for (Eigen::Index i = 0; i < qd.size(); ++i) {
    const double a = -kd * qd[i];
    const double lim = fraction * std::fabs(qdd_max[i]);
    if (!std::isfinite(a)) {
      qdd[i] = 0.0;
    } else if (a > lim) {
      qdd[i] = lim;
      ++saturated;
    } else if (a < -lim) {
      qdd[i] = -lim;
      ++saturated;
    } else {
      qdd[i] = a;
    }
  }
  return saturated;
}

int GuardVelocityLimit(const Eigen::Ref<const Eigen::VectorXd>& qd,
                       const Eigen::Ref<const Eigen::VectorXd>& qd_max,
                       const Eigen::Ref<const Eigen::VectorXd>& qdd_max, double dt, double margin,
                       Eigen::Ref<Eigen::VectorXd> qdd) {
  int changed = 0;
  for (Eigen::Index i = 0; i < qd.size(); ++i) {
    const double v = (1.0 - margin) * std::fabs(qd_max[i]);
    const double a = std::fabs(qdd_max[i]);
    if (!std::isfinite(v) || !std::isfinite(qd[i]) || !(dt > 0.0)) continue;
    const double hi = (v - qd[i]) / dt;   // lands on +v
    const double lo = (-v - qd[i]) / dt;  // lands on -v
    if (qdd[i] > hi) {
      qdd[i] = std::max(hi, -a);
      ++changed;
    } else if (qdd[i] < lo) {
      qdd[i] = std::min(lo, a);
      ++changed;
    }
  }
  return changed;
}

}  // namespace lvi::control
