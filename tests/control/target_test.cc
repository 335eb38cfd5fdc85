// Streamed targets (controller/control/target.h): the planner against analytic properties and
// finite differences, the controller's checks of a submitted target, and targets in closed loop
// with the exact model plant (tests/control/closed_loop.h).
#include "controller/control/target.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "sim/targets_file.h"
#include "tests/control/closed_loop.h"

namespace lvi::control {
namespace {

using Eigen::Vector3d;
using Eigen::VectorXd;

// The time-optimal rest-to-rest time under |v| <= V, |a| <= A (bang-bang / trapezoid): the
// independent bound the issue measures against.
double OptimalTime(double D, double V, double A) {
  return D >= V * V / A ? D / V + V / A : 2.0 * std::sqrt(D / A);
}

struct Extremes {
  double max_v = 0.0, max_a = 0.0, fd_v = 0.0, fd_a = 0.0;
};

Extremes Scan(const TargetPlanner& p, double t0, double t1) {
  Extremes e;
  // The stop's end is a jerk step: there a central difference errs by up to h |jerk step| / 2
  // (about 8 h), so h is small; rounding adds about 1e-16 / h.
  const double h = 1e-6;
  TaskReference m, c, q;
  for (double t = t0 + 2 * h; t < t1; t += 0.001) {
    p.At(t - h, m);
    p.At(t, c);
    p.At(t + h, q);
    e.max_v = std::max(e.max_v, c.rd.norm());
    e.max_a = std::max(e.max_a, c.rdd.norm());
    if (t + h < p.plan_end() && t - h > p.plan_start()) {
      e.fd_v = std::max(e.fd_v, ((q.r - m.r) / (2 * h) - c.rd).norm());
      e.fd_a = std::max(e.fd_a, ((q.rd - m.rd) / (2 * h) - c.rdd).norm());
    }
  }
  return e;
}

TEST(TargetPlanner, HoldsTheStartUntilTheFirstTarget) {
  const Vector3d start(0.3, 0.0, 0.5);
  TargetPlanner p(start, TargetDefaults());
  TaskReference r;
  p.At(5.0, r);
  EXPECT_EQ(r.r, start);
  EXPECT_EQ(r.rd.norm(), 0.0);
  EXPECT_EQ(p.state(), TargetState::kNone);
}

TEST(TargetPlanner, RestToRestWithinTheLimitsAndNearTheOptimalTime) {
  const Vector3d start(0.3, 0.0, 0.5);
  for (double D : {0.01, 0.05, 0.3}) {  // acceleration-limited, both, speed-limited
    TargetDefaults d;
    d.max_speed = 0.15;
    d.max_acceleration = 0.5;
    TargetPlanner p(start, d);
    Target g;
    g.seq = 1;
    g.position = start + D * Vector3d(1, 2, -2) / 3.0;
    p.Plan(g, 1.0, start, Vector3d::Zero());
    const Extremes e = Scan(p, 1.0, p.plan_end() + 0.5);
    EXPECT_LE(e.max_v, d.max_speed * (1 + 1e-9)) << D;
    EXPECT_LE(e.max_a, d.max_acceleration * (1 + 1e-6)) << D;
    EXPECT_LT(e.fd_v, 1e-6) << D;
    EXPECT_LT(e.fd_a, 1e-5) << D;
    TaskReference end;
    p.At(p.plan_end(), end);
    EXPECT_LT((end.r - g.position).norm(), 1e-15) << D;
    EXPECT_EQ(end.rd.norm(), 0.0);
    TaskReference before;
    p.At(p.plan_end() - 1e-6, before);
    EXPECT_LT((before.r - g.position).norm(), 1e-9) << D;  // continuous into the rest
    const double T = p.plan_end() - 1.0;
    EXPECT_LE(T, OptimalTime(D, d.max_speed, d.max_acceleration) + 0.5) << D;
    EXPECT_GE(T, OptimalTime(D, d.max_speed, d.max_acceleration) - 1e-12) << D;  // sanity
  }
}

TEST(TargetPlanner, ReplanInMidMoveIsContinuousAndEndsAtTheNewTarget) {
  const Vector3d start(0.3, 0.0, 0.5);
  TargetDefaults d;
  d.max_speed = 0.15;
  d.max_acceleration = 0.5;
  TargetPlanner p(start, d);
  Target g;
  g.seq = 1;
  g.position = start + Vector3d(0.3, 0.0, 0.0);
  p.Plan(g, 0.0, start, Vector3d::Zero());
  for (double t_switch : {0.15, 0.2, 0.45, 0.55, 0.8, 1.5, 2.2}) {  // speeding up ... slowing down
    TargetPlanner q = p;
    TaskReference before;
    q.At(t_switch, before);
    ASSERT_GT(before.rd.norm(), 0.01);
    Target h;
    h.seq = 2;
    h.position = start + Vector3d(0.0, 0.2, -0.1);  // off to the side and back
    q.Plan(h, t_switch, before.r, before.rd);
    TaskReference after;
    q.At(t_switch, after);
    EXPECT_LT((after.r - before.r).norm(), 1e-15) << t_switch;
    EXPECT_LT((after.rd - before.rd).norm(), 1e-15) << t_switch;
    EXPECT_LT((after.rdd - before.rdd).norm(), 1e-12) << t_switch;
    const Extremes e = Scan(q, t_switch, q.plan_end() + 0.2);
    EXPECT_LT(e.fd_v, 1e-6);
    EXPECT_LT(e.fd_a, 1e-5);
    // The limits hold through the replan (the old planner: max |a| = 0.541, 0.774, 0.833 m/s^2
    // at 0.2, 0.8, 1.5 s); 1e-9 relative: rounding of the analytic values.
    EXPECT_LE(e.max_v, d.max_speed * (1 + 1e-9)) << t_switch;
    EXPECT_LE(e.max_a, d.max_acceleration * (1 + 1e-9)) << t_switch;
    // Not slower than stopping first and then moving from rest at the stop's end.
    const double stop_then_go =
        2.0 * before.rd.norm() / d.max_acceleration + 1.875 * before.rd.norm() / d.max_acceleration +
        OptimalTime((h.position - before.r).norm() + 0.2, d.max_speed, d.max_acceleration) + 0.5;
    EXPECT_LE(q.plan_end() - t_switch, stop_then_go) << t_switch;
    std::printf("replan at %.2f s: |v_c| = %.3f, max |v| = %.3f m/s, max |a| = %.3f m/s^2, %.3f s\n",
                t_switch, before.rd.norm(), e.max_v, e.max_a, q.plan_end() - t_switch);
    TaskReference end;
    q.At(q.plan_end(), end);
    EXPECT_LT((end.r - h.position).norm(), 1e-15);
  }
}

TEST(TargetPlanner, ReachedAndGivenUp) {
  const Vector3d start(0.3, 0.0, 0.5);
  TargetDefaults d;
  TargetPlanner p(start, d);
  Target g;
  g.seq = 7;
  g.position = start + Vector3d(0.05, 0.0, 0.0);
  p.Plan(g, 0.0, start, Vector3d::Zero());
  EXPECT_EQ(p.Update(p.plan_end() - 0.01, g.position), TargetState::kMoving);  // not before the end
  EXPECT_EQ(p.Update(p.plan_end(), g.position + Vector3d(0, 0, 0.0009)), TargetState::kReached);
  EXPECT_NEAR(p.reached_after(), p.plan_end(), 1e-12);
  TargetPlanner q(start, d);
  q.Plan(g, 0.0, start, Vector3d::Zero());
  EXPECT_EQ(q.Update(q.plan_end() + 1.0, start), TargetState::kMoving);
  EXPECT_EQ(q.Update(q.plan_end() + d.give_up_after, start), TargetState::kGivenUp);
}

// Orientation plans. The oracle for w and wd is the reference's own R(t): w = vee(Rdot R^T)
// and wd = d/dt w by central differences, independent of ExpCoordinateRates' closed form.
Vector3d Vee(const Eigen::Matrix3d& S) { return Vector3d(S(2, 1), S(0, 2), S(1, 0)); }

struct RotExtremes {
  double max_w = 0.0, max_wd = 0.0, fd_w = 0.0, fd_wd = 0.0;
};

RotExtremes ScanRotation(const TargetPlanner& p, double t0, double t1) {
  RotExtremes e;
  const double h = 1e-6;  // as Scan's

  TaskReference x;
  OrientationReference m, c, q;
  for (double t = t0 + 2 * h; t < t1; t += 0.001) {
    p.At(t - h, x, m);
    p.At(t, x, c);
    p.At(t + h, x, q);
    e.max_w = std::max(e.max_w, c.w.norm());
    e.max_wd = std::max(e.max_wd, c.wd.norm());
    if (t + h < p.plan_end() && t - h > p.plan_start()) {
      const Vector3d w_fd = Vee((q.R - m.R) / (2 * h) * c.R.transpose());
      e.fd_w = std::max(e.fd_w, (w_fd - c.w).norm());
      e.fd_wd = std::max(e.fd_wd, ((q.w - m.w) / (2 * h) - c.wd).norm());
    }
  }
  return e;
}

TEST(ExpCoordinateRates, MatchesTheDerivativesOfExp) {
  // phi(t) = p0 + p1 t + p2 t^2 (not along one axis), |phi| from 1e-3 to 2.5 rad.
  const Vector3d p1(0.3, -0.2, 0.5), p2(-0.4, 0.7, 0.1);
  const double h = 1e-5;
  for (const Vector3d& p0 : {Vector3d(1e-3, 0.0, 0.0), Vector3d(0.0, 4e-3, -2e-3),
                             Vector3d(0.2, -0.1, 0.3), Vector3d(1.5, 1.0, -1.5)}) {
    const auto phi = [&](double t) -> Vector3d { return p0 + t * p1 + t * t * p2; };
    const auto R = [&](double t) -> Eigen::Matrix3d { return ExpSO3(phi(t)); };
    const double t = 0.01;
    Vector3d w, wd, wm, wdm, wp, wdp;
    ExpCoordinateRates(phi(t), p1 + 2 * t * p2, 2 * p2, w, wd);
    ExpCoordinateRates(phi(t - h), p1 + 2 * (t - h) * p2, 2 * p2, wm, wdm);
    ExpCoordinateRates(phi(t + h), p1 + 2 * (t + h) * p2, 2 * p2, wp, wdp);
    const Vector3d w_fd = Vee((R(t + h) - R(t - h)) / (2 * h) * R(t).transpose());
    EXPECT_LT((w - w_fd).norm(), 1e-9) << p0.transpose();
    EXPECT_LT((wd - (wp - wm) / (2 * h)).norm(), 1e-8) << p0.transpose();
  }
}

TEST(TargetPlanner, TurnsRestToRestWithinTheAngularLimits) {
  const Vector3d start(0.3, 0.0, 0.5);
  const Eigen::Matrix3d R0 = ExpSO3(Vector3d(0.1, -2.0, 0.3));
  TargetDefaults d;  // 0.5 rad/s, 2 rad/s^2
  for (double angle : {0.02, 0.4, 1.5}) {  // acceleration-limited ... speed-limited
    TargetPlanner p(start, R0, d, TaskType::kPose);
    Target g;
    g.seq = 1;
    g.position = start;
    g.has_rotation = true;
    const Eigen::Matrix3d Rg = ExpSO3(angle * Vector3d(2, -1, 2) / 3.0) * R0;
    g.rotation = LogSO3(Rg);
    FrameState m;
    m.p = start;
    m.R = R0;
    p.Plan(g, 1.0, m);
    const RotExtremes e = ScanRotation(p, 1.0, p.plan_end() + 0.5);
    EXPECT_LE(e.max_w, d.max_angular_speed * (1 + 1e-9)) << angle;
    EXPECT_LE(e.max_wd, d.max_angular_acceleration * (1 + 1e-6)) << angle;
    EXPECT_LT(e.fd_w, 1e-6) << angle;
    EXPECT_LT(e.fd_wd, 1e-5) << angle;
    TaskReference x;
    OrientationReference end, before;
    p.At(p.plan_end(), x, end);
    EXPECT_LT(OrientationError(Rg, end.R).norm(), 1e-12) << angle;
    EXPECT_EQ(end.w.norm(), 0.0);
    p.At(p.plan_end() - 1e-6, x, before);
    EXPECT_LT(OrientationError(Rg, before.R).norm(), 1e-9) << angle;  // continuous into the rest
    const double T = p.plan_end() - 1.0;
    EXPECT_LE(T, OptimalTime(angle, d.max_angular_speed, d.max_angular_acceleration) + 0.5) << angle;
    EXPECT_EQ(x.r, start);  // the position target is where it is: no move
    // Reached needs the angle too.
    EXPECT_EQ(p.Update(p.plan_end(), start, ExpSO3(Vector3d(0, 0, 2e-3)) * Rg), TargetState::kMoving);
    EXPECT_EQ(p.Update(p.plan_end(), start, ExpSO3(Vector3d(0, 0, 5e-4)) * Rg), TargetState::kReached);
  }
}

TEST(TargetPlanner, OrientationReplanInMidTurnIsContinuous) {
  const Vector3d start(0.3, 0.0, 0.5);
  const Eigen::Matrix3d R0 = ExpSO3(Vector3d(0.4, 0.2, -0.1));
  TargetDefaults d;
  TargetPlanner p(start, R0, d, TaskType::kPose);
  Target g;
  g.seq = 1;
  g.position = start + Vector3d(0.1, 0.0, 0.0);
  g.has_rotation = true;
  g.rotation = LogSO3(ExpSO3(Vector3d(0.0, 0.0, 1.2)) * R0);
  FrameState m;
  m.p = start;
  m.R = R0;
  p.Plan(g, 0.0, m);
  for (double t_switch : {0.15, 0.3, 0.6, 1.2, 2.0}) {  // speeding up, cruising, slowing down
    TargetPlanner q = p;
    TaskReference xb, xa;
    OrientationReference before, after;
    q.At(t_switch, xb, before);
    ASSERT_GT(before.w.norm(), 0.05);
    Target h;
    h.seq = 2;
    h.position = start;
    h.has_rotation = true;
    h.rotation = LogSO3(ExpSO3(Vector3d(0.8, -0.5, 0.0)) * R0);  // another axis
    FrameState here;
    here.p = xb.r;
    here.v = xb.rd;
    here.R = before.R;
    here.w = before.w;
    EXPECT_FALSE(q.Plan(h, t_switch, here));
    q.At(t_switch, xa, after);
    EXPECT_LT(OrientationError(before.R, after.R).norm(), 1e-15) << t_switch;
    EXPECT_LT((after.w - before.w).norm(), 1e-15) << t_switch;
    EXPECT_LT((after.wd - before.wd).norm(), 1e-12) << t_switch;
    const RotExtremes e = ScanRotation(q, t_switch, q.plan_end() + 0.2);
    EXPECT_LT(e.fd_w, 1e-6) << t_switch;
    EXPECT_LT(e.fd_wd, 1e-5) << t_switch;
    // The angular limits hold through the replan (1e-9 relative: rounding).
    EXPECT_LE(e.max_w, d.max_angular_speed * (1 + 1e-9)) << t_switch;
    EXPECT_LE(e.max_wd, d.max_angular_acceleration * (1 + 1e-9)) << t_switch;
    std::printf("turn replan at %.2f s: max |w| = %.3f rad/s, max |wd| = %.3f rad/s^2\n", t_switch,
                e.max_w, e.max_wd);
    TaskReference x;
    OrientationReference end;
    q.At(q.plan_end(), x, end);
    EXPECT_LT(OrientationError(ExpSO3(h.rotation), end.R).norm(), 1e-12) << t_switch;
  }
  // A target without a rotation keeps the orientation goal.
  TargetPlanner k = p;
  TaskReference x;
  OrientationReference now;
  k.At(0.5, x, now);
  Target pos_only;
  pos_only.seq = 3;
  pos_only.position = start;
  FrameState here;
  here.p = x.r;
  here.R = now.R;
  k.Plan(pos_only, 0.5, here);
  OrientationReference end;
  k.At(k.plan_end(), x, end);
  EXPECT_LT(OrientationError(ExpSO3(g.rotation), end.R).norm(), 1e-12);
}

// The controller's checks: a rejected target changes nothing but its counter.
class ControllerTargets : public ::testing::Test {
 protected:
  Scenario s_ = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_targets.toml");
  Controller ctl_{s_};
  const char* frame_ = "panda_hand_tcp";
};

TEST_F(ControllerTargets, HostileTargetsAreRejectedAndCounted) {
  Target g;
  g.seq = 5;
  g.position = Vector3d(0.4, 0.1, 0.4);
  Target nan = g;
  nan.position.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ctl_.SubmitTarget(nan, frame_), TargetReject::kNonFinite);
  Target inf = g;
  inf.max_speed = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ctl_.SubmitTarget(inf, frame_), TargetReject::kNonFinite);
  Target neg = g;
  neg.max_acceleration = -1.0;
  EXPECT_EQ(ctl_.SubmitTarget(neg, frame_), TargetReject::kBadLimit);
  EXPECT_EQ(ctl_.SubmitTarget(g, "panda_link3"), TargetReject::kUnknownFrame);
  EXPECT_EQ(ctl_.SubmitTarget(g, nullptr), TargetReject::kUnknownFrame);
  Target rot = g;
  rot.has_rotation = true;
  rot.rotation.z() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ctl_.SubmitTarget(rot, frame_), TargetReject::kNonFinite);
  EXPECT_EQ(ctl_.counters().targets_accepted, 0);
  // Nothing was acted on: the reference is still the start.
  TaskReference r0, r;
  OrientationReference o;
  ctl_.Reference(0.0, r0, o);
  ctl_.Reference(10.0, r, o);
  EXPECT_EQ(r.r, r0.r);
  EXPECT_EQ(ctl_.SubmitTarget(g, frame_), TargetReject::kNone);
  EXPECT_EQ(ctl_.SubmitTarget(g, frame_), TargetReject::kOutOfOrder);  // a replay
  Target older = g;
  older.seq = 4;
  EXPECT_EQ(ctl_.SubmitTarget(older, frame_), TargetReject::kOutOfOrder);
  const ControllerCounters& c = ctl_.counters();
  EXPECT_EQ(c.targets_received, 9);
  EXPECT_EQ(c.targets_accepted, 1);
  const auto n = [&](TargetReject why) { return c.targets_rejected[static_cast<size_t>(why)]; };
  EXPECT_EQ(n(TargetReject::kNonFinite), 3);
  EXPECT_EQ(n(TargetReject::kRotation), 0);
  EXPECT_EQ(n(TargetReject::kBadLimit), 1);
  EXPECT_EQ(n(TargetReject::kUnknownFrame), 2);
  EXPECT_EQ(n(TargetReject::kOutOfOrder), 2);
}

