#include "plant/bullet_plant.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletCollision/CollisionDispatch/btSimulationIslandManager.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <LinearMath/btAlignedObjectArray.h>

namespace lvi::plant {
namespace {

btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }

btQuaternion ToBtQuat(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q(r);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}

std::string Str(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

void CheckVector(const Eigen::VectorXd& v, int n, const char* name, const char* what) {
  if (v.size() != n) {
    throw PlantError("expected " + std::to_string(n) + " joint " + what + ", got " +
                     std::to_string(v.size()));
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) {
      throw PlantError(std::string(name) + "[" + std::to_string(i) + "] is " + Str(v[i]));
    }
  }
}

// Principal axes of a symmetric inertia: columns of a proper rotation P, with I = P diag(d) P'.
void PrincipalAxes(const Eigen::Matrix3d& inertia, Eigen::Matrix3d& p, Eigen::Vector3d& d) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (inertia + inertia.transpose()));
  p = es.eigenvectors();
  d = es.eigenvalues();
  if (p.determinant() < 0.0) p.col(2) = -p.col(2);
}

// Bullet 3.24's btMultiBodyDynamicsWorld hands multibody constraints to the solver only through
// simulation islands, which need colliders; with islands off it passes the number of *typed*
// constraints as the number of multibody constraints (0 here), so joint limits would never act.
// This world solves every multibody constraint (the joint limits) in one group instead.
class PlantWorld : public btMultiBodyDynamicsWorld {
 public:
  using btMultiBodyDynamicsWorld::btMultiBodyDynamicsWorld;
  void solveConstraints(btContactSolverInfo& info) override {
    solveExternalForces(info);  // ABA and qd += h qdd; sorts the constraints
    if (m_sortedMultiBodyConstraints.size() > 0) {
      m_multiBodyConstraintSolver->solveMultiBodyGroup(
          nullptr, 0, nullptr, 0, nullptr, 0, &m_sortedMultiBodyConstraints[0],
          m_sortedMultiBodyConstraints.size(), info, nullptr, nullptr);
    }
    solveInternalConstraints(info);  // applies the constraint velocity changes
  }
};

}  // namespace

struct BulletPlant::Impl {
  explicit Impl(const model::Model& m, const PlantSettings& s);
  ~Impl();
  // The constructor's work; it may throw PlantError after Bullet objects were allocated, so the
  // constructor releases them (Release) before rethrowing (~Impl does not run then).
  void Build(const model::Model& m, const PlantSettings& s);
  void CheckSettings(const PlantSettings& s) const;
  void CheckModelSizes(const model::Model& m) const;
  void CopyJointParameters(const model::Model& m, const PlantSettings& s);
  void MakeWorld(const PlantSettings& s);
  void MakeMultiBody(const model::Model& m, const PlantSettings& s);
  void SetupLink(const model::Model& m, const PlantSettings& s, int i, Eigen::Matrix3d& p_parent,
                 const Eigen::Vector3d& c_parent);
  void AddPositionLimits();
  void AllocateScratch();
  void Release();

