#include "model/arm_model.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "model/urdf_extras.h"

namespace lvi::model {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::VectorXd;
using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr double kInf = std::numeric_limits<double>::infinity();

// urdfdom reports parse errors through console_bridge; capture them instead of printing so
// the caller gets them in the ModelError (and a CLI prints exactly one line).
class CapturingOutputHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first_error_.empty()) {
      first_error_ = text;
    }
  }
  const std::string& first_error() const { return first_error_; }

 private:
  std::string first_error_;
};

class ScopedCapture {
 public:
  ScopedCapture() { console_bridge::useOutputHandler(&handler_); }
  ~ScopedCapture() { console_bridge::restorePreviousOutputHandler(); }
  ScopedCapture(const ScopedCapture&) = delete;
  ScopedCapture& operator=(const ScopedCapture&) = delete;
  const CapturingOutputHandler& handler() const { return handler_; }

 private:
  CapturingOutputHandler handler_;
};

Isometry3d ToIsometry(const urdf::Pose& pose) {
  Isometry3d x = Isometry3d::Identity();
  x.translation() = Vector3d(pose.position.x, pose.position.y, pose.position.z);
  x.linear() = Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y,
                                  pose.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return x;
}

// Mass, first moment and rotational inertia about the body origin, in the body frame.
struct Lump {
  double mass = 0.0;
  Vector3d first_moment = Vector3d::Zero();
  Matrix3d inertia_origin = Matrix3d::Zero();
};

Matrix3d ParallelAxis(double m, const Vector3d& c) {
  return m * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
}

void AddInertial(const urdf::Link& link, const Isometry3d& X_body_link, Lump* lump) {
  if (!link.inertial) return;
  const urdf::Inertial& in = *link.inertial;
  const double vals[] = {in.mass, in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz};
  for (double v : vals) {
    if (!std::isfinite(v)) {
      throw ModelError("link " + link.name + ": expected finite inertial values");
    }
  }
  if (in.mass < 0.0) {
    throw ModelError("link " + link.name + ": expected mass >= 0, got " + std::to_string(in.mass));
  }
  const Isometry3d X = X_body_link * ToIsometry(in.origin);
  Matrix3d I_local;
  I_local << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const Matrix3d R = X.linear();
  const Vector3d c = X.translation();
  lump->mass += in.mass;
  lump->first_moment += in.mass * c;
  lump->inertia_origin += R * I_local * R.transpose() + ParallelAxis(in.mass, c);
}

struct PendingJoint {
  urdf::JointConstSharedPtr joint;
  Isometry3d X_body_parent;  // the joint's parent link in the current body's frame
};