// A position task does not control the orientation: a rotation for it is rejected, not ignored.
TEST(ControllerTargetsPath, APositionTaskRejectsARotation) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_targets.toml");
  s.task_type = "position";
  Controller ctl(s);
  Target g;
  g.seq = 1;
  g.position = Vector3d(0.4, 0.1, 0.4);
  g.has_rotation = true;
  g.rotation = Vector3d(0.0, 0.0, 0.1);
  EXPECT_EQ(ctl.SubmitTarget(g, "panda_hand_tcp"), TargetReject::kRotation);
  EXPECT_EQ(ctl.counters().targets_rejected[static_cast<size_t>(TargetReject::kRotation)], 1);
  EXPECT_EQ(ctl.counters().targets_accepted, 0);
  g.has_rotation = false;
  EXPECT_EQ(ctl.SubmitTarget(g, "panda_hand_tcp"), TargetReject::kNone);
}

TEST(ControllerTargetsPath, AScenarioWithoutTargetsRejectsThem) {
  const Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_line.toml");
  Controller ctl(s);
  Target g;
  g.seq = 1;
  g.position = Vector3d(0.4, 0.1, 0.4);
  EXPECT_EQ(ctl.SubmitTarget(g, "panda_hand_tcp"), TargetReject::kNotTargets);
}

