#pragma once
// The redundancy-resolution schemes of the paper as one unified QP (eqs. 23-25), and the
// conventional pseudoinverse schemes (no limits) for comparison.
//
//   acceleration level, x = qdd (rad/s^2):
//     MTN  W = H^2, b = H (c + g)          (eq. 11, minimum torque norm)
//     IWT  W = H,   b = c + g              (inertia-weighted torque)
//     MAN  W = I,   b = 0                  (minimum acceleration norm)
//     d = rdd_d + Kd (rd_d - J qd) + Kp (r_d - p) - Jdot qd     (eq. 12 with feedback)
//     xi+- from eq. (14): joint limits through eq. (9), velocity limits through eq. (10),
//     acceleration limits.
//   velocity level, x = qd (rad/s):
//     MKE  W = H,   b = 0                  (eq. 16, minimum kinetic energy)
//     MVN  W = I,   b = 0                  (minimum velocity norm)
//     d = rd_d + Kp (r_d - p)                                    (eq. 20 with feedback)
//     xi+- from eq. (22).
//   conventional (no limits; xi+- = -+inf; solved in closed form by PseudoinverseSolver):
//     conventional_mtn  W = H^2, b = H (c + g), x = qdd   (Hollerbach-Suh local torque opt.)
//     pinv_man          W = I,   b = 0,         x = qdd   (qdd = J^+ (rdd_a))
//     pinv_mvn          W = I,   b = 0,         x = qd    (qd  = J^+ rd)
//   With Kp = Kd = 0 (the defaults) these are exactly the paper's equations.
//
// Eq. (9) with theta- < 0 < theta+ (the paper's assumption) is used as written:
//   mu_p (eta_p theta- - theta) <= qdd <= mu_p (eta_p theta+ - theta).
// Otherwise (both limits on one side of zero, or one of them zero) eta_p theta+- is replaced by
// the point a fraction eta_p of the way from the range's midpoint c to the limit,
//   c + eta_p (theta+- - c),  c = (theta- + theta+)/2,
// so the critical zones stay inside [theta-, theta+] at both ends with width
// (1 - eta_p)(theta+ - theta-)/2 each, and the bound decelerates the joint when it enters them.
// An infinite position limit (continuous joint) gives an infinite bound from (9)/(22).
//
// Units: H in kg m^2, c and g in N m, p and r in m (base frame), J in m/rad.
// Pure code: no LCM, no clock, no allocation in Build*/Solve after construction.
// Errors: wrong sizes or an unknown scheme name throw std::invalid_argument naming the value.

#include <array>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "model/arm_model.h"
#include "qp/qp_problem.h"