const char* JointTypeName(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

// Adds `link` (already placed at X_body_link in body `body`) as a frame, lumps its inertia,
// follows fixed joints, and collects the moving joints found below it.
void VisitLink(const urdf::ModelInterface& urdf_model, const urdf::Link& link, int body,
               const Isometry3d& X_body_link, Model* model, Lump* lump,
               std::vector<PendingJoint>* pending) {
  // A link reached twice means a cycle (urdfdom accepts e.g. a joint whose child is its own
  // parent); following it would never end.
  for (const Frame& f : model->frames) {
    if (f.name == link.name) {
      throw ModelError("link " + link.name + " is reached twice (a cycle); expected a tree");
    }
  }
  Frame frame;
  frame.name = link.name;
  frame.link = body;
  frame.placement = X_body_link;
  model->frames.push_back(frame);
  if (body >= 0) AddInertial(link, X_body_link, lump);

  for (const urdf::JointSharedPtr& joint : link.child_joints) {
    const int type = joint->type;
    if (type == urdf::Joint::FIXED) {
      urdf::LinkConstSharedPtr child = urdf_model.getLink(joint->child_link_name);
      if (!child) throw ModelError("joint " + joint->name + ": child link not found");
      const Isometry3d X = X_body_link * ToIsometry(joint->parent_to_joint_origin_transform);
      VisitLink(urdf_model, *child, body, X, model, lump, pending);
    } else if (type == urdf::Joint::REVOLUTE || type == urdf::Joint::CONTINUOUS ||
               type == urdf::Joint::PRISMATIC) {
      if (joint->mimic) {
        throw ModelError("joint " + joint->name + ": <mimic> joints are not supported (a joint " +
                         "driven by joint " + joint->mimic->joint_name +
                         " is not an independent joint of a serial chain); make it fixed");
      }
      pending->push_back(PendingJoint{joint, X_body_link});
    } else {
      throw ModelError("joint " + joint->name + ": unsupported joint type \"" +
                       JointTypeName(type) +
                       "\"; expected revolute, continuous, prismatic or fixed");
    }
  }
}

void Finish(const Lump& lump, Model* model) {
  const double m = lump.mass;
  Vector3d c = Vector3d::Zero();
  if (m > 0.0) c = lump.first_moment / m;
  model->mass.push_back(m);
  model->com.push_back(c);
  Matrix3d I = lump.inertia_origin - ParallelAxis(m, c);
  I = 0.5 * (I + I.transpose()).eval();
  model->inertia_com.push_back(I);
}

Model BuildModel(const urdf::ModelInterface& urdf_model, const std::string& xml) {
  Model model;
  model.name = urdf_model.getName();
  urdf::LinkConstSharedPtr root = urdf_model.getRoot();
  if (!root) throw ModelError("URDF has no root link");

  std::vector<PendingJoint> pending;
  Lump base_lump;
  VisitLink(urdf_model, *root, -1, Isometry3d::Identity(), &model, &base_lump, &pending);

  std::vector<double> q_min, q_max, qd_max, tau_max;
  while (!pending.empty()) {
    if (pending.size() > 1) {
      throw ModelError("branching tree: joints " + pending[0].joint->name + " and " +
                       pending[1].joint->name +
                       " both hang from the same body (a second moving chain); expected a " +
                       "serial chain, with side branches (e.g. fingers) as fixed joints");
    }
    const PendingJoint pj = pending.front();
    pending.clear();
    const urdf::Joint& joint = *pj.joint;
    const int body = model.nq;
    model.nq += 1;
    model.joint_names.push_back(joint.name);
    model.link_names.push_back(joint.child_link_name);
    model.joint_placement.push_back(pj.X_body_parent *
                                    ToIsometry(joint.parent_to_joint_origin_transform));
    Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
    if (!axis.allFinite() || axis.norm() < 1e-12) {
      throw ModelError("joint " + joint.name + ": expected a non-zero axis");
    }
    model.joint_axis.push_back(axis.normalized());
    model.joint_type.push_back(joint.type == urdf::Joint::PRISMATIC ? JointType::kPrismatic
                                                                    : JointType::kRevolute);

    double lo = -kInf, hi = kInf, vel = kInf, eff = kInf;
    if (joint.limits) {
      if (joint.type != urdf::Joint::CONTINUOUS) {
        lo = joint.limits->lower;
        hi = joint.limits->upper;
      }
      // URDF's unset value is 0: read 0 (or less) as "no limit".
      if (joint.limits->velocity > 0.0) vel = joint.limits->velocity;
      if (joint.limits->effort > 0.0) eff = joint.limits->effort;
    }
    if (!(lo <= hi)) {
      throw ModelError("joint " + joint.name + ": expected lower <= upper limit, got " +
                       std::to_string(lo) + " > " + std::to_string(hi));
    }
    q_min.push_back(lo);
    q_max.push_back(hi);
    qd_max.push_back(vel);
    tau_max.push_back(eff);

    urdf::LinkConstSharedPtr child = urdf_model.getLink(joint.child_link_name);
    if (!child) throw ModelError("joint " + joint.name + ": child link not found");
    Lump lump;
    VisitLink(urdf_model, *child, body, Isometry3d::Identity(), &model, &lump, &pending);
    Finish(lump, &model);
  }
  if (model.nq == 0) {
    throw ModelError("URDF " + model.name +
                     ": expected at least one revolute, continuous or prismatic joint, got none");
  }

  const int n = model.nq;
  auto to_vec = [n](const std::vector<double>& v) {
    return Eigen::Map<const VectorXd>(v.data(), n).eval();
  };
  model.q_min = to_vec(q_min);
  model.q_max = to_vec(q_max);
  model.qd_max = to_vec(qd_max);
  model.tau_max = to_vec(tau_max);

  UrdfExtras extras = ReadUrdfExtras(xml, model.joint_names);
  model.actuators = std::move(extras.actuators);
  model.notes = std::move(extras.notes);
  model.qdd_max = extras.qdd_max;
  model.armature.resize(n);
  for (int i = 0; i < n; ++i) {
    const Actuator& a = model.actuators[static_cast<std::size_t>(i)];
    model.armature[i] = a.gear_ratio * a.gear_ratio * a.rotor_inertia;
  }
  return model;
}

const char* JointVectorNoun(const std::string& what) {
  if (what == "q") return "joint positions";
  if (what == "qd") return "joint velocities";
  if (what == "qdd") return "joint accelerations";
  if (what == "tau") return "joint torques";
  return nullptr;
}

enum class Need { kKinematics, kMassPoints, kInertias };

// Body poses and joint axes in the base frame; with kMassPoints also the COMs, with
// kInertias also the inertias about the COMs (base-frame axes).
void ForwardPositions(const Model& model, Data& data, const VectorXd& q, Need need) {
  const int n = model.nq;
  Matrix3d R_parent = Matrix3d::Identity();
  Vector3d p_parent = Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    Matrix3d R_rel;
    Vector3d t = model.joint_placement[k].translation();
    if (model.joint_type[k] == JointType::kRevolute) {
      const double s = std::sin(q[i]);
      const double c = std::cos(q[i]);
      // R0 Rot(a, q) = R0 (a a^T) + c R0 (I - a a^T) + s R0 [a]x  (Rodrigues).
      R_rel = data.rot_C[k] + c * data.rot_D[k] + s * data.rot_B[k];
    } else {
      R_rel = data.rot_C[k];  // the placement's rotation: a prismatic joint does not turn
      t += R_rel * (model.joint_axis[k] * q[i]);
    }
    const Vector3d p = p_parent + R_parent * t;
    const Matrix3d R = R_parent * R_rel;
    data.R_local[k] = R_rel;
    data.t_local[k] = t;
    Isometry3d& oM = data.oMi[k];
    oM.linear() = R;
    oM.translation() = p;
    data.axis[k] = R * model.joint_axis[k];
    if (need != Need::kKinematics) data.com[k] = p + R * model.com[k];
    if (need == Need::kInertias) data.inertia[k] = R * model.inertia_com[k] * R.transpose();
    R_parent = R;
    p_parent = p;
  }
}