// Closed loop: targets submitted at given times (one in mid-move, one far out of reach).
struct Timed {
  double t;
  Vector3d p;
  bool has_rotation = false;
  Vector3d rotation = Vector3d::Zero();  // rad, base frame
};

struct TargetRun {
  int pos_viol = 0, vel_viol = 0, acc_viol = 0, fallbacks = 0, clamped = 0;
  double max_rot = 0.0;
  double first_violation_t = -1.0;  // s (diagnostic)
  int64_t steps = 0;
  bool tau_finite = true;
  TargetState state_after_reset = TargetState::kNone;
  ControllerCounters counters;
};

// reset_at >= 0: Controller::Reset() before the Step at that time (what the node does when the
// states come back after a missing plant: a re-handshake).
TargetRun RunTargets(Scenario s, const std::vector<Timed>& plan, double until,
                     double reset_at = -1.0) {
  Controller ctl(s);
  const model::Model& m = ctl.model();
  const int n = m.nq;
  testing::ExactPlant plant(m);
  JointState st;
  st.q = Eigen::Map<const VectorXd>(s.q0.data(), n);
  st.qd = VectorXd::Zero(n);
  const double dt = 1.0 / s.rate_hz;
  const int steps = static_cast<int>(std::llround(until / dt));
  TargetRun r;
  size_t next = 0;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    while (next < plan.size() && plan[next].t <= t + 1e-12) {
      Target g;
      g.seq = static_cast<int64_t>(next) + 1;
      g.position = plan[next].p;
      g.has_rotation = plan[next].has_rotation;
      g.rotation = plan[next].rotation;
      EXPECT_EQ(ctl.SubmitTarget(g, s.frame.c_str()), TargetReject::kNone);
      ++next;
    }
    st.t = t;
    st.seq = k;
    if (reset_at >= 0.0 && std::fabs(t - reset_at) < 0.5 * dt) ctl.Reset();
    const Command& c = ctl.Step(st, t);
    r.steps = k + 1;
    r.tau_finite &= c.tau.allFinite();
    if (reset_at >= 0.0 && t >= reset_at && t < reset_at + 0.5 * dt) r.state_after_reset = c.status.target_state;
    r.fallbacks += c.status.fallback;
    r.clamped += c.status.clamped_joints > 0;
    r.max_rot = std::max(r.max_rot, c.status.orientation_error);
    const VectorXd& qdd = plant.Accel(st.q, st.qd, c.tau);
    bool pv = false, vv = false, av = false;
    for (int i = 0; i < n; ++i) {
      pv |= st.q[i] < m.q_min[i] - 1e-9 || st.q[i] > m.q_max[i] + 1e-9;
      vv |= std::fabs(st.qd[i]) > m.qd_max[i] + 1e-9;
      av |= std::fabs(qdd[i]) > m.qdd_max[i] + 1e-6;
    }
    r.pos_viol += pv;
    r.vel_viol += vv;
    r.acc_viol += av;
    if ((pv || vv || av) && r.first_violation_t < 0.0) r.first_violation_t = t;
    if (k < steps) plant.Step(st.q, st.qd, c.tau, dt);
  }
  r.counters = ctl.counters();
  return r;
}

