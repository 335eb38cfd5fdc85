#include "controller/control/task.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace lvi::control {
namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
}  // namespace

LineTask::LineTask(const Eigen::Vector3d& start, const Eigen::Vector3d& delta, double duration)
    : start_(start), delta_(delta) {
  if (!start.allFinite()) throw std::invalid_argument("line start must be finite");
  if (!delta.allFinite()) throw std::invalid_argument("line delta must be finite");
  if (!std::isfinite(duration) || duration <= 0.0) {
    std::ostringstream os;
    os << "duration must be > 0 s, got " << duration;
    throw std::invalid_argument(os.str());
  }
  duration_ = duration;
  length_ = delta.norm();
  unit_ = length_ > 0.0 ? Eigen::Vector3d(delta / length_) : Eigen::Vector3d::Zero();
}

TaskReference LineTask::At(double t) const {
  TaskReference ref;
  const double T = duration_;
  const double L = length_;
  if (!std::isfinite(t) || t <= 0.0) {
    ref.s = 0.0;
  } else if (t >= T) {
    ref.s = L;
  } else {
    const double phase = kTwoPi * t / T;
    ref.s = L * (t / T - std::sin(phase) / kTwoPi);
    ref.sd = (L / T) * (1.0 - std::cos(phase));
    ref.sdd = (kTwoPi * L / (T * T)) * std::sin(phase);
  }
  // At t >= T use the end point exactly (not start + unit * L, which may round differently).
  ref.r = (t >= T) ? Eigen::Vector3d(start_ + delta_) : Eigen::Vector3d(start_ + unit_ * ref.s);
  ref.rd = unit_ * ref.sd;
  ref.rdd = unit_ * ref.sdd;
  return ref;
}

}  // namespace lvi::control
