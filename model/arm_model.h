#pragma once
// Arm model for a serial chain of revolute and prismatic joints, read from a URDF.
//
// Model/Data split (Pinocchio style): `Model` is the read-only description built once
// from a URDF; `Data` is a workspace sized once from a Model. The evaluation functions
// write into Data and allocate nothing (checked by the malloc-level counter in tests/model).
//
// Units: SI throughout (m, rad, kg, s, N*m). Positions and Jacobians are in the URDF
// base (root link) frame. Joint order is the chain order, root to tip. A prismatic joint's
// entries are in its own units: q in m, q' in m/s, q'' in m/s^2, tau (a force) in N, its limits
// likewise, its Jacobian columns in m/m (linear) and 0 (angular).
//
// Dynamics: H(q) q'' + c(q, q') + g(q) = tau, where H includes the reflected rotor
// inertia G^2 Jm on its diagonal (the "armature"), and tau is the joint-side torque.
// Friction is not part of H, c or g.
//
// Errors: caller errors (a missing or malformed file, a branching tree, a mimic joint, a
// floating or planar joint, an unknown frame, a joint vector of the wrong length, NaN/Inf) throw
// lvi::model::ModelError with a message naming the value and what was expected.

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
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

enum class JointType { kRevolute, kPrismatic };  // revolute also stands for URDF "continuous"

// A named point rigidly attached to a link (e.g. "wrist_center", "tool0").
struct Frame {
  std::string name;
  int link = -1;                        // index of the moving body (joint) it rides on; -1 = base
  Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();  // frame in that body's frame
};

struct Model {
  std::string name;
  int nq = 0;                           // number of moving joints (= nv)

  std::vector<std::string> joint_names; // size nq
  std::vector<std::string> link_names;  // child link of each joint, size nq

  // Kinematic tree, one entry per joint i: body i's frame relative to body i-1's
  // frame (body -1 = base) at q_i = 0, the joint axis (unit) in body i's frame, and the joint's
  // type (a revolute joint turns body i about the axis through its origin, a prismatic one
  // moves it along the axis by q_i metres).
  std::vector<Eigen::Isometry3d> joint_placement;
  std::vector<Eigen::Vector3d> joint_axis;
  std::vector<JointType> joint_type;

  // Inertia of body i (the joint's child link plus any links fixed to it), in body i's frame.
  std::vector<double> mass;                  // kg
  std::vector<Eigen::Vector3d> com;          // m
  std::vector<Eigen::Matrix3d> inertia_com;  // kg*m^2, about the COM

  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  // m/s^2, base frame

  // Limits (from the URDF; acceleration from <lvictl:limits acceleration=.../>).
  // Prismatic joints: m, m/s, m/s^2, N.
  Eigen::VectorXd q_min, q_max;   // rad
  Eigen::VectorXd qd_max;         // rad/s, symmetric
  Eigen::VectorXd qdd_max;        // rad/s^2, symmetric; +inf where the URDF gives none
  Eigen::VectorXd tau_max;        // N*m, symmetric (URDF effort)

  std::vector<Actuator> actuators;  // size nq
  Eigen::VectorXd armature;         // G^2 * Jm per joint, kg*m^2 (added to diag H)

  std::vector<Frame> frames;        // every link name is a frame, plus fixed children

  // What the loader ignored, one line each (e.g. a <transmission> on a fixed joint).
  std::vector<std::string> notes;

  // Index into `frames`; throws ModelError naming the frame and listing known ones.
  int FrameId(const std::string& name) const;
};

// Builds a Model from a URDF: a serial chain of revolute, continuous and prismatic joints (any
// n >= 1); fixed joints, anywhere in the chain or in side branches (a gripper's fingers), merge
// their child link into the body they hang from (mass and inertia lumped) and make it a frame.
// Motor data come from <transmission><actuator> (drake:rotor_inertia, drake:gear_ratio,
// lvictl:viscous_friction, lvictl:coulomb_friction); a joint without them gets a zero armature
// (G = 1, Jm = 0); a transmission on a fixed joint is ignored with a line in Model::notes.
// Acceleration limits come from <lvictl:limits acceleration=".."/> inside <joint>; a joint
// without one gets +inf (no acceleration bound; docs/MODEL.md). Continuous joints get infinite
// position limits. Throws ModelError on a missing file, malformed XML, a branching tree (two
// moving joints below one body: a second moving chain), a <mimic> joint, a floating or planar
// joint, or bad extra data.
Model LoadUrdfFile(const std::string& path);
Model LoadUrdfString(const std::string& xml);