TEST(TargetsClosedLoop, ReachedInTimeWithinTheLimitsAndAMidMoveReplan) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_targets.toml");
  const Vector3d p0(0.30689, 0.0, 0.48688);  // the TCP at q0 (to 1e-5 m)
  // Target 2 arrives 0.8 s into the move to target 1 (mid-move): target 1 is never reached.
  const std::vector<Timed> plan = {{0.2, p0 + Vector3d(0.10, 0.05, 0.0)},
                                   {1.0, p0 + Vector3d(0.05, -0.10, -0.05)},
                                   {4.5, p0 + Vector3d(0.0, 0.0, 0.08)},
                                   {7.0, p0}};
  for (const char* scheme : {"man", "mvn"}) {
    s.scheme = scheme;
    const TargetRun r = RunTargets(s, plan, 9.0);
    EXPECT_EQ(r.pos_viol + r.vel_viol + r.acc_viol, 0) << scheme;
    EXPECT_EQ(r.fallbacks, 0) << scheme;
    EXPECT_EQ(r.clamped, 0) << scheme;
    EXPECT_LT(r.max_rot, 1e-4) << scheme;
    const ControllerCounters& c = r.counters;
    EXPECT_EQ(c.targets_accepted, 4);
    ASSERT_EQ(c.targets_reached, 3) << scheme;  // 2, 3, 4 (1 was replaced in mid-move)
    EXPECT_EQ(c.targets_given_up, 0);
    EXPECT_EQ(c.reach_seq[0], 2);
    EXPECT_EQ(c.reach_seq[1], 3);
    EXPECT_EQ(c.reach_seq[2], 4);
    // Each reached within the optimal time of its move + 0.5 s (3 and 4 start at rest).
    const double V = s.targets.max_speed, A = s.targets.max_acceleration;
    const double d3 = (Vector3d(0.0, 0.0, 0.08) - Vector3d(0.05, -0.10, -0.05)).norm();
    EXPECT_LE(c.reach_s[1], OptimalTime(d3, V, A) + 0.5) << scheme;
    EXPECT_LE(c.reach_s[2], OptimalTime(0.08, V, A) + 0.5) << scheme;
    std::printf("%s: reach times %.3f %.3f %.3f s\n", scheme, c.reach_s[0], c.reach_s[1], c.reach_s[2]);
  }
}

