#include "controller/control/controller.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "controller/control/obstacle.h"
#include "controller/control/safety.h"
#include "qp/qp_solver.h"
#include "qp/schemes.h"
#include "qp/soft_task.h"

namespace lvi::control {

const char* ToString(FallbackReason reason) {
  switch (reason) {
    case FallbackReason::kNone: return "none";
    case FallbackReason::kSolverFailed: return "solver_failed";
    case FallbackReason::kNonFinite: return "non_finite";
    case FallbackReason::kBadState: return "bad_state";
  }
  return "unknown";
}

struct Controller::Impl {
  Impl(model::Model m, const Scenario& s)
      : scenario(s),
        model(std::move(m)),
        data(model),
        frame_id(model.FrameId(s.frame)),
        scheme(qp::ParseScheme(s.scheme)),
        scheme_name(qp::ToString(scheme)),
        velocity(qp::IsVelocityLevel(scheme)),
        conventional(qp::IsConventional(scheme)),
        builder(model, frame_id, scheme, MakeSchemeSettings(s)),
        task_type(ParseTaskType(s.task_type)),
        rows(TaskRows(task_type)),
        torque_rows(qp::TorqueRowCount(scheme, builder.settings(), model.nq)),
        obstacle(s.obstacle.enabled ? std::make_unique<ObstacleRows>(model, s.obstacle) : nullptr),
        obstacle_rows(obstacle && !conventional ? obstacle->rows() : 0),
        qp(model.nq, rows, torque_rows),
        qp_dot(model.nq, rows),
        qp_rows(model.nq, rows, torque_rows + obstacle_rows),
        dqp(model.nq, rows),
        qp3(model.nq, 3, torque_rows),
        dqp3(model.nq, 3),
        jdot_pose(Eigen::MatrixXd::Zero(6, model.nq)),
        solver(model.nq, rows, torque_rows + obstacle_rows, MakeSolverSettings(s)),
        pinv(model.nq, rows) {
    const int n = model.nq;
    if (static_cast<int>(s.q0.size()) != n) {
      std::ostringstream os;
      os << "scenario " << s.name << ": q0: expected " << n << " joint positions, got " << s.q0.size();
      throw ScenarioError(os.str());
    }
    q0 = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), n);
    for (int i = 0; i < n; ++i) {
      if (q0[i] < model.q_min[i] || q0[i] > model.q_max[i]) {
        std::ostringstream os;
        os << "scenario " << s.name << ": q0[" << i << "] = " << q0[i] << " is outside the joint limits ["
           << model.q_min[i] << ", " << model.q_max[i] << "]";
        throw ScenarioError(os.str());
      }
    }
    task = LineTask(LineStart(model, s), s.line_delta, s.duration);
    const Eigen::Isometry3d X0 = model::FramePose(model, data, frame_id, q0);
    rot_task = OrientationTask(X0.linear(), s.task_rotation, s.duration);
    if (s.path == Scenario::Path::kWaypoints) {
      waypoints = WaypointPath(X0.translation(), X0.linear(), s.waypoints);
    } else if (s.path == Scenario::Path::kCircle) {
      circle = CirclePath(X0.translation(), X0.linear(), s.circle);
    } else if (s.path == Scenario::Path::kTargets) {
      targets = TargetPlanner(X0.translation(), X0.linear(), s.targets, task_type);
    }
    q_ref.setZero(n);
    qd_ref.setZero(n);
    x_prev.setZero(n);
    x_band.setZero(n);
    relax_lo.setConstant(n, -kInf);
    relax_target.setZero(n);
    relax_hi.setConstant(n, kInf);
    x.setZero(n);
    xdot.setZero(n);
    qdd_cmd.setZero(n);
    last_q.setZero(n);
    cmd.tau.setZero(n);
    cmd.status.x.setZero(n);
    cmd.status.qdd.setZero(n);
    for (int i = 0; i < n; ++i) {
      qp_dot.xi_lower[i] = -std::numeric_limits<double>::infinity();
      qp_dot.xi_upper[i] = std::numeric_limits<double>::infinity();
    }
  }

  // The scenario's solver settings; the network integrates one tick (1 / rate_hz) per Solve.
  static qp::Settings MakeSolverSettings(const Scenario& s) {
    qp::Settings q = s.solver;
    q.network_dt_s = 1.0 / s.rate_hz;
    return q;
  }

  static qp::SchemeSettings MakeSchemeSettings(const Scenario& s) {
    qp::SchemeSettings ss;
    ss.eta_p = s.eta_p;
    ss.mu_p = s.mu_p;
    ss.mu_v = s.mu_v;
    ss.joint_limit_conversion = s.joint_limit_conversion;
    const bool vel = qp::IsVelocityLevel(qp::ParseScheme(s.scheme));
    ss.kp = vel ? s.gains.velocity_task_kp : s.gains.task_kp;
    ss.kd = vel ? 0.0 : s.gains.task_kd;
    ss.self_motion_damping = s.gains.self_motion_damping;
    ss.torque_rows = s.torque_rows;
    return ss;
  }

  // The counters are the run's and stay (a re-handshake is not a new run); a target in flight is
  // given up at the next Step (DropTargetInFlight).
  void Reset() {
    initialized = false;
    solver.Reset();
    x_prev.setZero();
    drop_target = true;
  }

  // Hold with gravity compensation: tau = H qdd_brake + c + g (eq. 3 with a braking qdd),
  // qdd_brake = -hold_kd qd saturated at kHoldAccelFraction qdd_max: a ramp to rest.
  // Requires data.H, c, g evaluated at the measured state.
  void Hold(const Eigen::VectorXd& qd, FallbackReason reason) {
    BrakingAcceleration(qd, model.qdd_max, scenario.gains.hold_kd, kHoldAccelFraction, qdd_cmd);
    cmd.tau.noalias() = data.H * qdd_cmd;
    cmd.tau += data.c;
    cmd.tau += data.g;
    if (!AllFinite(cmd.tau)) {  // cannot happen with a finite state; keep the promise anyway
      cmd.tau = data.g;
      ZeroNonFinite(cmd.tau);
    }
    MarkFallback(reason);
  }

  void MarkFallback(FallbackReason reason) {
    cmd.status.fallback = true;
    cmd.status.fallback_reason = reason;
    ++counters.fallbacks;
    // Resume from the measured state when the solver recovers (no jump, no stale reference).
    initialized = false;
    solver.ResetAfterFailure();  // the network keeps its state (qp_solver.h)
  }

  const Command& Step(const JointState& state, double t) {
    const int n = model.nq;
    ControlStatus& st = cmd.status;
    cmd.t = t;
    cmd.state_seq = state.seq;
    st.scheme = scheme_name.c_str();
    st.solver_used = !conventional;
    st.solver_status = qp::Status::kInvalidInput;
    st.solver_status_name = "none";
    st.task_relaxed = false;
    st.task_residual = 0.0;
    st.iterations = 0;
    st.kkt_residual = 0.0;
    st.solve_us = 0.0;
    st.fallback = false;
    st.fallback_reason = FallbackReason::kNone;
    st.clamped_joints = 0;
    st.tau_ratio = 0.0;
    st.clearance = kInf;
    ++counters.steps;

    const bool good = state.q.size() == n && state.qd.size() == n && std::isfinite(t) &&
                      AllFinite(state.q) && AllFinite(state.qd);
    if (!good) {
      ++counters.bad_states;
      if (have_last_q) {
        model::ComputeGravity(model, data, last_q);
        cmd.tau = data.g;
      } else {
        cmd.tau.setZero();
      }
      st.x.setZero();
      st.qdd.setZero();
      MarkFallback(FallbackReason::kBadState);
      Finish();
      return cmd;
    }
    const Eigen::VectorXd& q = state.q;
    const Eigen::VectorXd& qd = state.qd;
    last_q = q;
    have_last_q = true;

    // Reference integration of the previous tick's solution (semi-implicit Euler).
    if (!initialized) {
      q_ref = q;
      qd_ref = qd;
      x_prev.setZero();
      x_band = qd;
      initialized = true;
      last_t = t;
    } else {
      const double dt = t > last_t ? t - last_t : 0.0;
      last_t = t > last_t ? t : last_t;
      if (velocity) {
        q_ref += dt * x_prev;  // q_ref = integral of x
      } else {
        qd_ref += dt * x_prev;  // qd_ref = integral of x = qdd
        q_ref += dt * qd_ref;
      }
    }

    try {
      model::ComputeAll(model, data, frame_id, q, qd);
    } catch (...) {
      // Cannot happen for a finite state of the right size; keep the no-throw promise anyway.
      cmd.tau.setZero();
      st.x.setZero();
      st.qdd.setZero();
      MarkFallback(FallbackReason::kNonFinite);
      Finish();
      return cmd;
    }
    if (scenario.path == Scenario::Path::kTargets) {
      DropTargetInFlight(t, qd);
      PlanPendingTarget(t, q, qd);
    }
    drop_target = false;
    Reference(t, qref, rot_ref);
    const TaskReference& ref = qref;
    line_ref = ref;
    st.ee_position = data.p;
    st.ee_reference = ref.r;
    st.ee_error = (ref.r - data.p).norm();
    st.orientation_error = OrientationError(rot_ref.R, data.R).norm();
    if (scenario.path == Scenario::Path::kTargets) UpdateTarget(t, st);
    if (obstacle) {
      st.clearance = obstacle->Clearance(q);
      if (st.clearance < counters.min_clearance) counters.min_clearance = st.clearance;
    }

    bool solved = false;
    try {
      BuildTaskQp(q, qd, ref);  // eqs. (11)-(14) or (19)-(22)
      solved = SolveQp(q, qd, st);
    } catch (...) {
      // Size errors cannot happen (sized here); a factorisation failure in the pseudoinverse
      // schemes (e.g. W not positive definite) is a solver failure.
      solved = false;
    }
    if (inject_failures > 0) {
      --inject_failures;
      solved = false;
    }

    const Gains& k = scenario.gains;
    if (!solved) {
      st.x = x;
      Hold(qd, FallbackReason::kSolverFailed);
    } else if (!AllFinite(x) || (velocity && !AllFinite(xdot))) {
      st.x.setZero();
      Hold(qd, FallbackReason::kNonFinite);
    } else {
      if (velocity) {
        // qdd_cmd = xdot + Kd_j (x - qd) + Kp_j (q_ref - q)
        qdd_cmd = xdot;
        qdd_cmd += k.joint_kd * (x - qd);
        qdd_cmd += k.joint_kp * (q_ref - q);
      } else {
        // qdd_cmd = x + Kd_j (qd_ref - qd) + Kp_j (q_ref - q)
        qdd_cmd = x;
        qdd_cmd += k.joint_kd * (qd_ref - qd);
        qdd_cmd += k.joint_kp * (q_ref - q);
      }
      if (!conventional) {
        // Tracking feedback on top of a bounded x must not carry a joint past its velocity limit.
        GuardVelocityLimit(qd, model.qd_max, model.qdd_max, 1.0 / scenario.rate_hz,
                           kVelocityGuardMargin, qdd_cmd);
      }
      cmd.tau.noalias() = data.H * qdd_cmd;  // eq. (3): tau = H qdd + c + g
      cmd.tau += data.c;
      cmd.tau += data.g;
      st.x = x;
      if (!AllFinite(cmd.tau)) {
        Hold(qd, FallbackReason::kNonFinite);
      } else {
        x_prev = x;
        x_band = x;
      }
    }
    st.qdd = qdd_cmd;
    if (st.ee_error > counters.max_ee_error) counters.max_ee_error = st.ee_error;
    if (st.orientation_error > counters.max_orientation_error) {
      counters.max_orientation_error = st.orientation_error;
    }
    Finish();
    return cmd;
  }

  // The reference at task time t from the scenario's path table.
  void Reference(double t, TaskReference& pos, OrientationReference& rot) const {
    switch (scenario.path) {
      case Scenario::Path::kLine:
        pos = task.At(t);
        rot = rot_task.At(t);
        return;
      case Scenario::Path::kWaypoints: waypoints.At(t, pos, rot); return;
      case Scenario::Path::kCircle: circle.At(t, pos, rot); return;
      case Scenario::Path::kTargets:
        targets.At(t, pos, rot);  // a position task: the start orientation, held
        return;
    }
  }

  TargetReject SubmitTarget(const Target& g, const char* frame) {
    ++counters.targets_received;
    const TargetReject why = CheckTarget(g, frame);
    if (why != TargetReject::kNone) {
      ++counters.targets_rejected[static_cast<size_t>(why)];
      return why;
    }
    ++counters.targets_accepted;
    last_target_seq = g.seq;
    pending_target = g;
    have_pending_target = true;
    return why;
  }

  TargetReject CheckTarget(const Target& g, const char* frame) const {
    if (!g.position.allFinite() || !g.rotation.allFinite() || !std::isfinite(g.max_speed) ||
        !std::isfinite(g.max_acceleration)) {
      return TargetReject::kNonFinite;
    }
    if (g.max_speed < 0.0 || g.max_acceleration < 0.0) return TargetReject::kBadLimit;
    // "" names the task's frame.
    if (frame == nullptr || (frame[0] != '\0' && scenario.frame.compare(frame) != 0)) {
      return TargetReject::kUnknownFrame;
    }
    if (scenario.path != Scenario::Path::kTargets) return TargetReject::kNotTargets;
    if (g.seq <= last_target_seq) return TargetReject::kOutOfOrder;
    if (g.has_rotation && task_type == TaskType::kPosition) return TargetReject::kRotation;
    return TargetReject::kNone;
  }

  // A target submitted since the last tick: planned from this tick's reference (or the measured
  // p and J_v qd; TargetPlanner::Plan). data holds this tick's model terms. A plan from the
  // measured state (the reference jumps to the arm: after a give-up or a fallback) restarts the
  // joint references from the measured state too, as after (re)initialisation: the joint
  // feedback must not pull back towards where the relaxed task had left them.
  void PlanPendingTarget(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
    if (!have_pending_target) return;
    have_pending_target = false;
    if (targets.Plan(pending_target, t, MeasuredFrame(qd))) {
      q_ref = q;
      qd_ref = qd;
      x_band = qd;
    }
  }

  // The task frame's measured state from this tick's model terms (data).
  FrameState MeasuredFrame(const Eigen::VectorXd& qd) const {
    FrameState m;
    m.p = data.p;
    m.R = data.R;
    for (int k = 0; k < 3; ++k) {
      for (int j = 0; j < model.nq; ++j) {
        m.v[k] += data.J_pose(k, j) * qd[j];
        m.w[k] += data.J_pose(3 + k, j) * qd[j];
      }
    }
    return m;
  }

  // The first Step after Reset (the plant was missing, the arm may be anywhere near): a target
  // still moving is given up and counted so; the reference stops from the measured state
  // (TargetPlanner::Drop). A target submitted meanwhile is planned after it, as usual.
  void DropTargetInFlight(double t, const Eigen::VectorXd& qd) {
    if (!drop_target || targets.state() != TargetState::kMoving) return;
    targets.Drop(t, MeasuredFrame(qd));
    ++counters.targets_given_up;
  }

  void UpdateTarget(double t, ControlStatus& st) {
    const TargetState before = targets.state();
    const TargetState now = targets.Update(t, data.p, data.R);
    if (now != before && now == TargetState::kReached) {
      const double s = targets.reached_after();
      const int64_t k = counters.targets_reached++;
      if (k < ControllerCounters::kReachTimes) {
        counters.reach_s[static_cast<size_t>(k)] = s;
        counters.reach_seq[static_cast<size_t>(k)] = targets.seq();
      }
      counters.sum_reach_s += s;
      counters.max_reach_s = std::max(counters.max_reach_s, s);
    } else if (now != before && now == TargetState::kGivenUp) {
      ++counters.targets_given_up;
    }
    st.target_seq = targets.seq();
    st.target_state = now;
    st.target_distance = now == TargetState::kNone ? 0.0 : (targets.goal() - data.p).norm();
    st.target_angle =
        now == TargetState::kNone ? 0.0 : OrientationError(targets.goal_rotation(), data.R).norm();
  }

  // Controller::SchemeQp: the model terms, the references at t, the scheme's QP and its rows.
  const qp::QpProblem& SchemeQp(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double t) {
    model::CheckJointVector(model, q, "q");
    model::CheckJointVector(model, qd, "qd");
    model::ComputeAll(model, data, frame_id, q, qd);
    Reference(t, qref, rot_ref);  // the scenario's path (a [targets] scenario: the current plan)
    line_ref = qref;
    BuildTaskQp(q, qd, qref);
    return WithObstacleRows(q, qd);
  }

  // The scheme's QP into `qp`. A position task is qp::BuildQp's exactly. Orientation and pose
  // tasks: W, b and the bounds from qp::BuildQp (into the 3-row scratch qp3, whose task rows
  // are not used), the m task rows from FillTaskRows. Allocation-free.
  void BuildTaskQp(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const TaskReference& ref) {
    if (task_type == TaskType::kPosition) {
      builder.Build(data, q, qd, qref, qp);
      return;
    }
    builder.Build(data, q, qd, qref, qp3);
    qp.W = qp3.W;
    qp.b = qp3.b;
    qp.xi_lower = qp3.xi_lower;
    qp.xi_upper = qp3.xi_upper;
    if (torque_rows > 0) {  // the torque rows do not depend on the task rows
      qp.A = qp3.A;
      qp.a_lower = qp3.a_lower;
      qp.a_upper = qp3.a_upper;
    }
    const qp::SchemeSettings& ss = builder.settings();
    FillTaskRows(task_type, velocity, ss.kp, ss.kd, data, qd, ref, rot_ref, qp.J, qp.d);
  }

  // The velocity-level derivative data into `dqp`, like BuildTaskQp.
  void BuildTaskDerivative(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
    if (task_type == TaskType::kPosition) {
      builder.BuildDerivative(data, q, qd, qref, dqp);
      return;
    }
    builder.BuildDerivative(data, q, qd, qref, dqp3);
    dqp.W = dqp3.W;
    dqp.b = dqp3.b;
    dqp.xi_lower = dqp3.xi_lower;
    dqp.xi_upper = dqp3.xi_upper;
    model::PoseJacobianDerivative(model, data, frame_id, qd, jdot_pose);
    FillTaskRowsDerivative(task_type, builder.settings().kp, data, jdot_pose, qd,
                           line_ref, rot_ref, dqp.J, dqp.d);
  }

  // Solves the QP built in `qp`: x (and xdot at the velocity level). True when x is usable.
  bool SolveQp(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, ControlStatus& st) {
    if (conventional) {
      x = pinv.Solve(qp);
      if (velocity) {
        // pinv_mvn: xdot from the derivative of the KKT system (no numerical differentiation):
        // W xd + (Wdot x + bdot - Jdot' y) - J' yd = 0,  J xd = ddot - Jdot x.
        BuildTaskDerivative(q, qd);
        qp_dot.W = qp.W;
        qp_dot.J = qp.J;
        qp_dot.b.noalias() = dqp.W * x;
        qp_dot.b += dqp.b;
        qp_dot.b.noalias() -= dqp.J.transpose() * pinv.y();
        qp_dot.d = dqp.d;
        qp_dot.d.noalias() -= dqp.J * x;
        xdot = pinv.Solve(qp_dot);
      }
      return true;
    } else {
      // The scheme's QP; if J x = d cannot be met inside the box, its soft-task relaxation.
      const qp::SoftTaskInfo* info = nullptr;
      if (velocity) {
        BuildTaskDerivative(q, qd);
        ApplyAccelerationBand();
        info = &solver.Solve(WithObstacleRows(q, qd), dqp);  // x = qd, xdot = qdd (after eq. 30)
        xdot = solver.xdot();
        ClampToBand(xdot);
      } else {
        DampedPositionBounds(q, qd);
        solver.SetRelaxationBounds(relax_lo, relax_hi);
        // Damp, at the task's own rate, the motion the relaxed task cannot use (below).
        relax_target = -scenario.gains.task_kd * qd;
        solver.SetRelaxationTarget(relax_target);
        info = &solver.Solve(WithObstacleRows(q, qd));
      }
      x = solver.x();
      st.solver_status = info->status;
      st.solver_status_name = info->status_name;
      st.task_relaxed = info->relaxed;
      st.task_residual = info->task_residual;
      st.iterations = info->iterations;
      st.kkt_residual = info->kkt_residual;
      st.solve_us = info->solve_us;
      if (info->status != qp::Status::kSolved) ++counters.solver_not_solved;
      if (info->relaxed) ++counters.relaxed_ticks;
      if (info->iterations > counters.max_iterations) counters.max_iterations = info->iterations;
      return info->usable;
    }
  }

  // The QP to solve: `qp` itself, or (with [obstacle]) a copy with one distance row per point
  // appended after the torque rows. Copies between equal sizes: no allocation.
  const qp::QpProblem& WithObstacleRows(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
    if (obstacle_rows == 0) return qp;
    qp_rows.W = qp.W;
    qp_rows.b = qp.b;
    qp_rows.J = qp.J;
    qp_rows.d = qp.d;
    qp_rows.xi_lower = qp.xi_lower;
    qp_rows.xi_upper = qp.xi_upper;
    for (int k = 0; k < torque_rows; ++k) {
      qp_rows.A.row(k) = qp.A.row(k);
      qp_rows.a_lower[k] = qp.a_lower[k];
      qp_rows.a_upper[k] = qp.a_upper[k];
    }
    obstacle->Build(q, qd, velocity, qp_rows, torque_rows);
    return qp_rows;
  }

  // Velocity level: eq. (22) has no acceleration limit, so x is also kept within
  // kVelocityLevelAccelFraction qdd_max * (1 / rate_hz) of the previous tick's x (of the
  // measured qd after (re)initialisation): |x_k - x_k-1| / dt stays inside the limit. On a joint
  // where that band is the tighter bound, the bound moves at +-a (its xdot when active).
  // Where the band would cross eq. (22)'s box, the box wins (the position/velocity limit).
  void ApplyAccelerationBand() {
    const double h = 1.0 / scenario.rate_hz;
    for (int i = 0; i < model.nq; ++i) {
      const double a = kVelocityLevelAccelFraction * model.qdd_max[i];
      if (!std::isfinite(a)) continue;
      const double lo = std::min(x_band[i] - a * h, qp.xi_upper[i]);
      const double hi = std::max(x_band[i] + a * h, qp.xi_lower[i]);
      if (lo > qp.xi_lower[i]) {
        qp.xi_lower[i] = lo;
        dqp.xi_lower[i] = -a;
      }
      if (hi < qp.xi_upper[i]) {
        qp.xi_upper[i] = hi;
        dqp.xi_upper[i] = a;
      }
    }
  }

  // Acceleration level, relaxed ticks only (qp::SoftTaskSolver's relaxation bounds): the
  // position limits in the damped, cascaded form, mu_v (clamp(mu_p (crit -+ q), +-qd_max) - qd)
  // (the term qp::JointLimitConversion::kCascaded adds; implied there already). With eq. (14)
  // as written the task's least squares can pull a joint through its critical position against
  // an undamped spring and into its stop (tests/fault past_limit: 0.158 rad past the limit
  // without this, vs 0.073 at the start).
  void DampedPositionBounds(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
    const qp::SchemeSettings& ss = builder.settings();
    const qp::JointLimits& lim = builder.limits();
    for (int i = 0; i < model.nq; ++i) {
      double cl = 0.0, cu = 0.0;
      qp::CriticalPositions(ss.eta_p, lim.q_min[i], lim.q_max[i], &cl, &cu);
      const double vmax = lim.qd_max[i];
      const double vlo = std::isfinite(cl) ? std::clamp(ss.mu_p * (cl - q[i]), -vmax, vmax) : -vmax;
      const double vhi = std::isfinite(cu) ? std::clamp(ss.mu_p * (cu - q[i]), -vmax, vmax) : vmax;
      relax_lo[i] = std::isfinite(vlo) ? ss.mu_v * (vlo - qd[i]) : -kInf;
      relax_hi[i] = std::isfinite(vhi) ? ss.mu_v * (vhi - qd[i]) : kInf;
    }
  }

  // The feed-forward xdot keeps to the band's rate too: near a singularity the sensitivity of
  // an exact solution can be far larger than the band lets x change.
  void ClampToBand(Eigen::VectorXd& v) const {
    for (int i = 0; i < model.nq; ++i) {
      const double a = kVelocityLevelAccelFraction * model.qdd_max[i];
      if (std::isfinite(a)) v[i] = std::clamp(v[i], -a, a);
    }
  }

  void Finish() {
    double ratio = 0.0;  // max_i |tau_i| / tau_max_i before the clamp
    for (int i = 0; i < model.nq; ++i) {
      const double t = model.tau_max[i];
      if (std::isfinite(t) && t > 0.0) ratio = std::max(ratio, std::abs(cmd.tau[i]) / t);
    }
    cmd.status.tau_ratio = ratio;
    if (ratio > counters.max_tau_ratio) counters.max_tau_ratio = ratio;
    cmd.status.clamped_joints = ClampTorque(model.tau_max, cmd.tau);
    if (cmd.status.clamped_joints > 0) ++counters.clamped_ticks;
  }

  Scenario scenario;
  model::Model model;
  model::Data data;
  int frame_id;
  qp::Scheme scheme;
  std::string scheme_name;
  bool velocity;
  bool conventional;
  qp::SchemeBuilder builder;
  TaskType task_type;
  int rows;  // task rows: 3 (position, orientation) or 6 (pose)
  int torque_rows;                         // qp::TorqueRowCount (0 unless [bounds] torque_rows)
  std::unique_ptr<ObstacleRows> obstacle;  // [obstacle] (null: none)
  int obstacle_rows;                       // its rows in the QP (0 for conventional schemes)
  qp::QpProblem qp, qp_dot;
  qp::QpProblem qp_rows;  // qp with the obstacle rows (used when obstacle_rows > 0)
  qp::QpData dqp;
  qp::QpProblem qp3;          // orientation/pose tasks: W, b, bounds from qp::BuildQp
  qp::QpData dqp3;
  Eigen::MatrixXd jdot_pose;  // 6 x n
  OrientationTask rot_task;
  OrientationReference rot_ref;
  TaskReference line_ref;
  qp::SoftTaskSolver solver;  // the scheme QP with the scenario's method, and its relaxation
  qp::PseudoinverseSolver pinv;
  TaskReference qref;  // this tick's reference; the schemes read its qp::TaskReference part
  LineTask task;
  WaypointPath waypoints;  // [waypoints]
  CirclePath circle;       // [circle]
  TargetPlanner targets;   // [targets]
  Target pending_target;   // submitted, planned at the next Step
  bool have_pending_target = false;
  bool drop_target = false;  // set by Reset: DropTargetInFlight at the next Step
  int64_t last_target_seq = std::numeric_limits<int64_t>::min();
  Eigen::VectorXd q0, q_ref, qd_ref, x_prev, x_band, x, xdot, qdd_cmd, last_q, relax_lo, relax_hi,
      relax_target;

  static constexpr double kInf = std::numeric_limits<double>::infinity();
  bool initialized = false;
  bool have_last_q = false;
  double last_t = 0.0;
  int inject_failures = 0;
  Command cmd;
  ControllerCounters counters;
};