// Workspace for one Model. Construct once; reuse every tick. A Data belongs to the Model it
// was built from (it caches per-joint constants); the Compute functions throw ModelError
// if handed a Data of another size.
struct Data {
  // Throws ModelError if the Model's per-joint vectors are not all of size nq.
  explicit Data(const Model& model);

  Eigen::MatrixXd H;          // n x n joint-space inertia incl. armature, kg*m^2
  Eigen::VectorXd c;          // n, Coriolis/centrifugal torque c(q, q'), N*m
  Eigen::VectorXd g;          // n, gravity torque g(q), N*m
  Eigen::Vector3d p;          // frame position, m
  Eigen::MatrixXd J;          // 3 x n position Jacobian of the frame, m/rad
  Eigen::Vector3d Jdot_qd;    // J'(q, q') q', m/s^2
  // Full pose of the same frame (filled wherever p and J are; Jdot_qd_pose where Jdot_qd is):
  Eigen::Matrix3d R;          // frame rotation in the base frame (columns = frame axes)
  Eigen::MatrixXd J_pose;     // 6 x n: rows 0-2 = J (linear, m/rad), rows 3-5 angular (rad/rad),
                              // base frame: [v; w] = J_pose q'
  Eigen::Matrix<double, 6, 1> Jdot_qd_pose;  // J_pose'(q, q') q': [Jdot_qd; angular part]

  // Implementation buffers (sized in the constructor); not part of the contract.
  // Everything below is expressed in the base frame and indexed by body (joint) i.
  std::vector<Eigen::Isometry3d> oMi;  // body poses in base frame (valid after any Compute*)
  std::vector<Eigen::Matrix3d> R_local;  // body i's rotation relative to body i-1 at q_i
  std::vector<Eigen::Vector3d> t_local;  // body i's origin in body i-1's frame at q_i
  // R_local = rot_C + cos(q_i) rot_D + sin(q_i) rot_B (Rodrigues, premultiplied by the
  // joint placement's rotation; constants of the Model computed in the constructor). A
  // prismatic joint's R_local is its placement's rotation (rot_C; rot_B = rot_D = 0).
  std::vector<Eigen::Matrix3d> rot_B, rot_C, rot_D;
  std::vector<Eigen::Vector3d> axis;   // joint axis z_i in base frame
  std::vector<Eigen::Vector3d> com;    // body COM in base frame
  std::vector<Eigen::Matrix3d> inertia;  // body inertia about its COM, base-frame axes
  std::vector<Eigen::Vector3d> w, wd;  // angular velocity and acceleration
  std::vector<Eigen::Vector3d> acc;    // linear acceleration of the body origin (joint point)
  std::vector<Eigen::Vector3d> force, moment;  // RNEA: force on body i from i-1, moment about its origin
  // Composite-rigid-body data (body i and all its descendants), moments about the base origin.
  std::vector<double> comp_mass;
  std::vector<Eigen::Vector3d> comp_h;   // first moment sum m_j c_j
  std::vector<Eigen::Matrix3d> comp_I;   // rotational inertia about the base origin
  std::vector<Eigen::Matrix<double, 6, 1>> motion;  // S_i = [z_i; p_i x z_i] at base origin
  // MassMatrixDerivative: V_i = sum_{l <= i} S_l qd_l (base origin) and dS_i/dt = V_i x S_i.
  std::vector<Eigen::Matrix<double, 6, 1>> spatial_velocity, motion_dot;
  Eigen::VectorXd tau_scratch;         // n
  Eigen::LLT<Eigen::MatrixXd> llt;     // for ForwardDynamics, sized once
};

