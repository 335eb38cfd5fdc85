#include "controller/control/task.h"

#include <algorithm>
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

namespace lvi::control {

const char* ToString(TaskType type) {
  switch (type) {
    case TaskType::kPosition: return "position";
    case TaskType::kOrientation: return "orientation";
    case TaskType::kPose: return "pose";
  }
  return "unknown";
}

TaskType ParseTaskType(const std::string& name) {
  if (name == "position") return TaskType::kPosition;
  if (name == "orientation") return TaskType::kOrientation;
  if (name == "pose") return TaskType::kPose;
  throw std::invalid_argument("unknown task type '" + name +
                              "'; expected position, orientation or pose");
}

int TaskRows(TaskType type) { return type == TaskType::kPose ? 6 : 3; }

namespace {
Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}
}  // namespace

Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& w) {
  const double th2 = w.squaredNorm();
  const double th = std::sqrt(th2);
  // sin(th)/th and (1 - cos th)/th^2 with their series below 1e-4 rad (error < 1e-17).
  const double a = th < 1e-4 ? 1.0 - th2 / 6.0 : std::sin(th) / th;
  const double b = th < 1e-4 ? 0.5 - th2 / 24.0 : (1.0 - std::cos(th)) / th2;
  const Eigen::Matrix3d S = Skew(w);
  return Eigen::Matrix3d::Identity() + a * S + b * S * S;
}

Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R) {
  const Eigen::Vector3d v(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // 2 sin(th) u
  const double c = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  const double s = 0.5 * v.norm();
  const double th = std::atan2(s, c);
  if (th < 1e-4) return (0.5 + th * th / 12.0) * v;  // th / (2 sin th), series
  if (c > -0.99) return (th / (2.0 * s)) * v;
  // Near pi: u from the symmetric part, R + R^T = 2 c I + 2 (1 - c) u u^T; sign from v.
  const Eigen::Matrix3d B = 0.5 * (R + R.transpose()) - c * Eigen::Matrix3d::Identity();
  int k = 0;
  B.diagonal().maxCoeff(&k);
  Eigen::Vector3d u = B.col(k) / std::sqrt(std::max(B(k, k) * (1.0 - c), 1e-300));
  u.normalize();
  if (u.dot(v) < 0.0) u = -u;
  return th * u;
}

Eigen::Vector3d OrientationError(const Eigen::Matrix3d& R_d, const Eigen::Matrix3d& R) {
  return LogSO3(R_d * R.transpose());
}

OrientationTask::OrientationTask(const Eigen::Matrix3d& start, const Eigen::Vector3d& rotation,
                                 double duration)
    : start_(start) {
  if (!start.allFinite() ||
      !(start.transpose() * start).isApprox(Eigen::Matrix3d::Identity(), 1e-9) ||
      !(start.determinant() > 0.0)) {
    throw std::invalid_argument("orientation start must be a finite rotation matrix");
  }
  if (!rotation.allFinite()) throw std::invalid_argument("orientation rotation must be finite");
  if (!std::isfinite(duration) || duration <= 0.0) {
    std::ostringstream os;
    os << "duration must be > 0 s, got " << duration;
    throw std::invalid_argument(os.str());
  }
  duration_ = duration;
  angle_ = rotation.norm();
  unit_ = angle_ > 0.0 ? Eigen::Vector3d(rotation / angle_) : Eigen::Vector3d::Zero();
}

OrientationReference OrientationTask::At(double t) const {
  OrientationReference ref;
  const double T = duration_;
  double phi = 0.0, phid = 0.0, phidd = 0.0;
  if (!std::isfinite(t) || t <= 0.0) {
    phi = 0.0;
  } else if (t >= T) {
    phi = angle_;
  } else {
    const double phase = kTwoPi * t / T;
    phi = angle_ * (t / T - std::sin(phase) / kTwoPi);
    phid = (angle_ / T) * (1.0 - std::cos(phase));
    phidd = (kTwoPi * angle_ / (T * T)) * std::sin(phase);
  }
  ref.R = angle_ > 0.0 ? Eigen::Matrix3d(ExpSO3(unit_ * phi) * start_) : start_;
  ref.w = unit_ * phid;
  ref.wd = unit_ * phidd;
  return ref;
}

void FillTaskRows(TaskType type, bool velocity_level, double kp, double kd,
                  const model::Data& data, const Eigen::VectorXd& qd, const TaskReference& pos,
                  const OrientationReference& rot, Eigen::MatrixXd& J, Eigen::VectorXd& d) {
  const int n = static_cast<int>(qd.size());
  int row = 0;
  if (type != TaskType::kOrientation) {
    for (int k = 0; k < 3; ++k) {
      double jqd = 0.0;
      for (int j = 0; j < n; ++j) {
        J(k, j) = data.J_pose(k, j);
        jqd += data.J_pose(k, j) * qd[j];
      }
      d[k] = velocity_level ? pos.rd[k] + kp * (pos.r[k] - data.p[k])
                            : pos.rdd[k] + kd * (pos.rd[k] - jqd) + kp * (pos.r[k] - data.p[k]) -
                                  data.Jdot_qd_pose[k];
    }
    row = 3;
  }
  if (type != TaskType::kPosition) {
    const Eigen::Vector3d e = OrientationError(rot.R, data.R);
    for (int k = 0; k < 3; ++k) {
      double wk = 0.0;
      for (int j = 0; j < n; ++j) {
        J(row + k, j) = data.J_pose(3 + k, j);
        wk += data.J_pose(3 + k, j) * qd[j];
      }
      d[row + k] = velocity_level ? rot.w[k] + kp * e[k]
                                  : rot.wd[k] + kd * (rot.w[k] - wk) + kp * e[k] -
                                        data.Jdot_qd_pose[3 + k];
    }
  }
}

void FillTaskRowsDerivative(TaskType type, double kp, const model::Data& data,
                            const Eigen::MatrixXd& Jdot_pose, const Eigen::VectorXd& qd,
                            const TaskReference& pos, const OrientationReference& rot,
                            Eigen::MatrixXd& dJ, Eigen::VectorXd& dd) {
  const int n = static_cast<int>(qd.size());
  const int first = type == TaskType::kOrientation ? 3 : 0;
  const int last = type == TaskType::kPosition ? 3 : 6;
  for (int r = first; r < last; ++r) {
    const int k = r - first;
    double v = 0.0;
    for (int j = 0; j < n; ++j) {
      dJ(k, j) = Jdot_pose(r, j);
      v += data.J_pose(r, j) * qd[j];
    }
    dd[k] = r < 3 ? pos.rdd[r] + kp * (pos.rd[r] - v) : rot.wd[r - 3] + kp * (rot.w[r - 3] - v);
  }
}

}  // namespace lvi::control