  void ReadState();
  // Rotor-inertia actuator model at the current Bullet state: fills link_tau from tau_joint.
  void ActuatorModel(const Eigen::VectorXd& tau_joint);
  // Bullet's ABA at the current state with joint torques tau and gravity, dt = 0 (no state
  // change); writes joint accelerations to out.
  void DryRunAba(const Eigen::VectorXd& tau, Eigen::VectorXd& out);
  void SetState(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

  int n;
  PlantSettings settings;
  double h;  // substep
  Eigen::VectorXd q_min, q_max, tau_max, ia;
  Eigen::VectorXd visc, coul_pos, coul_neg, gear;  // joint-side viscous, motor Coulomb, G
  std::vector<double> link_mass;                    // as given to Bullet
  Eigen::Vector3d gravity;

  btDefaultCollisionConfiguration* config = nullptr;
  btCollisionDispatcher* dispatcher = nullptr;
  btDbvtBroadphase* broadphase = nullptr;
  btMultiBodyConstraintSolver* solver = nullptr;
  btMultiBodyDynamicsWorld* world = nullptr;
  btMultiBody* mb = nullptr;
  std::vector<btMultiBodyJointLimitConstraint*> limits;

  // Scratch (sized at construction).
  btAlignedObjectArray<btScalar> sr, sr2;
  btAlignedObjectArray<btVector3> sv, sv2;
  btAlignedObjectArray<btMatrix3x3> sm;
  btAlignedObjectArray<btScalar> force, delta;
  mutable btAlignedObjectArray<btVector3> omega, vel;
  Eigen::MatrixXd a_mat;              // I + H_b^-1 Ia
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  Eigen::VectorXd qdd0, qdd_sol, tau_sat, tau_tot;

  Eigen::VectorXd q, qd, qd_prev, applied_tau, link_tau, qdd;
  double time = 0.0;
  int64_t steps = 0;
  StepInfo info;
};

BulletPlant::Impl::Impl(const model::Model& m, const PlantSettings& s)
    : n(m.nq), settings(s), lu(m.nq > 0 ? m.nq : 1) {
  try {
    Build(m, s);
  } catch (...) {
    Release();
    throw;
  }
}

void BulletPlant::Impl::Build(const model::Model& m, const PlantSettings& s) {
  CheckSettings(s);
  CheckModelSizes(m);
  CopyJointParameters(m, s);
  MakeWorld(s);
  MakeMultiBody(m, s);
  if (s.position_limits) AddPositionLimits();
  AllocateScratch();
}

void BulletPlant::Impl::CheckSettings(const PlantSettings& s) const {
  if (n < 1) throw PlantError("expected a model with at least 1 joint, got " + std::to_string(n));
  if (n > 32) throw PlantError("expected at most 32 joints, got " + std::to_string(n));
  if (!(s.dt > 0.0) || !std::isfinite(s.dt)) throw PlantError("expected dt > 0, got " + Str(s.dt));
  if (s.substeps < 1) {
    throw PlantError("expected substeps >= 1, got " + std::to_string(s.substeps));
  }
  if (s.solver_iterations < 1) {
    throw PlantError("expected solver_iterations >= 1, got " + std::to_string(s.solver_iterations));
  }
  if (!(s.limit_erp >= 0.0 && s.limit_erp <= 1.0)) {
    throw PlantError("expected limit_erp in [0, 1], got " + Str(s.limit_erp));
  }
  if (!(s.min_link_mass > 0.0) || !(s.min_link_inertia > 0.0)) {
    throw PlantError("expected min_link_mass > 0 and min_link_inertia > 0, got " +
                     Str(s.min_link_mass) + " and " + Str(s.min_link_inertia));
  }
  if (!(s.coulomb_smoothing > 0.0)) {
    throw PlantError("expected coulomb_smoothing > 0, got " + Str(s.coulomb_smoothing));
  }
}

void BulletPlant::Impl::CheckModelSizes(const model::Model& m) const {
  const auto un = static_cast<size_t>(n);
  if (m.joint_placement.size() != un || m.joint_axis.size() != un ||
      m.joint_type.size() != un || m.mass.size() != un ||
      m.com.size() != un || m.inertia_com.size() != un || m.q_min.size() != n ||
      m.q_max.size() != n || m.tau_max.size() != n || m.armature.size() != n ||
      m.actuators.size() != un) {
    throw PlantError("expected every per-joint array of the model to have " + std::to_string(n) +
                     " entries");
  }
}

// Limits, rotor inertia, friction and gears (joint side unless noted), gravity.
void BulletPlant::Impl::CopyJointParameters(const model::Model& m, const PlantSettings& s) {
  h = s.dt / s.substeps;
  q_min = m.q_min;
  q_max = m.q_max;
  tau_max = m.tau_max;
  ia = s.rotor_inertia ? m.armature : Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    if (!(ia[i] >= 0.0) || !std::isfinite(ia[i])) {
      throw PlantError("expected armature[" + std::to_string(i) + "] >= 0, got " + Str(ia[i]));
    }
    if (!(q_min[i] <= q_max[i])) {
      throw PlantError("expected q_min[" + std::to_string(i) + "] <= q_max, got " +
                       Str(q_min[i]) + " > " + Str(q_max[i]));
    }
  }
  visc.resize(n);
  coul_pos.resize(n);
  coul_neg.resize(n);
  gear.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& act = m.actuators[static_cast<size_t>(i)];
    gear[i] = act.gear_ratio;
    visc[i] = act.viscous * act.gear_ratio * act.gear_ratio;  // joint side, N*m*s/rad
    coul_pos[i] = act.coulomb_pos;                             // motor side, N*m
    coul_neg[i] = act.coulomb_neg;
  }
  gravity = s.gravity ? m.gravity : Eigen::Vector3d::Zero();
}

