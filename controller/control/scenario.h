#pragma once
// Scenario files (TOML, read with toml++): everything that defines one run of the task.
//
// Every key (see docs/CONTROLLER.md for the full reference and scenarios/*.toml for examples):
//
//   name      = "paper"                       string, required
//   urdf      = "models/puma560/puma560.urdf" string, optional (default: the PUMA560 URDF).
//               A relative path is tried against the scenario file's folder first, then
//               against the data directory (common/paths/paths.h: the installed
//               share/lvictl or, in the build tree, the source tree).
//   frame     = "wrist_center"                string, end-effector frame (a URDF link name)
//   q0        = [0.0, 0.785398, ...]          n numbers, rad: start configuration
//   duration  = 10.0                          s, > 0: task duration T
//   hold      = 0.5                           s, >= 0, optional (default 0): time after T
//   rate_hz   = 1000.0                        Hz, in [1, 10000], optional (default 1000)
//   scheme    = "mtn"                         optional (default "mtn"); see kSchemeNames
//   The reference comes from exactly one of [line], [waypoints], [circle], [targets] (two, or
//   none, is an error; Controller::Reference):
//   [line]    start = "fk" | [x, y, z] (m);  delta = [dx, dy, dz] (m)
//   [waypoints] points = [[x, y, z], ...] (m, base frame), times = [t1, ...] (s, strictly
//             increasing, one per point, last <= duration), rotations = [[rx, ry, rz], ...] (rad,
//             base-frame rotation vectors, one per point; required for orientation and pose
//             tasks, not allowed for position tasks); control::WaypointPath
//   [circle]  center = [x, y, z] (m), normal = [nx, ny, nz] (plane normal, rotation axis),
//             turns (> 0), period (s per turn, > 0), ramp (s to speed up / slow down, optional,
//             default min(period, turns * period)); turns * period + ramp <= duration;
//             control::CirclePath
//   [targets] streamed targets (control::TargetPlanner, target.h): the start position held until
//             the first target arrives (Controller::SubmitTarget); all keys optional:
//             max_speed (m/s, > 0, default 0.1), max_acceleration (m/s^2, > 0, default 0.5),
//             tolerance (m, > 0, default 0.001: "reached"), give_up_after (s, >= 0, default 2:
//             after the planned arrival). Orientation and pose tasks hold the start orientation.
//   [task]    optional: type = "position" (default, 3 rows) | "orientation" (3) | "pose" (6);
//             frame = "link name" (the top-level frame; given both, [task]'s); rotation = [rx, ry, rz]
//             (rad, base-frame rotation vector the orientation turns by over the task, default 0:
//             the orientation at q0 held constant; control::OrientationTask)
//   [bounds]  eta_p = 0.9, mu_p = 20.0, mu_v = 20.0      (eqs. 9, 10, 22), optional
//             joint_limit_conversion = "paper" | "cascaded"  optional (default "paper" = eq. 14
//             exactly; "cascaded" = the velocity-aware form, see qp::JointLimitConversion)
//             torque_rows = false | true  optional (default false = the paper's QP): the torque
//             limits as QP rows, MTN/IWT/MAN only (qp::SchemeSettings::torque_rows)
//   [obstacle] optional: one sphere the listed points keep clear of, QP schemes only (one
//             distance row per point, qp::VelocityDistanceRow / AccelerationDistanceRow):
//             center = [x, y, z] (m), radius = R (m, > 0), margin (m, >= 0, default 0.02),
//             points = ["frame", ...] (frame names of the model, >= 1),
//             k (1/s, default 5, velocity level), k1 (1/s, default 20), k2 (1/s^2, default 100;
//             k1^2 >= 4 k2 required, acceleration level)
//   [gains]   task_kp, task_kd (1/s^2, 1/s)   task-space feedback in d, acceleration level
//             velocity_task_kp (1/s)          task-space feedback in d, velocity level
//                                             (all 0 = the paper's equations)
//             joint_kp, joint_kd (1/s^2, 1/s) joint-space tracking of the integrated reference
//             hold_kd (1/s)                   damping of the fallback hold, optional
//             self_motion_damping (1/s)       QP MTN/IWT/MAN only: b += lambda W qd, opt-in
//                                             (0 = the paper; see qp::SchemeSettings)
//   [limits]  optional overrides of the URDF limits, each either a number (all joints) or n
//             numbers: qd_max, qdd_max, tau_max (absolute values), q_min, q_max (rad),
//             and scale factors qd_scale, qdd_scale, tau_scale (multiply the limit) and
//             q_scale (shrinks [q_min, q_max] about its midpoint by the factor).
//   [solver]  optional: tolerance, inaccurate_tolerance, max_iterations, time_cap_us,
//             warm_start (bool), gamma, network_substeps, method:
//             "active_set" (default) active-set method with exact KKT solves (qp::ActiveSetSolver)
//             "projection" the paper's inversion-free LVI iteration (qp::ProjectionSolver)
//             "network"    the paper's network (30) against the moving QP (qp::NetworkSolver);
//                          its integration step network_dt is 1 / rate_hz (set by the Controller)
//             ("discrete", the old name of active_set, is refused with a line naming it)
//
// Errors: unknown keys, wrong types, out-of-range values, a missing file or a TOML syntax
// error throw ScenarioError with a one-line message that names the key, e.g.
//   "scenario paper.toml: key 'gains.task_kp': expected a number, got string".
// The joint count of q0 and of per-joint limit arrays is checked against the model by
// ApplyLimits / the Controller (they know n).