TEST(TargetsClosedLoop, OutOfReachIsGivenUpWithEveryHardLimitKept) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_targets.toml");
  s.targets.give_up_after = 0.5;
  const Vector3d p0(0.30689, 0.0, 0.48688);
  s.scheme = "man";
  // 0.25 m beyond the Panda's reach, and 0.75 m (docs/results/paths_targets.md once reported 55
  // acceleration violations for this one after the next target replaced it).
  for (double x : {1.0, 1.5}) {
    const std::vector<Timed> plan = {{0.1, Vector3d(x, 0.0, 0.5)},
                                     {10.0, p0 + Vector3d(0.0, 0.05, 0.0)}};
    const TargetRun r = RunTargets(s, plan, 15.0);
    EXPECT_EQ(r.pos_viol + r.vel_viol + r.acc_viol, 0)
        << x << ": " << r.pos_viol << " position, " << r.vel_viol << " velocity, " << r.acc_viol
        << " acceleration; the first at t = " << r.first_violation_t << " s";
    EXPECT_EQ(r.clamped, 0) << x;
    EXPECT_EQ(r.counters.targets_given_up, 1) << x;
    EXPECT_EQ(r.counters.targets_reached, 1) << x;  // the next, reachable one, after the give-up
    EXPECT_EQ(r.counters.reach_seq[0], 2) << x;
  }
}