void BulletPlant::Impl::MakeWorld(const PlantSettings& s) {
  config = new btDefaultCollisionConfiguration();
  dispatcher = new btCollisionDispatcher(config);
  broadphase = new btDbvtBroadphase();
  solver = new btMultiBodyConstraintSolver();
  world = new PlantWorld(dispatcher, broadphase, solver, config);
  world->setGravity(ToBt(gravity));
  btContactSolverInfo& si = world->getSolverInfo();
  si.m_numIterations = s.solver_iterations;
  si.m_splitImpulse = false;
  si.m_erp = s.limit_erp;
  si.m_erp2 = s.limit_erp;
}

// Fixed base at the origin, base frame = URDF root frame; one link per joint (revolute or prismatic, as the Model says).
void BulletPlant::Impl::MakeMultiBody(const model::Model& m, const PlantSettings& s) {
  mb = new btMultiBody(n, 0.0, btVector3(0, 0, 0), /*fixedBase=*/true, /*canSleep=*/false);
  mb->setLinearDamping(0.0);
  mb->setAngularDamping(0.0);
  mb->setMaxCoordinateVelocity(1e6);
  mb->setUseGyroTerm(true);
  mb->setHasSelfCollision(false);
  // Bullet's link frame i sits at the COM with principal axes: L_i = F_i * (c_i, P_i).
  Eigen::Matrix3d p_parent = Eigen::Matrix3d::Identity();
  Eigen::Vector3d c_parent = Eigen::Vector3d::Zero();
  link_mass.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    SetupLink(m, s, i, p_parent, c_parent);
    c_parent = m.com[static_cast<size_t>(i)];
  }
  mb->finalizeMultiDof();
  world->addMultiBody(mb);
}

// Link i from its mass, COM and inertia (principal axes p, moments clamped to the minima);
// p_parent becomes link i's principal axes.
void BulletPlant::Impl::SetupLink(const model::Model& m, const PlantSettings& s, int i,
                                  Eigen::Matrix3d& p_parent, const Eigen::Vector3d& c_parent) {
  const auto ui = static_cast<size_t>(i);
  const double mass = m.mass[ui];
  if (!(mass >= 0.0) || !std::isfinite(mass)) {
    throw PlantError("expected mass[" + std::to_string(i) + "] >= 0, got " + Str(mass));
  }
  Eigen::Matrix3d p;
  Eigen::Vector3d d;
  PrincipalAxes(m.inertia_com[ui], p, d);
  for (int k = 0; k < 3; ++k) {
    if (d[k] < -1e-12) {
      throw PlantError("expected a positive semi-definite inertia for link " + std::to_string(i) +
                       ", got principal moment " + Str(d[k]));
    }
    d[k] = std::max(d[k], s.min_link_inertia);
  }
  const double bt_mass = std::max(mass, s.min_link_mass);
  link_mass[ui] = bt_mass;
  const Eigen::Isometry3d& pl = m.joint_placement[ui];
  const Eigen::Vector3d axis = m.joint_axis[ui].normalized();
  const Eigen::Matrix3d r_pl = p_parent.transpose() * pl.linear() * p;  // L_i in L_{i-1}, q = 0
  const Eigen::Vector3d e = p_parent.transpose() * (pl.translation() - c_parent);
  const Eigen::Vector3d dv = p.transpose() * m.com[ui];
  const Eigen::Vector3d axis_local = p.transpose() * axis;
  // Both joint types take the same frame data (Bullet: the axis in the link's frame); a
  // prismatic link slides along it by q metres.
  if (m.joint_type[ui] == model::JointType::kPrismatic) {
    mb->setupPrismatic(i, bt_mass, ToBt(d), i - 1, ToBtQuat(r_pl.transpose()), ToBt(axis_local),
                       ToBt(e), ToBt(dv), true);
  } else {
    mb->setupRevolute(i, bt_mass, ToBt(d), i - 1, ToBtQuat(r_pl.transpose()), ToBt(axis_local),
                      ToBt(e), ToBt(dv), true);
  }
  mb->getLink(i).m_jointDamping = 0.0;
  mb->getLink(i).m_jointFriction = 0.0;
  p_parent = p;
}