// Recursive Newton-Euler in the base frame, positions already computed. Returns the joint
// torques in `tau`, with armature .* qdd when qdd is given. `tau` may alias `qdd` or `qd`:
// index i of them is read before tau[i] is written, and never again. base_acc = -gravity to include gravity, 0 to exclude.
void Rnea(const Model& model, Data& data, const VectorXd& qd, const VectorXd* qdd,
          const Vector3d& base_acc, VectorXd& tau) {
  const int n = model.nq;
  Vector3d w_prev = Vector3d::Zero();
  Vector3d wd_prev = Vector3d::Zero();
  Vector3d acc_prev = base_acc;
  Vector3d p_prev = Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Vector3d& z = data.axis[k];
    const Vector3d p = data.oMi[k].translation();
    const Vector3d d = p - p_prev;
    const Vector3d zqd = z * qd[i];
    Vector3d w = w_prev;
    Vector3d wd = wd_prev;
    Vector3d acc = acc_prev + wd_prev.cross(d) + w_prev.cross(w_prev.cross(d));
    if (model.joint_type[k] == JointType::kRevolute) {
      w += zqd;
      wd += w_prev.cross(zqd);
      if (qdd != nullptr) wd += z * (*qdd)[i];
    } else {
      // The origin slides along z: Coriolis 2 w x z qd, and z qdd.
      acc += 2.0 * w_prev.cross(zqd);
      if (qdd != nullptr) acc += z * (*qdd)[i];
    }
    data.w[k] = w;
    data.wd[k] = wd;
    data.acc[k] = acc;
    w_prev = w;
    wd_prev = wd;
    acc_prev = acc;
    p_prev = p;
  }
  Vector3d f_next = Vector3d::Zero();
  Vector3d n_next = Vector3d::Zero();
  Vector3d p_next = Vector3d::Zero();
  for (int i = n - 1; i >= 0; --i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Vector3d p = data.oMi[k].translation();
    const Vector3d r = data.com[k] - p;
    const Vector3d& w = data.w[k];
    const Vector3d& wd = data.wd[k];
    const Vector3d ac = data.acc[k] + wd.cross(r) + w.cross(w.cross(r));
    const Matrix3d& I = data.inertia[k];
    const Vector3d F = model.mass[k] * ac;
    const Vector3d N = I * wd + w.cross(I * w);
    Vector3d f = F;
    Vector3d m = N + r.cross(F);
    if (i + 1 < n) {
      f += f_next;
      m += n_next + (p_next - p).cross(f_next);
    }
    data.force[k] = f;
    data.moment[k] = m;
    // A revolute joint carries the moment about its axis, a prismatic one the force along it.
    double t = model.joint_type[k] == JointType::kRevolute ? data.axis[k].dot(m)
                                                           : data.axis[k].dot(f);
    if (qdd != nullptr) t += model.armature[i] * (*qdd)[i];
    tau[i] = t;
    f_next = f;
    n_next = m;
    p_next = p;
  }
}