// A re-handshake (Controller::Reset, as the node does when states resume after a missing plant)
// in the middle of the move to target 2: the counters are the run's and keep targets 1's reach;
// target 2, in flight, is given up and counted so (the reference stops from the measured state);
// target 3 is then reached; every hard limit kept.
TEST(TargetsClosedLoop, AResetKeepsTheCountersAndGivesUpTheTargetInFlight) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_targets.toml");
  s.scheme = "man";
  const Vector3d p0(0.30689, 0.0, 0.48688);
  const std::vector<Timed> plan = {{0.1, p0 + Vector3d(0.05, 0.0, 0.0)},
                                   {2.0, p0 + Vector3d(0.05, 0.15, 0.0)},  // reset 0.5 s into it
                                   {4.0, p0 + Vector3d(0.0, 0.05, 0.05)}};
  const TargetRun r = RunTargets(s, plan, 6.5, 2.5);
  EXPECT_EQ(r.pos_viol + r.vel_viol + r.acc_viol, 0);
  EXPECT_EQ(r.fallbacks, 0);
  EXPECT_TRUE(r.tau_finite);
  EXPECT_EQ(r.state_after_reset, TargetState::kGivenUp);
  const ControllerCounters& c = r.counters;
  EXPECT_EQ(c.steps, r.steps);  // not restarted at the reset
  EXPECT_EQ(c.targets_received, 3);
  EXPECT_EQ(c.targets_accepted, 3);
  ASSERT_EQ(c.targets_reached, 2);
  EXPECT_EQ(c.reach_seq[0], 1);  // before the reset
  EXPECT_EQ(c.reach_seq[1], 3);
  EXPECT_EQ(c.targets_given_up, 1);
  const double V = s.targets.max_speed, A = s.targets.max_acceleration;
  EXPECT_LE(c.reach_s[0], OptimalTime(0.05, V, A) + 0.5);
}