// One joint-limit constraint per joint with finite limits (the hard stops).
void BulletPlant::Impl::AddPositionLimits() {
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(q_min[i]) && std::isfinite(q_max[i])) {
      auto* c = new btMultiBodyJointLimitConstraint(mb, i, q_min[i], q_max[i]);
      c->setMaxAppliedImpulse(1e9);
      c->finalizeMultiDof();  // allocate its Jacobians now, not in the first Step()
      limits.push_back(c);
      world->addMultiBodyConstraint(c);
    }
  }
}

// Every per-step buffer at its final size: Step() never allocates.
void BulletPlant::Impl::AllocateScratch() {
  force.resize(6 + n, 0.0);
  delta.resize(6 + n, 0.0);
  omega.resize(n + 1);
  vel.resize(n + 1);
  a_mat = Eigen::MatrixXd::Identity(n, n);
  qdd0 = Eigen::VectorXd::Zero(n);
  qdd_sol = Eigen::VectorXd::Zero(n);
  tau_sat = Eigen::VectorXd::Zero(n);
  tau_tot = Eigen::VectorXd::Zero(n);
  q = Eigen::VectorXd::Zero(n);
  qd = Eigen::VectorXd::Zero(n);
  qd_prev = Eigen::VectorXd::Zero(n);
  applied_tau = Eigen::VectorXd::Zero(n);
  link_tau = Eigen::VectorXd::Zero(n);
  qdd = Eigen::VectorXd::Zero(n);
}

BulletPlant::Impl::~Impl() { Release(); }

void BulletPlant::Impl::Release() {
  if (world != nullptr) {
    for (auto* c : limits) world->removeMultiBodyConstraint(c);
    if (mb != nullptr) world->removeMultiBody(mb);
  }
  for (auto* c : limits) delete c;
  delete mb;
  delete world;
  delete solver;
  delete broadphase;
  delete dispatcher;
  delete config;
  limits.clear();
  mb = nullptr;
  world = nullptr;
  solver = nullptr;
  broadphase = nullptr;
  dispatcher = nullptr;
  config = nullptr;
}

void BulletPlant::Impl::ReadState() {
  for (int i = 0; i < n; ++i) {
    q[i] = mb->getJointPos(i);
    qd[i] = mb->getJointVel(i);
  }
}

void BulletPlant::Impl::SetState(const Eigen::VectorXd& q_new, const Eigen::VectorXd& qd_new) {
  mb->setBaseVel(btVector3(0, 0, 0));
  mb->setBaseOmega(btVector3(0, 0, 0));
  for (int i = 0; i < n; ++i) {
    mb->setJointPos(i, q_new[i]);
    mb->setJointVel(i, qd_new[i]);
  }
  mb->clearForcesAndTorques();
  ReadState();
}

void BulletPlant::Impl::DryRunAba(const Eigen::VectorXd& tau, Eigen::VectorXd& out) {
  mb->clearForcesAndTorques();
  const btVector3 g = ToBt(gravity);
  for (int i = 0; i < n; ++i) {
    mb->addLinkForce(i, g * link_mass[static_cast<size_t>(i)]);
    mb->addJointTorque(i, tau[i]);
  }
  mb->computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, sr, sv, sm, false, false, false);
  const int ndof = mb->getNumDofs();
  for (int i = 0; i < n; ++i) out[i] = sr[ndof + 6 + i];
  mb->clearForcesAndTorques();
}

void BulletPlant::Impl::ActuatorModel(const Eigen::VectorXd& tau_joint) {
  if (!settings.rotor_inertia || ia.isZero(0.0)) {
    link_tau = tau_joint;
    DryRunAba(tau_joint, qdd_sol);
    return;
  }
  // qdd0 = H_b^-1 (tau - n_b): Bullet's own forward dynamics (also caches what
  // calcAccelerationDeltasMultiDof needs at this q).
  DryRunAba(tau_joint, qdd0);
  // A = I + H_b^-1 Ia, column k = response to the generalized force Ia_k e_k.
  for (int k = 0; k < 6 + n; ++k) force[k] = 0.0;
  for (int k = 0; k < n; ++k) {
    force[6 + k] = ia[k];
    mb->calcAccelerationDeltasMultiDof(&force[0], &delta[0], sr2, sv2);
    force[6 + k] = 0.0;
    for (int j = 0; j < n; ++j) a_mat(j, k) = (j == k ? 1.0 : 0.0) + delta[6 + j];
  }
  // (I + H_b^-1 Ia) qdd = qdd0  <=>  (H_b + Ia) qdd = tau - n_b.
  lu.compute(a_mat);
  qdd_sol.noalias() = lu.solve(qdd0);
  link_tau = tau_joint - ia.cwiseProduct(qdd_sol);
}