// Composite rigid bodies about the base origin: H (CRBA, armature included) and g.
void CompositeTerms(const Model& model, Data& data, bool want_H, bool want_g) {
  const int n = model.nq;
  double m_acc = 0.0;
  Vector3d h_acc = Vector3d::Zero();
  Matrix3d I_acc = Matrix3d::Zero();
  const Vector3d minus_g = -model.gravity;
  if (want_H) {
    for (int i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      const Vector3d& z = data.axis[k];
      if (model.joint_type[k] == JointType::kRevolute) {
        data.motion[k] << z, data.oMi[k].translation().cross(z);
      } else {
        data.motion[k] << Vector3d::Zero(), z;
      }
    }
  }
  for (int i = n - 1; i >= 0; --i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const double m = model.mass[k];
    const Vector3d& c = data.com[k];
    m_acc += m;
    h_acc += m * c;
    if (want_H) I_acc += data.inertia[k] + ParallelAxis(m, c);
    const Vector3d& z = data.axis[k];
    const Vector3d p = data.oMi[k].translation();
    const bool revolute = model.joint_type[k] == JointType::kRevolute;
    if (want_g) {
      // Revolute: the moment of the composite's weight about the axis; prismatic: the weight
      // along the axis.
      data.g[i] = revolute ? z.dot((h_acc - m_acc * p).cross(minus_g)) : m_acc * z.dot(minus_g);
    }
    if (want_H) {
      // S_i = [u; v] (revolute u = z, v = p x z; prismatic u = 0, v = z);
      // F_i = I_c S_i = [I u + h x v; m v + u x h].
      const Vector3d v = data.motion[k].tail<3>();
      Vector3d K = h_acc.cross(v);
      Vector3d L = m_acc * v;
      if (revolute) {
        K = I_acc * z + h_acc.cross(v);
        L = m_acc * v + z.cross(h_acc);
      }
      data.comp_mass[k] = m_acc;
      data.comp_h[k] = h_acc;
      data.comp_I[k] = I_acc;
      Vector6d F;
      F << K, L;
      // H(j, i) = S_j . F_i for j <= i: S_j needs positions only, all known already.
      for (int j = 0; j <= i; ++j) {
        const double hji = data.motion[static_cast<std::size_t>(j)].dot(F);
        data.H(j, i) = hji;
        data.H(i, j) = hji;
      }
      data.H(i, i) += model.armature[i];
    }
  }
}

void CheckFrame(const Model& model, int frame_id) {
  if (frame_id < 0 || frame_id >= static_cast<int>(model.frames.size())) {
    throw ModelError("expected a frame id in [0, " + std::to_string(model.frames.size()) +
                     "), got " + std::to_string(frame_id));
  }
}