// All terms at once: H, c, g, p, J, Jdot_qd, R, J_pose, Jdot_qd_pose for frame `frame_id`
// (one tick's worth).
void ComputeAll(const Model& model, Data& data, int frame_id,
                const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

// dJ_pose/dt (6 x n, base frame) of frame `frame_id` along qd, in closed form, from the terms
// ComputeAll(model, data, frame_id, q, qd) left in `data` (body poses, axes and angular
// velocities); call it right after that ComputeAll. Column i (i <= the frame's body):
//   angular  dz_i/dt = w_i x z_i
//   linear   (w_i x z_i) x (p - p_i) + z_i x (v_p - v_i)
// with w_i, v_i the angular velocity and origin velocity of body i, v_p the frame point's.
// Jdot_pose * qd equals data.Jdot_qd_pose. Allocation-free once Jdot_pose is 6 x n.
void PoseJacobianDerivative(const Model& model, const Data& data, int frame_id,
                            const Eigen::VectorXd& qd, Eigen::MatrixXd& Jdot_pose);

// dH/dt (n x n, armature constant) along qd, in closed form: H(j, i) = S_j' Ic_i S_i (j <= i,
// CRBA at the base origin, Ic_i the composite spatial inertia of bodies i..n-1), so
//   dH(j, i)/dt = (V_j x S_j)' Ic_i S_i + S_j' (dIc_i/dt S_i + Ic_i (V_i x S_i)),
//   dIc_i/dt = sum_{k >= i} (V_k x* I_k - I_k V_k x),   V_k = sum_{l <= k} S_l qd_l
// (spatial velocities and inertias at the base origin, base axes; x / x* the motion / force
// cross products). Needs the positions, COMs and inertias that ComputeAll, ComputeDynamics or
// ComputeMassMatrix at q left in `data`; call it right after one of them. Hdot * v is
// d/dt (H v) at fixed v. Allocation-free once Hdot is n x n; throws ModelError for a bad qd.
void MassMatrixDerivative(const Model& model, Data& data, const Eigen::VectorXd& qd,
                          Eigen::MatrixXd& Hdot);

// Frame position, rotation and Jacobians only (p, J, R, J_pose).
void ComputeKinematics(const Model& model, Data& data, int frame_id, const Eigen::VectorXd& q);

// Inverse dynamics: tau = H(q) qdd + c(q, qd) + g(q), armature included. `tau` may alias
// `qd` or `qdd`; it is resized (allocating) only if it does not have size nq.
void InverseDynamics(const Model& model, Data& data, const Eigen::VectorXd& q,
                     const Eigen::VectorXd& qd, const Eigen::VectorXd& qdd,
                     Eigen::VectorXd& tau);

// H, c and g only (no frame terms): one tick's dynamics.
void ComputeDynamics(const Model& model, Data& data, const Eigen::VectorXd& q,
                     const Eigen::VectorXd& qd);

// H(q) only (armature included), written to data.H.
void ComputeMassMatrix(const Model& model, Data& data, const Eigen::VectorXd& q);

// g(q) only, written to data.g.
void ComputeGravity(const Model& model, Data& data, const Eigen::VectorXd& q);

// Pose of frame `frame_id` in the base frame (also fills data.oMi).
Eigen::Isometry3d FramePose(const Model& model, Data& data, int frame_id, const Eigen::VectorXd& q);

// Forward dynamics: qdd = H^-1 (tau - c - g). Overwrites data.H, data.c, data.g. `qdd` may
// alias `tau`; it is resized (allocating) only if it does not have size nq.
// Allocation-free; throws ModelError if tau is not a finite n-vector or H is not positive definite.
void ForwardDynamics(const Model& model, Data& data, const Eigen::VectorXd& q,
                     const Eigen::VectorXd& qd, const Eigen::VectorXd& tau, Eigen::VectorXd& qdd);

// Throws ModelError unless v has model.nq finite entries. `what` names the vector:
// "q", "qd", "qdd" and "tau" give "expected 6 joint positions, got 7" (velocities,
// accelerations, torques); a NaN/Inf entry gives "q[2] is nan".
void CheckJointVector(const Model& model, const Eigen::VectorXd& v, const char* what);

}  // namespace lvi::model