BulletPlant::BulletPlant(const model::Model& model, const PlantSettings& settings)
    : impl_(std::make_unique<Impl>(model, settings)) {
  Impl& s = *impl_;
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(s.n);
  for (int i = 0; i < s.n; ++i) q0[i] = std::clamp(0.0, s.q_min[i], s.q_max[i]);
  s.SetState(q0, Eigen::VectorXd::Zero(s.n));
  // Warm up every scratch array once so that Step() never grows one.
  s.ActuatorModel(Eigen::VectorXd::Zero(s.n));
  s.DryRunAba(Eigen::VectorXd::Zero(s.n), s.qdd0);
  s.mb->calcAccelerationDeltasMultiDof(&s.force[0], &s.delta[0], s.sr2, s.sv2);
  s.mb->compTreeLinkVelocities(&s.omega[0], &s.vel[0]);
  s.SetState(q0, Eigen::VectorXd::Zero(s.n));
}

BulletPlant::~BulletPlant() = default;

void BulletPlant::Reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0) {
  Impl& s = *impl_;
  CheckVector(q0, s.n, "q0", "positions");
  CheckVector(qd0, s.n, "qd0", "velocities");
  if (s.settings.position_limits) {
    for (int i = 0; i < s.n; ++i) {
      if (q0[i] < s.q_min[i] || q0[i] > s.q_max[i]) {
        throw PlantError("q0[" + std::to_string(i) + "] = " + Str(q0[i]) + " is outside [" +
                         Str(s.q_min[i]) + ", " + Str(s.q_max[i]) + "]");
      }
    }
  }
  s.SetState(q0, qd0);
  s.time = 0.0;
  s.steps = 0;
  s.info = StepInfo();
  s.applied_tau.setZero();
  s.link_tau.setZero();
  s.qdd.setZero();
}

const StepInfo& BulletPlant::Step(const Eigen::VectorXd& tau) {
  Impl& s = *impl_;
  CheckVector(tau, s.n, "tau", "torques");
  StepInfo info;
  for (int i = 0; i < s.n; ++i) {
    double t = tau[i];
    if (s.settings.torque_saturation && std::abs(t) > s.tau_max[i]) {
      t = std::clamp(t, -s.tau_max[i], s.tau_max[i]);
      info.torque_saturated = true;
      info.saturated_mask |= (1u << i);
    }
    s.tau_sat[i] = t;
  }
  s.applied_tau = s.tau_sat;

  for (int sub = 0; sub < s.settings.substeps; ++sub) {
    s.tau_tot = s.tau_sat;
    if (s.settings.friction) {
      for (int i = 0; i < s.n; ++i) {
        // Motor-side Coulomb friction opposing the motor speed G qd, regularised near zero speed,
        // reflected through G; viscous B G^2 qd on the joint side.
        const double r = std::clamp(s.qd[i] / s.settings.coulomb_smoothing, -1.0, 1.0) *
                         (s.gear[i] < 0.0 ? -1.0 : 1.0);
        const double f_motor = r > 0.0 ? -s.coul_pos[i] * r : s.coul_neg[i] * r;
        s.tau_tot[i] += s.gear[i] * f_motor - s.visc[i] * s.qd[i];
      }
    }
    s.ActuatorModel(s.tau_tot);  // qdd_sol = (H_b + Ia)^-1 (tau - n_b), link_tau for Bullet
    s.qd_prev = s.qd;
    // Bullet creates joint-limit rows only for a joint at or past a stop at the start of the
    // step. Without rows its world step is exactly qd1 = qd0 + h qdd, q1 = q0 + h qd1 on the
    // acceleration just computed, so that case skips the world (collision, island and solver
    // machinery) and applies the same update directly.
    bool engaged = false;
    if (s.settings.position_limits) {
      for (int i = 0; i < s.n; ++i) engaged = engaged || s.q[i] <= s.q_min[i] || s.q[i] >= s.q_max[i];
    }
    if (engaged) {
      s.mb->clearForcesAndTorques();
      for (int i = 0; i < s.n; ++i) s.mb->addJointTorque(i, s.link_tau[i]);
      s.world->stepSimulation(s.h, 0, s.h);
    } else {
      for (int i = 0; i < s.n; ++i) {
        const double v = s.qd[i] + s.h * s.qdd_sol[i];
        s.mb->setJointVel(i, v);
        s.mb->setJointPos(i, s.q[i] + s.h * v);
      }
    }
    s.ReadState();
    s.qdd = (s.qd - s.qd_prev) / s.h;
  }
  s.time = static_cast<double>(++s.steps) * s.settings.dt;

  if (s.settings.position_limits) {
    constexpr double kLimitTol = 1e-4;  // rad: Bullet's stop lets q sit a hair past the limit
    for (int i = 0; i < s.n; ++i) {
      if (s.q[i] <= s.q_min[i] + kLimitTol || s.q[i] >= s.q_max[i] - kLimitTol) {
        info.at_position_limit = true;
        info.limit_mask |= (1u << i);
      }
    }
  }
  s.info = info;
  return s.info;
}