// p, J and (optionally) Jdot_qd of a frame; positions (and for Jdot_qd, the qdd = 0
// velocity pass without gravity) already computed.
void FrameTerms(const Model& model, Data& data, int frame_id, bool want_jdot) {
  const Frame& frame = model.frames[static_cast<std::size_t>(frame_id)];
  const int body = frame.link;
  data.J.setZero();
  data.J_pose.setZero();
  if (body < 0) {
    data.p = frame.placement.translation();
    data.R = frame.placement.linear();
    if (want_jdot) {
      data.Jdot_qd.setZero();
      data.Jdot_qd_pose.setZero();
    }
    return;
  }
  const std::size_t kb = static_cast<std::size_t>(body);
  const Isometry3d& oM = data.oMi[kb];
  const Vector3d p = oM.linear() * frame.placement.translation() + oM.translation();
  data.p = p;
  data.R.noalias() = oM.linear() * frame.placement.linear();
  // Column i = z_i x (p - p_i), formed in body i's coordinates and rotated to the base:
  // a joint whose axis passes through the point then gives an exact zero column.
  Vector3d r = frame.placement.translation();  // the point in body i's frame
  // A prismatic column is the axis itself, with no angular part.
  for (int i = body; i >= 0; --i) {
    const std::size_t k = static_cast<std::size_t>(i);
    if (model.joint_type[k] == JointType::kRevolute) {
      data.J.col(i) = data.oMi[k].linear() * model.joint_axis[k].cross(r);
    } else {
      data.J.col(i) = data.axis[k];
    }
    r = data.t_local[k] + data.R_local[k] * r;
  }
  // Angular rows: the frame turns with body `body`, whose angular velocity is the sum of
  // z_i qd_i over its revolute joints.
  data.J_pose.topRows<3>() = data.J;
  for (int i = 0; i <= body; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    if (model.joint_type[k] == JointType::kRevolute) data.J_pose.block<3, 1>(3, i) = data.axis[k];
  }
  if (want_jdot) {
    const Vector3d d = p - oM.translation();
    const Vector3d& w = data.w[kb];
    data.Jdot_qd = data.acc[kb] + data.wd[kb].cross(d) + w.cross(w.cross(d));
    // The velocity pass ran with qdd = 0: wd = sum_i (w_{i-1} x z_i) qd_i = Jdot_w qd.
    data.Jdot_qd_pose.head<3>() = data.Jdot_qd;
    data.Jdot_qd_pose.tail<3>() = data.wd[kb];
  }
}

}  // namespace

int Model::FrameId(const std::string& frame_name) const {
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].name == frame_name) return static_cast<int>(i);
  }
  std::string known;
  for (const Frame& f : frames) {
    if (!known.empty()) known += ", ";
    known += f.name;
  }
  throw ModelError("unknown frame \"" + frame_name + "\"; expected one of: " + known);
}

Model LoadUrdfString(const std::string& xml) {
  urdf::ModelInterfaceSharedPtr urdf_model;
  std::string urdf_error;
  {
    // console_bridge's handler is process-wide: one parse at a time.
    static std::mutex parse_mutex;
    const std::lock_guard<std::mutex> lock(parse_mutex);
    ScopedCapture capture;
    try {
      urdf_model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      urdf_error = e.what();
    }
    if (urdf_error.empty()) urdf_error = capture.handler().first_error();
  }
  if (!urdf_model) {
    throw ModelError("could not parse URDF" + (urdf_error.empty() ? std::string() : ": " + urdf_error));
  }
  return BuildModel(*urdf_model, xml);
}

Model LoadUrdfFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelError("cannot open URDF file \"" + path + "\"");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw ModelError("cannot read URDF file \"" + path + "\"");
  try {
    return LoadUrdfString(ss.str());
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what());
  }
}

namespace {

// A Model assembled by hand must still be consistent before a Data is sized from it.
const Model& ValidatedModel(const Model& model) {
  const std::size_t n = model.nq < 0 ? 0 : static_cast<std::size_t>(model.nq);
  auto check = [&](std::size_t size, const char* field) {
    if (model.nq < 0 || size != n) {
      throw ModelError(std::string("inconsistent Model: expected ") + std::to_string(model.nq) +
                       " entries in " + field + ", got " + std::to_string(size));
    }
  };
  check(model.joint_placement.size(), "joint_placement");
  check(model.joint_axis.size(), "joint_axis");
  check(model.joint_type.size(), "joint_type");
  check(model.mass.size(), "mass");
  check(model.com.size(), "com");
  check(model.inertia_com.size(), "inertia_com");
  check(static_cast<std::size_t>(model.armature.size()), "armature");
  for (const Frame& f : model.frames) {
    if (f.link < -1 || f.link >= model.nq) {
      throw ModelError("inconsistent Model: frame " + f.name + " rides on body " +
                       std::to_string(f.link) + "; expected -1 .. " + std::to_string(model.nq - 1));
    }
  }
  return model;
}

}  // namespace