namespace lvi::qp {

enum class Scheme {
  kMtn,
  kIwt,
  kMan,
  kMke,
  kMvn,
  kConventionalMtn,
  kPinvMan,
  kPinvMvn,
};

// "mtn", "iwt", "man", "mke", "mvn", "conventional_mtn", "pinv_man", "pinv_mvn".
inline constexpr std::array<const char*, 8> kSchemeNames = {
    "mtn", "iwt", "man", "mke", "mvn", "conventional_mtn", "pinv_man", "pinv_mvn"};
const char* ToString(Scheme scheme);
// kSchemeNames joined by ", " ("mtn, iwt, ..., pinv_mvn"): the one list for messages and --help.
std::string SchemeNameList();
// Throws std::invalid_argument("unknown scheme 'foo'; expected one of: mtn, iwt, ...").
Scheme ParseScheme(const std::string& name);
bool IsVelocityLevel(Scheme scheme);  // mke, mvn, pinv_mvn: x = qd
bool IsConventional(Scheme scheme);   // conventional_mtn, pinv_man, pinv_mvn: no limits

// How the acceleration-level bounds (eq. 14) treat the joint position limits.
//   kPaper     exactly eq. (14): xi+ = min(mu_p (crit+ - q), mu_v (qd_max - qd), qdd_max).
//              The position term of eq. (9) acts on the acceleration like a spring with no
//              velocity term: a joint that enters the critical zone at speed v overshoots the
//              critical position by about v / sqrt(mu_p) rad, and can pass the hard limit
//              (measured: MTN's free-swinging wrist joint 5 on scenarios/paper_exact.toml).
//   kCascaded  opt-in, not in the paper: the position limit is first turned into a velocity
//              bound (as eq. 22 does at velocity level, with the critical position of eq. 9),
//              then into an acceleration bound through eq. (10)'s form:
//                xi+ = min(mu_p (crit+ - q), mu_v (min(qd_max, mu_p (crit+ - q)) - qd), qdd_max)
//                xi- = max(mu_p (crit- - q), mu_v (max(-qd_max, mu_p (crit- - q)) - qd), -qdd_max)
//              i.e. the paper's three terms plus mu_v (mu_p (crit+- - q) - qd). Within qd_max/mu_p
//              of crit+ (and inside the zone) a joint pressed against the bound follows
//              qdd = -mu_v qd - mu_v mu_p (q - crit+): a damped second-order system
//              (omega = sqrt(mu_v mu_p), damping ratio sqrt(mu_v / mu_p) / 2, 0.5 at
//              mu_p = mu_v = 20) instead of eq. (9)'s undamped spring (omega = sqrt(mu_p)), so the
//              overshoot past crit+ shrinks from ~v / sqrt(mu_p) to a fraction of
//              v / sqrt(mu_v mu_p). Where mu_p (crit+ - q) >= qd_max it equals kPaper.
//              Feasibility: the velocity bound shrinks at mu_p |qd| rad/s^2 as the joint
//              approaches; if that exceeds qdd_max the box inverts (xi- > xi+, the QP is
//              infeasible). Choose mu_p <= qdd_max / qd_max per joint (e.g. mu_p = 5 for the
//              PUMA560's 10/2 and 20/3; scenarios/paper.toml); measured: MTN on the paper
//              scenario turns infeasible with mu_p >= 12 (tests/qp free-swing test shows it).
enum class JointLimitConversion { kPaper, kCascaded };
const char* ToString(JointLimitConversion conversion);  // "paper", "cascaded"
// Throws std::invalid_argument("unknown joint limit conversion 'x'; expected one of: paper, cascaded").
JointLimitConversion ParseJointLimitConversion(const std::string& name);

struct SchemeSettings {
  double eta_p = 0.9;   // critical coefficient of eq. (9), in (0, 1)
  double mu_p = 20.0;   // intensity of eq. (9) (1/s^2) and eq. (22) (1/s)
  double mu_v = 20.0;   // intensity of eq. (10), 1/s
  // Task-space feedback on the measured end-effector error (0 = the paper's equations).
  double kp = 0.0;      // acceleration level: 1/s^2; velocity level: 1/s
  double kd = 0.0;      // acceleration level only: 1/s
  // Acceleration level only (velocity-level eq. 22 is unchanged); see JointLimitConversion.
  JointLimitConversion joint_limit_conversion = JointLimitConversion::kPaper;
  // Self-motion damping lambda (1/s), QP acceleration-level schemes only (MTN, IWT, MAN; the
  // conventional schemes stay the paper's baseline). Opt-in, not in the paper; 0 = the paper.
  // The objective becomes the scheme's W-norm of (qdd + lambda qd):
  //   min 1/2 (x + lambda qd)' W (x + lambda qd) + b' x   =>   b += lambda W qd,
  // i.e. of all accelerations that meet J x = d the one closest (in W) to the one that lets
  // every joint velocity decay at the rate lambda. The constraint fixes the task-space part,
  // so only the self-motion (null-space) velocity is damped. Why: at the acceleration level
  // nothing in eqs. (11)-(13) acts on the self-motion velocity; on a redundant frame (tool0)
  // it drifts (MAN: joint 5 at a steady 1 rad/s into its stop) or grows (MTN, IWT: the
  // Hollerbach-Suh instability), and the bounds of eq. (14) can then no longer be met.
  double self_motion_damping = 0.0;
  // Joint torque limits as inequality rows of the QP, acceleration-level QP schemes only (MTN,
  // IWT, MAN). Opt-in, not in the paper; false = the paper's QP (no rows, bit-identical).
  // tau = H qdd + c + g must stay within +-tau_max (JointLimits::tau_max), so the QP gets the
  // n rows   -tau_max - (c + g) <= H qdd <= tau_max - (c + g)   (A = H; an infinite tau_max_i
  // leaves row i unconstrained): a constraint the solver meets together with J qdd = d and the
  // box, instead of a clamp of tau after the fact. docs/SOLVER.md, "Torque rows".
  bool torque_rows = false;
};

// Rows that BuildQp adds for (scheme, settings): n with torque_rows on an MTN/IWT/MAN scheme,
// else 0. Size the solver (QpSolver / SoftTaskSolver's r) with it.
int TorqueRowCount(Scheme scheme, const SchemeSettings& settings, int n);

// Joint limits as the schemes use them (e.g. from model::Model). qd_max and qdd_max are
// symmetric magnitudes (> 0; +inf allowed).
struct JointLimits {
  Eigen::VectorXd q_min, q_max;  // rad (+-inf allowed for continuous joints)
  Eigen::VectorXd qd_max;        // rad/s
  Eigen::VectorXd qdd_max;       // rad/s^2
  Eigen::VectorXd tau_max;       // N m, symmetric (> 0; +inf allowed); used by torque_rows only
  static JointLimits FromModel(const model::Model& model) {
    return JointLimits{model.q_min, model.q_max, model.qd_max, model.qdd_max, model.tau_max};
  }
};

// Desired end-effector motion at this tick (base frame).
struct TaskReference {
  Eigen::Vector3d r = Eigen::Vector3d::Zero();    // r_d, m
  Eigen::Vector3d rd = Eigen::Vector3d::Zero();   // rdot_d, m/s
  Eigen::Vector3d rdd = Eigen::Vector3d::Zero();  // rddot_d, m/s^2
};

// The QP data's time derivatives are a QpData in its derivative role (qp_problem.h).


// Bounds of eq. (14) (acceleration level) into lower/upper (size n each); with
// settings.joint_limit_conversion == kCascaded the cascaded form (see JointLimitConversion).
void AccelerationBounds(const SchemeSettings& settings, const JointLimits& limits,
                        const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                        Eigen::VectorXd& lower, Eigen::VectorXd& upper);
// Bounds of eq. (22) (velocity level).
void VelocityBounds(const SchemeSettings& settings, const JointLimits& limits,
                    const Eigen::VectorXd& q, Eigen::VectorXd& lower, Eigen::VectorXd& upper);
// The critical positions of eq. (9): eta_p theta+- when theta- < 0 < theta+, else
// c + eta_p (theta+- - c) (see the header comment).
void CriticalPositions(double eta_p, double q_min, double q_max, double* crit_lower,
                       double* crit_upper);

// Fills qp (resized to n x 3, with TorqueRowCount rows, if needed) for `scheme` from the model
// terms in `data` (H, c, g, p, J, Jdot_qd already evaluated at q, qd, e.g. by
// model::ComputeAll). With settings.torque_rows: limits.tau_max must have n entries.
void BuildQp(Scheme scheme, const SchemeSettings& settings, const JointLimits& limits,
             const model::Data& data, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
             const TaskReference& ref, QpProblem& qp);

// Fills dqp for a velocity-level scheme (x = qd): dW/dt = Hdot (MKE) or 0, dJ/dt = Jdot,
// dd/dt = rdd_d + Kp (rd_d - J qd), dxi/dt = -mu_p qd on bounds set by eq. (22)'s position
// term and 0 on velocity-limit bounds. Hdot and Jdot are the time derivatives of H and J
// along qd (e.g. from DirectionalDerivatives). Throws for acceleration-level schemes.
void BuildQpDerivative(Scheme scheme, const SchemeSettings& settings, const JointLimits& limits,
                       const model::Data& data, const Eigen::MatrixXd& Hdot,
                       const Eigen::MatrixXd& Jdot, const Eigen::VectorXd& q,
                       const Eigen::VectorXd& qd, const TaskReference& ref, QpData& dqp);

// Hdot = dH/dt and Jdot = dJ/dt along qd, exact (no finite differences): ComputeAll at (q, qd)
// into `scratch` (a Data of the same model), then model::MassMatrixDerivative and the linear
// rows of model::PoseJacobianDerivative (into `jdot_pose`, 6 x n). Allocation-free once Hdot,
// Jdot and jdot_pose are sized. Throws model::ModelError for bad q / qd / frame_id.
void DirectionalDerivatives(const model::Model& model, model::Data& scratch, int frame_id,
                            const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                            Eigen::MatrixXd& jdot_pose, Eigen::MatrixXd& Hdot,
                            Eigen::MatrixXd& Jdot);

// Closed-form solution of the equality-only QP (bounds ignored):
//   x = W^-1 (J' y - b),  (J W^-1 J') y = d + J W^-1 b
// i.e. the (W-weighted) pseudoinverse solution. Workspace sized once; allocation-free Solve.
// A rank-deficient J W^-1 J' (singular J) is regularised by a damping of 1e-15 trace(J W^-1 J').
class PseudoinverseSolver {
 public:
  PseudoinverseSolver(int n, int m);
  const Eigen::VectorXd& Solve(const QpProblem& qp);  // throws on size mismatch
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& y() const { return y_; }