// Pose targets with rotations (pose task, exact plant): each reached (position <= tolerance and
// angle <= angle_tolerance) within the later of its two optimal times + 0.5 s, one arriving in
// mid-turn, every hard limit kept.
TEST(TargetsClosedLoop, RotationTargetsAreReachedInTime) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_targets.toml");
  Controller probe(s);
  TaskReference r0;
  OrientationReference o0;
  probe.Reference(0.0, r0, o0);
  const Vector3d p0 = r0.r;
  const Eigen::Matrix3d R0 = o0.R;
  const Vector3d turn1(0.0, 0.0, 0.6), turn2(0.3, -0.2, 0.0);
  const Eigen::Matrix3d R1 = ExpSO3(turn1) * R0, R2 = ExpSO3(turn2) * R0;
  // 2 arrives 0.6 s into the turn to 1 (mid-turn); 3 turns back with no position change.
  const std::vector<Timed> plan = {{0.2, p0 + Vector3d(0.05, 0.05, 0.0), true, LogSO3(R1)},
                                   {0.8, p0 + Vector3d(0.0, -0.05, 0.03), true, LogSO3(R2)},
                                   {5.0, p0 + Vector3d(0.0, -0.05, 0.03), true, LogSO3(R0)}};
  const double W = s.targets.max_angular_speed, Aw = s.targets.max_angular_acceleration;
  for (const char* scheme : {"man", "mvn"}) {
    s.scheme = scheme;
    const TargetRun r = RunTargets(s, plan, 8.0);
    EXPECT_EQ(r.pos_viol + r.vel_viol + r.acc_viol, 0) << scheme;
    EXPECT_EQ(r.fallbacks, 0) << scheme;
    EXPECT_EQ(r.clamped, 0) << scheme;
    EXPECT_LT(r.max_rot, 1e-3) << scheme;  // to the moving reference
    const ControllerCounters& c = r.counters;
    ASSERT_EQ(c.targets_reached, 2) << scheme;  // 2 and 3 (1 was replaced in mid-turn)
    EXPECT_EQ(c.reach_seq[0], 2);
    EXPECT_EQ(c.reach_seq[1], 3);
    const double a3 = OrientationError(R0, R2).norm();
    EXPECT_LE(c.reach_s[1], OptimalTime(a3, W, Aw) + 0.5) << scheme;
    std::printf("%s: reach times %.3f %.3f s (turn 3: %.3f rad, optimal %.3f s)\n", scheme,
                c.reach_s[0], c.reach_s[1], a3, OptimalTime(a3, W, Aw));
  }
}