Data::Data(const Model& model)
    : H(Eigen::MatrixXd::Zero(ValidatedModel(model).nq, model.nq)),
      c(VectorXd::Zero(model.nq)),
      g(VectorXd::Zero(model.nq)),
      p(Vector3d::Zero()),
      J(Eigen::MatrixXd::Zero(3, model.nq)),
      Jdot_qd(Vector3d::Zero()),
      R(Matrix3d::Identity()),
      J_pose(Eigen::MatrixXd::Zero(6, model.nq)),
      Jdot_qd_pose(Vector6d::Zero()),
      tau_scratch(VectorXd::Zero(model.nq)),
      llt(model.nq) {
  const std::size_t n = static_cast<std::size_t>(model.nq);
  oMi.assign(n, Isometry3d::Identity());
  R_local.assign(n, Matrix3d::Identity());
  rot_B.resize(n);
  rot_C.resize(n);
  rot_D.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Matrix3d R0 = model.joint_placement[k].linear();
    const Vector3d& a = model.joint_axis[k];
    Matrix3d a_cross;
    a_cross << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
    const Matrix3d aaT = a * a.transpose();
    if (model.joint_type[k] == JointType::kPrismatic) {
      rot_B[k].setZero();
      rot_C[k] = R0;
      rot_D[k].setZero();
      continue;
    }
    rot_B[k] = R0 * a_cross;
    rot_C[k] = R0 * aaT;
    rot_D[k] = R0 * (Matrix3d::Identity() - aaT);
  }
  t_local.assign(n, Vector3d::Zero());
  axis.assign(n, Vector3d::Zero());
  com.assign(n, Vector3d::Zero());
  inertia.assign(n, Matrix3d::Zero());
  w.assign(n, Vector3d::Zero());
  wd.assign(n, Vector3d::Zero());
  acc.assign(n, Vector3d::Zero());
  force.assign(n, Vector3d::Zero());
  moment.assign(n, Vector3d::Zero());
  comp_mass.assign(n, 0.0);
  comp_h.assign(n, Vector3d::Zero());
  comp_I.assign(n, Matrix3d::Zero());
  motion.assign(n, Vector6d::Zero());
  spatial_velocity.assign(n, Vector6d::Zero());
  motion_dot.assign(n, Vector6d::Zero());
}

namespace {

[[noreturn]] void ThrowBadJointVector(const Model& model, const VectorXd& v, const char* what) {
  const std::string name = what != nullptr ? what : "vector";
  if (v.size() != model.nq) {
    const char* noun = JointVectorNoun(name);
    if (noun != nullptr) {
      throw ModelError("expected " + std::to_string(model.nq) + " " + noun + ", got " +
                       std::to_string(v.size()));
    }
    throw ModelError("expected " + std::to_string(model.nq) + " entries in " + name + ", got " +
                     std::to_string(v.size()));
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const double x = v[i];
    if (!std::isfinite(x)) {
      const char* kind = std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
      throw ModelError(name + "[" + std::to_string(i) + "] is " + kind +
                       "; expected a finite number");
    }
  }
  throw ModelError(name + ": invalid joint vector");  // not reached
}

void CheckData(const Model& model, const Data& data) {
  if (data.H.rows() != model.nq || data.rot_B.size() != static_cast<std::size_t>(model.nq)) {
    throw ModelError("Data was built for a model with " + std::to_string(data.H.rows()) +
                     " joints; expected " + std::to_string(model.nq));
  }
}

}  // namespace

void CheckJointVector(const Model& model, const VectorXd& v, const char* what) {
  if (v.size() != model.nq) ThrowBadJointVector(model, v, what);
  bool finite = true;
  for (Eigen::Index i = 0; i < v.size(); ++i) finite = finite && std::isfinite(v[i]);
  if (!finite) ThrowBadJointVector(model, v, what);
}