 private:
  int n_, m_;
  Eigen::LLT<Eigen::MatrixXd> w_llt_, s_llt_;
  Eigen::MatrixXd winv_jt_, s_;
  Eigen::VectorXd winv_b_, rhs_, x_, y_;
};

// Convenience for the controller: one scheme bound to a model, owning its scratch data.
class SchemeBuilder {
 public:
  SchemeBuilder(const model::Model& model, int frame_id, Scheme scheme,
                const SchemeSettings& settings = SchemeSettings());
  Scheme scheme() const { return scheme_; }
  const SchemeSettings& settings() const { return settings_; }
  const JointLimits& limits() const { return limits_; }
  // BuildQp with this builder's scheme and settings.
  void Build(const model::Data& data, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
             const TaskReference& ref, QpProblem& qp) const;
  // Velocity-level schemes: DirectionalDerivatives + BuildQpDerivative.
  void BuildDerivative(const model::Data& data, const Eigen::VectorXd& q,
                       const Eigen::VectorXd& qd, const TaskReference& ref, QpData& dqp);

 private:
  const model::Model& model_;
  int frame_id_;
  Scheme scheme_;
  SchemeSettings settings_;
  JointLimits limits_;
  model::Data scratch_;
  Eigen::MatrixXd hdot_, jdot_, jdot_pose_;
};

}  // namespace lvi::qp
