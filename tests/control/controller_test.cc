// The controller core in closed loop with an exact integration of the model, plus the safety
// behaviour (first command, fallback, clamp, bad input) and determinism.
#include "controller/control/controller.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/control/closed_loop.h"

namespace lvi::control {
namespace {

using testing::LoopResult;
using testing::RunClosedLoop;

Scenario Load(const std::string& name) {
  return LoadScenarioFile(std::string(LVI_SOURCE_DIR "/scenarios/") + name + ".toml");
}

Scenario WithScheme(Scenario s, const std::string& scheme) {
  s.scheme = scheme;
  return s;
}

JointState AtRest(const Controller& c) {
  JointState st;
  st.q = Eigen::Map<const Eigen::VectorXd>(c.scenario().q0.data(), c.num_joints());
  st.qd = Eigen::VectorXd::Zero(c.num_joints());
  return st;
}

void ExpectCompleted(const LoopResult& r, const std::string& what) {
  EXPECT_LE(r.max_ee_error, 1e-4) << what;
  EXPECT_EQ(r.position_violations, 0) << what;
  EXPECT_EQ(r.velocity_violations, 0) << what;
  EXPECT_EQ(r.accel_violations, 0) << what;
  EXPECT_EQ(r.torque_clamped_ticks, 0) << what;
  EXPECT_EQ(r.fallbacks, 0) << what << " first: " << r.first_failure;
  EXPECT_EQ(r.nonfinite, 0) << what;
  ::testing::Test::RecordProperty(what + "_max_ee_error", std::to_string(r.max_ee_error));
  std::printf("[ closed-loop ] %-12s max|e| %.3e m  final %.3e m  max|qd| %.3f  max|qdd| %.3f  "
              "not_solved %d  max_iter %d\n",
              what.c_str(), r.max_ee_error, r.final_ee_error, r.max_abs_qd, r.max_abs_qdd,
              r.not_solved, r.max_iterations);
}

class PaperScheme : public ::testing::TestWithParam<const char*> {};

// Every QP scheme on the paper's scenario: |e| <= 1e-4 m over the whole task, no limit violated.
TEST_P(PaperScheme, CompletesTheTaskWithinTolerance) {
  Controller dut(WithScheme(Load("paper"), GetParam()));
  const LoopResult r = RunClosedLoop(dut);
  ExpectCompleted(r, std::string("paper/") + GetParam());
  EXPECT_LT(r.final_ee_error, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(QpSchemes, PaperScheme,
                         ::testing::Values("mtn", "iwt", "man", "mke", "mvn"));

// The limits finding (measured, docs/CONTROLLER.md), on scenarios/paper_exact.toml (the paper's
// eq. 14, eta_p = 0.9, mu_p = mu_v = 20): MTN tracks the line but its null-space motion drives the
// torque-free wrist joint 5 into its critical zone at ~3 rad/s; the bound of eq. (9) is an
// undamped spring there (overshoot ~ v / sqrt(mu_p)), so joint 5 passes its -100 deg limit.
// scenarios/paper.toml (cascaded conversion, mu_p = 5) completes it: PaperScheme above.
TEST(PaperExactMtn, TracksButViolatesTheWristLimit) {
  Controller dut(WithScheme(Load("paper_exact"), "mtn"));
  EXPECT_EQ(dut.scenario().joint_limit_conversion, qp::JointLimitConversion::kPaper);
  const LoopResult r = RunClosedLoop(dut);
  std::printf("[ paper_exact/mtn ] max|e| %.3e m, position violations %d ticks, fallbacks %d "
              "(first: %s)\n", r.max_ee_error, r.position_violations, r.fallbacks,
              r.first_failure.c_str());
  EXPECT_LE(r.max_ee_error, 1e-4);
  EXPECT_EQ(r.nonfinite, 0);
  EXPECT_GT(r.position_violations, 0);
  // This plant has no hard stop: past the limit the box of eq. (14) inverts and the scheme's QP
  // is infeasible; before the soft task those ticks held (3 fallbacks), now they are relaxed.
  EXPECT_EQ(r.fallbacks, 0) << r.first_failure;
}

class PaperExactScheme : public ::testing::TestWithParam<const char*> {};

// The other QP schemes do not need the cascaded form on this path.
TEST_P(PaperExactScheme, CompletesTheTaskWithinTolerance) {
  Controller dut(WithScheme(Load("paper_exact"), GetParam()));
  ExpectCompleted(RunClosedLoop(dut), std::string("paper_exact/") + GetParam());
}

INSTANTIATE_TEST_SUITE_P(QpSchemes, PaperExactScheme, ::testing::Values("iwt", "man", "mke", "mvn"));

class ToolScheme : public ::testing::TestWithParam<const char*> {};

TEST_P(ToolScheme, CompletesTheTaskWithinTolerance) {
  Controller dut(WithScheme(Load("tool"), GetParam()));
  ExpectCompleted(RunClosedLoop(dut), std::string("tool/") + GetParam());
}

// All five with tool.toml's cascaded conversion and self-motion damping (without them the
// acceleration-level schemes fail here: scenarios/tool_exact.toml, tests/paper).
INSTANTIATE_TEST_SUITE_P(QpSchemes, ToolScheme, ::testing::Values("mtn", "iwt", "man", "mke", "mvn"));

class LimitsScheme : public ::testing::TestWithParam<const char*> {};

// scenarios/limits.toml (tool0, joint 3 at 0.2 rad/s) against the exact model. The QP bounds
// the reference (x); the joint-space tracking feedback on top of it lets the measured velocity
// pass the bound by a tracking error, so the velocity check here is a stated bound, not zero.
TEST_P(LimitsScheme, CompletesTheTaskWithinTolerance) {
  Controller dut(WithScheme(Load("limits"), GetParam()));
  const LoopResult r = RunClosedLoop(dut);
  std::printf("[ closed-loop ] limits/%s max velocity excess %.3e rad/s on %d ticks\n", GetParam(),
              r.max_velocity_excess, r.velocity_violations);
  // Measured: MAN 1.2e-7, MKE 6.7e-7, MVN 7.4e-5 rad/s.
  EXPECT_LE(r.max_velocity_excess, 2e-4) << GetParam();  // 0.1 % of joint 3's 0.2 rad/s
  EXPECT_LE(r.max_ee_error, 1e-4) << GetParam();
  EXPECT_EQ(r.position_violations, 0) << GetParam();
  EXPECT_EQ(r.accel_violations, 0) << GetParam();
  EXPECT_EQ(r.fallbacks, 0) << GetParam() << " first: " << r.first_failure;
  EXPECT_EQ(r.nonfinite, 0) << GetParam();
}

// Measured: MTN and IWT turn infeasible mid-task on this scenario (tests/paper covers them).
INSTANTIATE_TEST_SUITE_P(QpSchemes, LimitsScheme, ::testing::Values("man", "mke", "mvn"));

// The conventional schemes run (no NaN, finite torques) for the first seconds of the task;
// they ignore limits, so only their sanity is checked, not the tolerance.
TEST(Conventional, RunWithoutNaN) {
  for (const char* s : {"conventional_mtn", "pinv_man", "pinv_mvn"}) {
    Controller dut(WithScheme(Load("paper"), s));
    const LoopResult r = RunClosedLoop(dut, 2.0);
    EXPECT_EQ(r.nonfinite, 0) << s;
    EXPECT_LE(r.max_ee_error, 1e-4) << s;
    EXPECT_FALSE(dut.Step(AtRest(dut), 2.001).status.solver_used) << s;
  }
}

TEST(FirstCommand, InitialisesFromTheMeasuredState) {
  Scenario s = Load("paper");
  s.gains.joint_kp = 1e4;  // large joint gains make any reference jump visible
  s.gains.joint_kd = 1e3;
  for (const char* scheme : {"mtn", "mvn"}) {
    Controller dut(WithScheme(s, scheme));
    JointState st = AtRest(dut);
    st.q[1] += 0.01;  // not exactly q0, and moving
    st.qd << 0.01, -0.02, 0.03, 0.0, 0.01, 0.0;
    const Command& c = dut.Step(st, 0.0);
    ASSERT_FALSE(c.status.fallback) << scheme;
    if (dut.velocity_level()) {
      // qdd = xdot + Kd (x - qd) + Kp (q_ref - q) with q_ref = q: the first command equals
      // that of a controller without the position gain, bit for bit.
      Scenario s0 = WithScheme(s, scheme);
      s0.gains.joint_kp = 0.0;
      Controller ref(s0);
      const Command& c0 = ref.Step(st, 0.0);
      EXPECT_EQ((c.tau - c0.tau).cwiseAbs().maxCoeff(), 0.0) << scheme;
    } else {
      // qdd_cmd = x exactly: the tracking terms are zero on the first tick.
      EXPECT_EQ((c.status.qdd - c.status.x).cwiseAbs().maxCoeff(), 0.0) << scheme;
    }
    // After Reset the same holds again from a different state.
    dut.Reset();
    st.q[2] -= 0.02;
    const Command& c2 = dut.Step(st, 0.0);
    if (!dut.velocity_level()) {
      EXPECT_EQ((c2.status.qdd - c2.status.x).cwiseAbs().maxCoeff(), 0.0) << scheme;
    }
  }
}

TEST(FirstCommand, AtRestIsGravityCompensation) {
  // MAN (W = I, b = 0) at rest with rdd_d(0) = 0 has x = 0: the first torque is exactly the
  // gravity hold. (MTN is different on purpose: it accelerates the wrist to reduce torque.)
  Controller dut(WithScheme(Load("paper"), "man"));
  const JointState st = AtRest(dut);
  const Command& c = dut.Step(st, 0.0);
  model::Data d(dut.model());
  model::ComputeAll(dut.model(), d, dut.frame_id(), st.q, st.qd);
  EXPECT_LT((c.tau - d.g).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(c.status.ee_error, 1e-12);
}

TEST(Fallback, OnInjectedSolverFailureHoldsWithGravityCompensation) {
  Controller dut(WithScheme(Load("paper"), "man"));
  JointState st = AtRest(dut);
  st.qd << 0.01, -0.01, 0.02, 0.0, 0.0, 0.03;
  dut.InjectSolverFailureForTest(1);
  const Command& c = dut.Step(st, 0.0);
  EXPECT_TRUE(c.status.fallback);
  EXPECT_EQ(c.status.fallback_reason, FallbackReason::kSolverFailed);
  model::Data d(dut.model());
  model::ComputeAll(dut.model(), d, dut.frame_id(), st.q, st.qd);
  const Eigen::VectorXd expect = d.H * (-dut.scenario().gains.hold_kd * st.qd) + d.c + d.g;
  EXPECT_LT((c.tau - expect).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(dut.counters().fallbacks, 1);
  // The next tick resumes normally, initialised from the measured state.
  const Command& c2 = dut.Step(st, 0.001);
  EXPECT_FALSE(c2.status.fallback);
  EXPECT_EQ((c2.status.qdd - c2.status.x).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Fallback, OnARealSolverFailure) {
  // One iteration and no inaccurate acceptance: neither the scheme's QP nor the relaxation's
  // stage 1 can finish (a failure of the solve, not of the task), and the controller holds.
  Scenario s = WithScheme(Load("paper"), "mtn");
  s.solver.max_iterations = 1;
  s.solver.tolerance = 1e-300;
  s.solver.inaccurate_tolerance = 1e-300;
  Controller dut(s);
  JointState st = AtRest(dut);
  st.qd << 0.2, -0.1, 0.3, 0.5, -0.4, 0.2;
  const Command& c = dut.Step(st, 0.5);
  EXPECT_NE(c.status.solver_status, qp::Status::kSolved) << c.status.solver_status_name;
  EXPECT_NE(c.status.solver_status, qp::Status::kInaccurate) << c.status.solver_status_name;
  EXPECT_TRUE(c.status.fallback) << c.status.solver_status_name;
  EXPECT_EQ(c.status.fallback_reason, FallbackReason::kSolverFailed);
  EXPECT_FALSE(c.status.task_relaxed);
  EXPECT_TRUE(c.tau.allFinite());
  EXPECT_LE((c.tau.cwiseAbs() - dut.model().tau_max).maxCoeff(), 0.0);
}

TEST(SoftTask, AJointPastItsLimitIsRelaxedNotHeld) {
  // A joint beyond its position limit can invert the box (eq. 14's position term against the
  // acceleration limit): no x meets it, the scheme's QP is infeasible. The soft task fixes that
  // joint at the box's midpoint and meets the task as closely as it can; no hold.
  Controller dut(Load("paper"));
  JointState st = AtRest(dut);
  st.q[2] = dut.model().q_min[2] - 0.05;
  const Command& c = dut.Step(st, 0.5);
  EXPECT_EQ(c.status.solver_status, qp::Status::kInfeasible);
  EXPECT_TRUE(c.status.task_relaxed);
  EXPECT_STREQ(c.status.solver_status_name, "task_relaxed");
  EXPECT_FALSE(c.status.fallback);
  EXPECT_TRUE(c.tau.allFinite());
  EXPECT_TRUE(c.status.x.allFinite());
  EXPECT_LE((c.tau.cwiseAbs() - dut.model().tau_max).maxCoeff(), 0.0);
  EXPECT_EQ(dut.counters().relaxed_ticks, 1);
}

// Entering the hold keeps the acceleration limits: a fast arm brakes on a ramp at no more than
// kHoldAccelFraction of each joint's limit (the model's qdd under the hold torque, exactly).
TEST(Fallback, HoldBrakesWithinTheAccelerationLimits) {
  Controller dut(WithScheme(Load("paper"), "man"));
  const model::Model& m = dut.model();
  JointState st = AtRest(dut);
  st.qd = 0.9 * m.qd_max;  // hold_kd * qd = 18 rad/s^2 > qdd_max on every joint
  testing::ExactPlant plant(m);
  dut.InjectSolverFailureForTest(1000);
  double max_ratio = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const Command& c = dut.Step(st, 0.001 * k);
    ASSERT_TRUE(c.status.fallback);
    const Eigen::VectorXd& qdd = plant.Accel(st.q, st.qd, c.tau);
    for (int i = 0; i < m.nq; ++i) max_ratio = std::max(max_ratio, std::fabs(qdd[i]) / m.qdd_max[i]);
    plant.Step(st.q, st.qd, c.tau, 0.001);
  }
  std::printf("[ hold ] max |qdd| / qdd_max = %.6f, |qd| after 1 s = %.3e rad/s\n", max_ratio,
              st.qd.cwiseAbs().maxCoeff());
  EXPECT_LE(max_ratio, kHoldAccelFraction + 1e-9);
  EXPECT_GT(max_ratio, 0.5 * kHoldAccelFraction);  // it does brake hard, not gently
  // At rest: 2.7 rad/s falls to 0.9 rad/s on the 9 rad/s^2 ramp in 0.2 s, then decays as
  // exp(-hold_kd t): 0.9 exp(-8) = 3e-4 rad/s after 1 s.
  EXPECT_LT(st.qd.cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Fallback, NonFiniteOrMissizedStateNeverGivesNaN) {
  Controller dut(Load("paper"));
  JointState st = AtRest(dut);
  // Before any valid state: zero torque.
  JointState bad = st;
  bad.q[0] = NAN;
  const Command& c0 = dut.Step(bad, 0.0);
  EXPECT_TRUE(c0.status.fallback);
  EXPECT_EQ(c0.status.fallback_reason, FallbackReason::kBadState);
  EXPECT_EQ(c0.tau.norm(), 0.0);
  // After a valid state: gravity at the last valid configuration.
  dut.Step(st, 0.001);
  for (int variant = 0; variant < 4; ++variant) {
    JointState b = st;
    double t = 0.002;
    if (variant == 0) b.qd[3] = INFINITY;
    if (variant == 1) b.q.resize(5);
    if (variant == 2) b.qd.resize(7);
    if (variant == 3) t = NAN;
    const Command& c = dut.Step(b, t);
    EXPECT_TRUE(c.status.fallback) << variant;
    EXPECT_TRUE(c.tau.allFinite()) << variant;
    model::Data d(dut.model());
    model::ComputeGravity(dut.model(), d, st.q);
    EXPECT_LT((c.tau - d.g).cwiseAbs().maxCoeff(), 1e-12) << variant;
  }
  EXPECT_EQ(dut.counters().bad_states, 5);
}

TEST(Safety, TorquesClampedAtTheEffortLimit) {
  Scenario s = Load("paper");
  s.limits.tau_scale.values = {0.05};  // far below gravity: every tick saturates
  Controller dut(s);
  const JointState st = AtRest(dut);
  const Command& c = dut.Step(st, 0.0);
  EXPECT_GT(c.status.clamped_joints, 0);
  for (int i = 0; i < dut.num_joints(); ++i) {
    EXPECT_LE(std::fabs(c.tau[i]), dut.model().tau_max[i]) << i;
  }
  EXPECT_EQ(std::fabs(c.tau[1]), dut.model().tau_max[1]);  // joint 2 carries the arm
  EXPECT_EQ(dut.counters().clamped_ticks, 1);
}

TEST(Safety, AdversarialStatesGiveBoundedFiniteTorques) {
  Controller dut(Load("paper"));
  const JointState base = AtRest(dut);
  std::uint64_t seed = 12345;
  auto uniform = [&seed]() {
    seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(seed >> 11) / 9007199254740992.0;
  };
  for (int k = 0; k < 300; ++k) {
    JointState st = base;
    for (int i = 0; i < 6; ++i) {
      st.q[i] = (uniform() - 0.5) * 12.0;
      st.qd[i] = (uniform() - 0.5) * (k % 3 == 0 ? 1e3 : 4.0);
    }
    const Command& c = dut.Step(st, 0.001 * k);
    ASSERT_TRUE(c.tau.allFinite()) << k;
    for (int i = 0; i < 6; ++i) ASSERT_LE(std::fabs(c.tau[i]), dut.model().tau_max[i]) << k;
  }
}

TEST(Determinism, SameStatesGiveBitIdenticalCommands) {
  for (const char* scheme : {"mtn", "mke"}) {
    const Scenario s = WithScheme(Load("paper"), scheme);
    Controller a(s);
    Controller b(s);
    testing::ExactPlant plant(a.model());
    JointState st = AtRest(a);
    for (int k = 0; k < 1500; ++k) {
      const double t = 0.001 * k;
      st.seq = k;
      const Command& ca = a.Step(st, t);
      const Command& cb = b.Step(st, t);
      ASSERT_EQ(std::memcmp(ca.tau.data(), cb.tau.data(), sizeof(double) * 6), 0) << k;
      ASSERT_EQ(std::memcmp(ca.status.x.data(), cb.status.x.data(), sizeof(double) * 6), 0) << k;
      ASSERT_EQ(ca.state_seq, k);
      plant.Step(st.q, st.qd, ca.tau, 0.001);
    }
  }
}

// Documents why scenarios/paper.toml does not start from docs/PUMA560.md's q0 = (0, pi/4, -5 pi/6, 0,
// 0, 0): from there, with the paper's bounds (eq. 14, eta_p = 0.9, mu_p = mu_v = 20), the
// acceleration-level QP becomes infeasible when joint 3 enters the critical zone of eq. (9), and
// the controller (since the soft task) commands the relaxed solution instead of holding,
// without a NaN, a fallback or a position violation.
TEST(PaperEta09, AccelerationLevelIsInfeasibleFromPuma560MdQ0) {
  Scenario s = WithScheme(Load("paper"), "man");
  s.q0 = {0.0, M_PI / 4.0, -5.0 * M_PI / 6.0, 0.0, 0.0, 0.0};
  s.eta_p = 0.9;
  s.mu_p = 20.0;
  s.mu_v = 20.0;
  s.joint_limit_conversion = qp::JointLimitConversion::kPaper;
  Controller dut(s);
  const LoopResult r = RunClosedLoop(dut, 5.0);
  std::printf("[ closed-loop ] docs/PUMA560.md q0, eq. (14): first relaxed tick t = %.3f s, %d relaxed, "
              "max|e| %.3e m\n", r.first_relaxed_t, r.relaxed, r.max_ee_error);
  EXPECT_GT(r.relaxed, 0);
  EXPECT_GE(r.first_relaxed_t, 4.2);  // the infeasibility itself (before the soft task: 4.29 s)
  EXPECT_LT(r.first_relaxed_t, 4.4);
  EXPECT_EQ(r.fallbacks, 0) << r.first_failure;
  EXPECT_EQ(r.nonfinite, 0);
  EXPECT_EQ(r.position_violations, 0);
}

TEST(Controller, RejectsBadScenarios) {
  Scenario s = Load("paper");
  s.q0.push_back(0.0);
  EXPECT_THROW(Controller{s}, ScenarioError);
  s = Load("paper");
  s.frame = "elbow_of_nowhere";
  EXPECT_THROW(Controller{s}, std::exception);
  s = Load("paper");
  s.scheme = "bogus";
  EXPECT_THROW(Controller{s}, ScenarioError);
  s = Load("paper");
  s.q0[2] = -4.5;  // beyond joint 3's lower limit
  EXPECT_THROW(Controller{s}, ScenarioError);
}

TEST(Controller, FinishedAfterTaskAndHold) {
  Controller dut(Load("paper"));
  EXPECT_FALSE(dut.Finished(10.0));
  EXPECT_FALSE(dut.Finished(10.49));
  EXPECT_TRUE(dut.Finished(10.5));
  EXPECT_NEAR((dut.task().start() - Eigen::Vector3d(0.805750, -0.15005, 0.86743)).norm(), 0.0, 1e-6);  // FK at paper.toml's q0
}

}  // namespace
}  // namespace lvi::control