void ComputeKinematics(const Model& model, Data& data, int frame_id, const VectorXd& q) {
  CheckJointVector(model, q, "q");
  CheckFrame(model, frame_id);
  CheckData(model, data);
  ForwardPositions(model, data, q, Need::kKinematics);
  FrameTerms(model, data, frame_id, false);
}

Isometry3d FramePose(const Model& model, Data& data, int frame_id, const VectorXd& q) {
  CheckJointVector(model, q, "q");
  CheckFrame(model, frame_id);
  CheckData(model, data);
  ForwardPositions(model, data, q, Need::kKinematics);
  const Frame& frame = model.frames[static_cast<std::size_t>(frame_id)];
  if (frame.link < 0) return frame.placement;
  return data.oMi[static_cast<std::size_t>(frame.link)] * frame.placement;
}

void ComputeAll(const Model& model, Data& data, int frame_id, const VectorXd& q,
                const VectorXd& qd) {
  CheckJointVector(model, q, "q");
  CheckJointVector(model, qd, "qd");
  CheckFrame(model, frame_id);
  CheckData(model, data);
  ForwardPositions(model, data, q, Need::kInertias);
  Rnea(model, data, qd, nullptr, Vector3d::Zero(), data.c);
  CompositeTerms(model, data, true, true);
  FrameTerms(model, data, frame_id, true);
}

void PoseJacobianDerivative(const Model& model, const Data& data, int frame_id,
                            const VectorXd& qd, Eigen::MatrixXd& Jdot_pose) {
  CheckJointVector(model, qd, "qd");
  CheckFrame(model, frame_id);
  CheckData(model, data);
  const int n = model.nq;
  if (Jdot_pose.rows() != 6 || Jdot_pose.cols() != n) Jdot_pose.resize(6, n);
  Jdot_pose.setZero();
  const int body = model.frames[static_cast<std::size_t>(frame_id)].link;
  if (body < 0) return;
  const Vector3d& p = data.p;
  // v_p = J qd (the frame point's velocity).
  Vector3d vp = Vector3d::Zero();
  for (int j = 0; j <= body; ++j) vp += data.J.col(j) * qd[j];
  Vector3d v = Vector3d::Zero();  // origin velocity of body i (body 0's origin is on its axis)
  Vector3d w_prev = Vector3d::Zero();
  for (int i = 0; i <= body; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Vector3d pi = data.oMi[k].translation();
    if (i > 0) v += w_prev.cross(pi - data.oMi[k - 1].translation());
    const Vector3d& z = data.axis[k];
    if (model.joint_type[k] == JointType::kPrismatic) {
      // Column z_i: dz_i/dt = w_i x z_i (w_i = w_{i-1}); no angular part. The body's origin
      // slides: its velocity gains z_i qd_i.
      Jdot_pose.block<3, 1>(0, i) = w_prev.cross(z);
      v += z * qd[i];
      continue;
    }
    const Vector3d w = w_prev + z * qd[i];
    const Vector3d zd = w.cross(z);
    Jdot_pose.block<3, 1>(0, i) = zd.cross(p - pi) + z.cross(vp - v);
    Jdot_pose.block<3, 1>(3, i) = zd;
    w_prev = w;
  }
}

namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

Matrix3d Skew(const Vector3d& a) {
  Matrix3d s;
  s << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return s;
}

// Motion cross product V x (.) as a matrix, V = [w; v]: [[w x, 0], [v x, w x]].
Matrix6d MotionCross(const Vector6d& V) {
  Matrix6d X = Matrix6d::Zero();
  const Matrix3d w = Skew(V.head<3>());
  X.topLeftCorner<3, 3>() = w;
  X.bottomRightCorner<3, 3>() = w;
  X.bottomLeftCorner<3, 3>() = Skew(V.tail<3>());
  return X;
}

}  // namespace

