#pragma once
// Arm model for a serial chain of revolute joints, read from a URDF.
//
// Model/Data split (Pinocchio style): `Model` is the read-only description built once
// from a URDF; `Data` is a workspace sized once from a Model. The evaluation functions
// write into Data and allocate nothing (checked with EIGEN_RUNTIME_NO_MALLOC in tests).
//
// Units: SI throughout (m, rad, kg, s, N*m). Positions and Jacobians are in the URDF
// base (root link) frame. Joint order is the chain order, root to tip.
//
// Dynamics: H(q) q'' + c(q, q') + g(q) = tau, where H includes the reflected rotor
// inertia G^2 Jm on its diagonal (the "armature"), and tau is the joint-side torque.
// Friction is not part of H, c or g.
//
// Errors: caller errors (a missing or malformed file, a branching tree, a non-revolute
// moving joint, an unknown frame, a joint vector of the wrong length, NaN/Inf) throw
// lvi::model::ModelError with a message naming the value and what was expected.

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace lvi::model {

class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Motor data of one joint, motor side, as the URDF's <transmission> gives it.
struct Actuator {
  double rotor_inertia = 0.0;   // Jm, kg*m^2
  double gear_ratio = 1.0;      // G (sign = direction), dimensionless
  double viscous = 0.0;         // B, N*m*s/rad, motor side
  double coulomb_pos = 0.0;     // Tc+, N*m, motor side
  double coulomb_neg = 0.0;     // Tc-, N*m, motor side (negative number)
};

// A named point rigidly attached to a link (e.g. "wrist_center", "tool0").
struct Frame {
  std::string name;
  int link = -1;                        // index of the moving body (joint) it rides on; -1 = base
  Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();  // frame in that body's frame
};

struct Model {
  std::string name;
  int nq = 0;                           // number of revolute joints (= nv)

  std::vector<std::string> joint_names; // size nq
  std::vector<std::string> link_names;  // child link of each joint, size nq

  // Kinematic tree, one entry per joint i: body i's frame relative to body i-1's
  // frame (body -1 = base) at q_i = 0, and the joint axis (unit) in body i's frame.
  std::vector<Eigen::Isometry3d> joint_placement;
  std::vector<Eigen::Vector3d> joint_axis;

  // Inertia of body i (the joint's child link plus any links fixed to it), in body i's frame.
  std::vector<double> mass;                  // kg
  std::vector<Eigen::Vector3d> com;          // m
  std::vector<Eigen::Matrix3d> inertia_com;  // kg*m^2, about the COM

  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  // m/s^2, base frame

  // Limits (from the URDF; acceleration from <lvictl:limits acceleration=.../>).
  Eigen::VectorXd q_min, q_max;   // rad
  Eigen::VectorXd qd_max;         // rad/s, symmetric
  Eigen::VectorXd qdd_max;        // rad/s^2, symmetric
  Eigen::VectorXd tau_max;        // N*m, symmetric (URDF effort)

  std::vector<Actuator> actuators;  // size nq
  Eigen::VectorXd armature;         // G^2 * Jm per joint, kg*m^2 (added to diag H)

  std::vector<Frame> frames;        // every link name is a frame, plus fixed children

  // Index into `frames`; throws ModelError naming the frame and listing known ones.
  int FrameId(const std::string& name) const;
};

Model LoadUrdfFile(const std::string& path);
Model LoadUrdfString(const std::string& xml);

// Workspace for one Model. Construct once; reuse every tick.
struct Data {
  explicit Data(const Model& model);

  Eigen::MatrixXd H;          // n x n joint-space inertia incl. armature, kg*m^2
  Eigen::VectorXd c;          // n, Coriolis/centrifugal torque c(q, q'), N*m
  Eigen::VectorXd g;          // n, gravity torque g(q), N*m
  Eigen::Vector3d p;          // frame position, m
  Eigen::MatrixXd J;          // 3 x n position Jacobian of the frame, m/rad
  Eigen::Vector3d Jdot_qd;    // J'(q, q') q', m/s^2

  // Implementation buffers (sized in the constructor); not part of the contract.
  std::vector<Eigen::Isometry3d> oMi;  // body poses in base frame
  Eigen::MatrixXd scratch_nn;
  Eigen::VectorXd scratch_n0, scratch_n1, scratch_n2;
  std::vector<Eigen::Matrix<double, 6, 1>> v, a, f;  // spatial velocity/acc/force per body
};

// All terms at once: H, c, g, p, J, Jdot_qd for frame `frame_id` (one tick's worth).
void ComputeAll(const Model& model, Data& data, int frame_id,
                const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

// Frame position and Jacobian only (p, J).
void ComputeKinematics(const Model& model, Data& data, int frame_id, const Eigen::VectorXd& q);

// Inverse dynamics: tau = H(q) qdd + c(q, qd) + g(q), armature included.
void InverseDynamics(const Model& model, Data& data, const Eigen::VectorXd& q,
                     const Eigen::VectorXd& qd, const Eigen::VectorXd& qdd,
                     Eigen::VectorXd& tau);

// Throws ModelError unless v has model.nq finite entries. `what` names the vector.
void CheckJointVector(const Model& model, const Eigen::VectorXd& v, const char* what);

}  // namespace lvi::model