// Target lists (sim/targets_file.h): 4, 6 or 9 numbers a line, the rotation in the last three.
TEST(TargetsFile, PositionLimitsAndRotationColumns) {
  const auto list = tools::ParseTargets(
      "t_s,x,y,z\n# a comment\n0.5, 0.1, 0.2, 0.3\n1.0, 0.1, 0.2, 0.3, 0.2, 0.4\n"
      "2.0, 0.1, 0.2, 0.3, 0, 0, 3.1, 0.4, -0.1\n",
      "t.csv");
  ASSERT_EQ(list.size(), 3u);
  EXPECT_FALSE(list[0].target.has_rotation);
  EXPECT_EQ(list[1].target.max_speed, 0.2);
  EXPECT_FALSE(list[1].target.has_rotation);
  EXPECT_TRUE(list[2].target.has_rotation);
  EXPECT_EQ(list[2].target.rotation, Vector3d(3.1, 0.4, -0.1));
  EXPECT_EQ(list[2].target.max_speed, 0.0);
  EXPECT_EQ(list[2].target.seq, 3);
  try {
    tools::ParseTargets("0.5, 0.1, 0.2, 0.3, 0, 0, 3.1\n", "t.csv");
    ADD_FAILURE() << "7 numbers accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "t.csv:1: expected 4, 6 or 9 numbers, got 7");
  }
}

}  // namespace
}  // namespace lvi::control