void MassMatrixDerivative(const Model& model, Data& data, const VectorXd& qd,
                          Eigen::MatrixXd& Hdot) {
  CheckJointVector(model, qd, "qd");
  CheckData(model, data);
  const int n = model.nq;
  if (Hdot.rows() != n || Hdot.cols() != n) Hdot.resize(n, n);
  // Forward: S_k, V_k, dS_k/dt = V_k x S_k.
  Vector6d V = Vector6d::Zero();
  for (int k = 0; k < n; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const Vector3d& z = data.axis[kk];
    if (model.joint_type[kk] == JointType::kPrismatic) {
      data.motion[kk] << Vector3d::Zero(), z;  // S = [0; z]: a translation along the axis
    } else {
      data.motion[kk] << z, data.oMi[kk].translation().cross(z);  // S = [z; p x z]
    }
    V += data.motion[kk] * qd[k];
    data.spatial_velocity[kk] = V;
    data.motion_dot[kk] = MotionCross(V) * data.motion[kk];
  }
  // Backward: composite inertia Ic_i and its rate; then column i of Hdot (rows j <= i).
  Matrix6d Ic = Matrix6d::Zero(), Icdot = Matrix6d::Zero();
  for (int i = n - 1; i >= 0; --i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const double m = model.mass[k];
    const Vector3d& c = data.com[k];
    Matrix6d I;  // body i's spatial inertia at the base origin: [[I_o, h x], [-h x, m 1]]
    const Matrix3d hx = Skew(m * c);
    I.topLeftCorner<3, 3>() = data.inertia[k] + ParallelAxis(m, c);
    I.topRightCorner<3, 3>() = hx;
    I.bottomLeftCorner<3, 3>() = -hx;
    I.bottomRightCorner<3, 3>() = m * Matrix3d::Identity();
    const Matrix6d X = MotionCross(data.spatial_velocity[k]);
    Ic += I;
    Icdot.noalias() -= X.transpose() * I;  // V x* I = -(V x)' I
    Icdot.noalias() -= I * X;
    const Vector6d F = Ic * data.motion[k];
    const Vector6d Fdot = Icdot * data.motion[k] + Ic * data.motion_dot[k];
    for (int j = 0; j <= i; ++j) {
      const std::size_t kj = static_cast<std::size_t>(j);
      const double v = data.motion_dot[kj].dot(F) + data.motion[kj].dot(Fdot);
      Hdot(j, i) = v;
      Hdot(i, j) = v;
    }
  }
}

void ComputeDynamics(const Model& model, Data& data, const VectorXd& q, const VectorXd& qd) {
  CheckJointVector(model, q, "q");
  CheckJointVector(model, qd, "qd");
  CheckData(model, data);
  ForwardPositions(model, data, q, Need::kInertias);
  Rnea(model, data, qd, nullptr, Vector3d::Zero(), data.c);
  CompositeTerms(model, data, true, true);
}

void ComputeMassMatrix(const Model& model, Data& data, const VectorXd& q) {
  CheckJointVector(model, q, "q");
  CheckData(model, data);
  ForwardPositions(model, data, q, Need::kInertias);
  CompositeTerms(model, data, true, false);
}

void ComputeGravity(const Model& model, Data& data, const VectorXd& q) {
  CheckJointVector(model, q, "q");
  CheckData(model, data);
  ForwardPositions(model, data, q, Need::kMassPoints);
  CompositeTerms(model, data, false, true);
}

void InverseDynamics(const Model& model, Data& data, const VectorXd& q, const VectorXd& qd,
                     const VectorXd& qdd, VectorXd& tau) {
  CheckJointVector(model, q, "q");
  CheckJointVector(model, qd, "qd");
  CheckJointVector(model, qdd, "qdd");
  CheckData(model, data);
  if (tau.size() != model.nq) tau.resize(model.nq);
  ForwardPositions(model, data, q, Need::kInertias);
  Rnea(model, data, qd, &qdd, -model.gravity, tau);
}

void ForwardDynamics(const Model& model, Data& data, const VectorXd& q, const VectorXd& qd,
                     const VectorXd& tau, VectorXd& qdd) {
  CheckJointVector(model, tau, "tau");
  ComputeDynamics(model, data, q, qd);
  data.tau_scratch = tau - data.c - data.g;
  data.llt.compute(data.H);
  if (data.llt.info() != Eigen::Success) {
    throw ModelError("forward dynamics: H(q) is not positive definite");
  }
  if (qdd.size() != model.nq) qdd.resize(model.nq);
  qdd = data.tau_scratch;
  data.llt.solveInPlace(qdd);
}

}  // namespace lvi::model