int BulletPlant::nq() const { return impl_->n; }
double BulletPlant::time() const { return impl_->time; }
int64_t BulletPlant::step_count() const { return impl_->steps; }
const Eigen::VectorXd& BulletPlant::q() const { return impl_->q; }
const Eigen::VectorXd& BulletPlant::qd() const { return impl_->qd; }
const Eigen::VectorXd& BulletPlant::applied_tau() const { return impl_->applied_tau; }
const Eigen::VectorXd& BulletPlant::link_tau() const { return impl_->link_tau; }
const Eigen::VectorXd& BulletPlant::qdd() const { return impl_->qdd; }
const StepInfo& BulletPlant::last_step() const { return impl_->info; }
const Eigen::VectorXd& BulletPlant::armature() const { return impl_->ia; }
const PlantSettings& BulletPlant::settings() const { return impl_->settings; }

double BulletPlant::KineticEnergy() const {
  const Impl& s = *impl_;
  s.mb->compTreeLinkVelocities(&s.omega[0], &s.vel[0]);  // link frames, at the COM
  double e = 0.0;
  for (int i = 0; i < s.n; ++i) {
    const btVector3& w = s.omega[i + 1];
    const btVector3& v = s.vel[i + 1];
    const btVector3& inertia = s.mb->getLinkInertia(i);
    e += 0.5 * s.mb->getLinkMass(i) * v.dot(v);
    e += 0.5 * (inertia.x() * w.x() * w.x() + inertia.y() * w.y() * w.y() +
                inertia.z() * w.z() * w.z());
    e += 0.5 * s.ia[i] * s.qd[i] * s.qd[i];
  }
  return e;
}

double BulletPlant::PotentialEnergy() const {
  const Impl& s = *impl_;
  const btVector3 g = ToBt(s.gravity);
  double e = 0.0;
  for (int i = 0; i < s.n; ++i) {
    const btVector3 p = s.mb->localPosToWorld(i, btVector3(0, 0, 0));
    e -= s.mb->getLinkMass(i) * g.dot(p);
  }
  return e;
}

void BulletPlant::Acceleration(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                               const Eigen::VectorXd& tau, Eigen::VectorXd& qdd) {
  Impl& s = *impl_;
  CheckVector(q, s.n, "q", "positions");
  CheckVector(qd, s.n, "qd", "velocities");
  CheckVector(tau, s.n, "tau", "torques");
  if (qdd.size() != s.n) qdd.resize(s.n);
  s.qd_prev = s.q;   // reuse buffers to save the state: qd_prev <- q, tau_tot <- qd
  s.tau_tot = s.qd;
  s.SetState(q, qd);
  s.ActuatorModel(tau);
  s.DryRunAba(s.link_tau, qdd);
  s.SetState(s.qd_prev, s.tau_tot);
}

}  // namespace lvi::plant