#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "controller/control/path.h"
#include "controller/control/target.h"
#include "model/arm_model.h"
#include "qp/lvi_solver.h"
#include "qp/schemes.h"

namespace lvi::control {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Scheme names accepted in scenario files and on the command line: the one list is
// qp::kSchemeNames (qp/schemes.h); SchemeNameList() joins it for messages and --help.
using qp::kSchemeNames;
using qp::SchemeNameList;
bool IsKnownScheme(const std::string& name);
// "unknown scheme \"<name>\" (expected mtn, iwt, ..., pinv_mvn)": the one message for a bad
// scheme name, in scenario files, in the Controller and for --scheme flags.
std::string UnknownSchemeMessage(const std::string& name);

struct Gains {
  double task_kp = 0.0;   // 1/s^2, acceleration level: d = rdd_a + Kd (rd - J qd) + Kp e
  double task_kd = 0.0;   // 1/s, acceleration level
  double velocity_task_kp = 0.0;  // 1/s, velocity level: d = rd + Kp e
  double joint_kp = 0.0;  // 1/s^2
  double joint_kd = 0.0;  // 1/s
  double hold_kd = 10.0;  // 1/s, fallback hold: qdd = -hold_kd qd
  double self_motion_damping = 0.0;  // 1/s, qp::SchemeSettings::self_motion_damping
};

// One limit override: absent, one value for all joints, or one per joint.
struct LimitValue {
  std::vector<double> values;  // empty = absent; size 1 = every joint; else per joint
  bool present() const { return !values.empty(); }
};

struct LimitOverrides {
  LimitValue q_min, q_max, qd_max, qdd_max, tau_max;  // absolute (rad, rad/s, rad/s^2, N*m)
  LimitValue q_scale, qd_scale, qdd_scale, tau_scale; // factors, applied after the absolutes
};

// [obstacle]: a sphere and the points kept outside it (obstacle.h builds the rows).
struct ObstacleSpec {
  bool enabled = false;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // m, base frame
  double radius = 0.0;                               // m
  double margin = 0.02;                              // m
  std::vector<std::string> points;                   // frame names
  double k = 5.0;     // 1/s, velocity level: n'J x >= -k d
  double k1 = 20.0;   // 1/s, acceleration level
  double k2 = 100.0;  // 1/s^2 (critically damped with k1 = 20)
};

struct Scenario {
  std::string name;
  std::string source_path;  // the file it came from ("" for a string)
  std::string urdf;         // resolved path of the URDF
  std::string frame = "wrist_center";
  std::string task_type = "position";                          // [task] type
  Eigen::Vector3d task_rotation = Eigen::Vector3d::Zero();     // [task] rotation, rad
  std::vector<double> q0;   // rad

  // Which table gives the reference (exactly one in a file).
  enum class Path { kLine, kWaypoints, kCircle, kTargets };
  Path path = Path::kLine;
  WaypointSpec waypoints;  // [waypoints], when path == kWaypoints
  CircleSpec circle;       // [circle], when path == kCircle
  TargetDefaults targets;  // [targets], when path == kTargets

  bool line_start_fk = true;                              // start = "fk"
  Eigen::Vector3d line_start = Eigen::Vector3d::Zero();   // m, when !line_start_fk
  Eigen::Vector3d line_delta = Eigen::Vector3d::Zero();   // m

  double duration = 10.0;  // s
  double hold = 0.0;       // s
  double rate_hz = 1000.0;
  std::string scheme = "mtn";

  // Defaults: qp::SchemeSettings's (the one place they are defined).
  double eta_p = qp::SchemeSettings().eta_p;  // eq. (9)
  double mu_p = qp::SchemeSettings().mu_p;    // eqs. (9), (22)
  double mu_v = qp::SchemeSettings().mu_v;    // eq. (10)
  qp::JointLimitConversion joint_limit_conversion = qp::JointLimitConversion::kPaper;
  bool torque_rows = false;  // [bounds] torque_rows (qp::SchemeSettings::torque_rows)
  ObstacleSpec obstacle;

  Gains gains;
  LimitOverrides limits;
  qp::Settings solver;

  double total_time() const { return duration + hold; }
};

// Reads and validates a scenario file. A bare name ("paper") is scenarios/paper.toml of the data
// directory (paths::ResolveScenario). Throws ScenarioError.
Scenario LoadScenarioFile(const std::string& name_or_path);
// Parses TOML text; relative URDF paths resolve against base_dir, then the data directory.
Scenario ParseScenario(const std::string& toml_text, const std::string& base_dir = ".",
                       const std::string& label = "<string>");

// Applies scenario.limits to a model loaded from its URDF. Throws ScenarioError when a
// per-joint array has the wrong length or a resulting limit is not valid
// (q_min < q_max, qd_max/qdd_max/tau_max > 0).
void ApplyLimits(const LimitOverrides& limits, model::Model& model);

// Loads scenario.urdf and applies the limit overrides. Throws ScenarioError (wrapping the
// model's error message) on failure.
model::Model LoadScenarioModel(const Scenario& scenario);

// The start point of the scenario's line (m, base frame): fk(q0) of its frame when
// line.start = "fk", else the explicit start. The one computation the Controller and
// PlanResume (resume.h) share. Throws ScenarioError when q0 has not model.nq entries.
Eigen::Vector3d LineStart(const model::Model& model, const Scenario& scenario);

}  // namespace lvi::control