Controller::Controller(const Scenario& scenario)
    : Controller(LoadScenarioModel(scenario), scenario) {}

Controller::Controller(model::Model model, const Scenario& scenario) {
  if (!IsKnownScheme(scenario.scheme)) {
    throw ScenarioError("scheme: " + UnknownSchemeMessage(scenario.scheme));
  }
  impl_ = std::make_unique<Impl>(std::move(model), scenario);
}

Controller::~Controller() = default;

const Command& Controller::Step(const JointState& state, double t) { return impl_->Step(state, t); }
void Controller::Reset() { impl_->Reset(); }
const qp::QpProblem& Controller::SchemeQp(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                          double t) {
  return impl_->SchemeQp(q, qd, t);
}
const model::Model& Controller::model() const { return impl_->model; }
const Scenario& Controller::scenario() const { return impl_->scenario; }
const LineTask& Controller::task() const { return impl_->task; }
TargetReject Controller::SubmitTarget(const Target& target, const char* frame) {
  return impl_->SubmitTarget(target, frame);
}
void Controller::Reference(double t, TaskReference& pos, OrientationReference& rot) const {
  impl_->Reference(t, pos, rot);
}
const std::string& Controller::scheme() const { return impl_->scheme_name; }
bool Controller::velocity_level() const { return impl_->velocity; }
int Controller::num_joints() const { return impl_->model.nq; }
int Controller::frame_id() const { return impl_->frame_id; }
const ControllerCounters& Controller::counters() const { return impl_->counters; }
const qp::Settings& Controller::solver_settings() const { return impl_->solver.settings(); }
bool Controller::Finished(double t) const { return t >= impl_->scenario.total_time(); }
void Controller::InjectSolverFailureForTest(int ticks) { impl_->inject_failures = ticks; }

}  // namespace lvi::control
