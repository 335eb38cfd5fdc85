// Streamed targets (controller/control/target.h): the planner against analytic properties and
// finite differences, the controller's checks of a submitted target, and targets in closed loop
// with the exact model plant (tests/control/closed_loop.h).
#include "controller/control/target.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "controller/control/controller.h"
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
  const double h = 1e-5;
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
  for (double t_switch : {0.2, 0.8, 1.5}) {  // speeding up, cruising, ...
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
    // Triangle bound of the header: |v| <= |v_c| + V.
    EXPECT_LE(e.max_v, before.rd.norm() + d.max_speed + 1e-9) << t_switch;
    std::printf("replan at %.1f s: |v_c| = %.3f, max |v| = %.3f m/s, max |a| = %.3f m/s^2\n",
                t_switch, before.rd.norm(), e.max_v, e.max_a);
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
  EXPECT_EQ(ctl_.SubmitTarget(rot, frame_), TargetReject::kRotation);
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
  EXPECT_EQ(n(TargetReject::kNonFinite), 2);
  EXPECT_EQ(n(TargetReject::kBadLimit), 1);
  EXPECT_EQ(n(TargetReject::kUnknownFrame), 2);
  EXPECT_EQ(n(TargetReject::kRotation), 1);
  EXPECT_EQ(n(TargetReject::kOutOfOrder), 2);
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
};

struct TargetRun {
  int pos_viol = 0, vel_viol = 0, acc_viol = 0, fallbacks = 0, clamped = 0;
  double max_rot = 0.0;
  double first_violation_t = -1.0;  // s (diagnostic)
  ControllerCounters counters;
};

TargetRun RunTargets(Scenario s, const std::vector<Timed>& plan, double until) {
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
      EXPECT_EQ(ctl.SubmitTarget(g, s.frame.c_str()), TargetReject::kNone);
      ++next;
    }
    st.t = t;
    st.seq = k;
    const Command& c = ctl.Step(st, t);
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
  const std::vector<Timed> plan = {{0.1, Vector3d(1.0, 0.0, 0.5)},  // 0.25 m beyond the Panda's reach
                                   {10.0, p0 + Vector3d(0.0, 0.05, 0.0)}};
  s.scheme = "man";
  const TargetRun r = RunTargets(s, plan, 15.0);
  EXPECT_EQ(r.pos_viol + r.vel_viol + r.acc_viol, 0)
      << r.pos_viol << " position, " << r.vel_viol << " velocity, " << r.acc_viol
      << " acceleration; the first at t = " << r.first_violation_t << " s";
  EXPECT_EQ(r.clamped, 0);
  EXPECT_EQ(r.counters.targets_given_up, 1);
  EXPECT_EQ(r.counters.targets_reached, 1);  // the next, reachable one, after the give-up
  EXPECT_EQ(r.counters.reach_seq[0], 2);
}

}  // namespace
}  // namespace lvi::control
