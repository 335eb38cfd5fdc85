// Resuming a scenario from a measured configuration (controller/control/resume.h): the resumed
// line starts at fk(q), ends at the original end point, its duration scales with the remaining
// length (at least 1 s), bad q throws a named error, and a controller restarted mid-task from
// the measured q finishes at the original end point (closed loop with the exact model).
#include "controller/control/resume.h"

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "tests/control/closed_loop.h"

namespace lvi::control {
namespace {

Scenario Paper() { return LoadScenarioFile(std::string(LVI_SOURCE_DIR) + "/scenarios/paper.toml"); }

Eigen::VectorXd Q0(const Scenario& s) {
  return Eigen::Map<const Eigen::VectorXd>(s.q0.data(), static_cast<Eigen::Index>(s.q0.size()));
}

Eigen::Vector3d Fk(const model::Model& m, const std::string& frame, const Eigen::VectorXd& q) {
  model::Data d(m);
  model::ComputeKinematics(m, d, m.FrameId(frame), q);
  return d.p;
}

// A configuration part-way along the task: q0 moved on joints 1-3 (inside the limits).
Eigen::VectorXd Moved(const Scenario& s) {
  Eigen::VectorXd q = Q0(s);
  q[0] += 0.4;
  q[1] += 0.1;
  q[2] -= 0.2;
  return q;
}

std::string ErrorOf(const Scenario& s, const Eigen::VectorXd& q) {
  try {
    (void)ResumeScenario(s, q);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ControlResume, EndIsTheOriginalEndAndStartIsFkOfTheMeasuredQ) {
  const Scenario sc = Paper();
  const model::Model m = LoadScenarioModel(sc);
  const Controller original(sc);
  const Eigen::VectorXd q = Moved(sc);
  const ResumePlan plan = PlanResume(m, sc, q);

  // End: the original controller's end point (start fk(q0) + delta).
  EXPECT_LE((plan.end - original.task().end()).norm(), 1e-12);
  // Start: fk(q) (the frame's position at the measured q), not the original start.
  const Eigen::Vector3d p = Fk(m, sc.frame, q);
  EXPECT_EQ(plan.start, p);
  EXPECT_GT((p - original.task().start()).norm(), 0.05);
  EXPECT_NEAR(plan.remaining_m, (original.task().end() - p).norm(), 1e-12);
  EXPECT_NEAR(plan.original_length_m, 0.8 * std::sqrt(2.0), 1e-12);

  // The scenario as a Controller reads it: the same line.
  const Scenario& r = plan.scenario;
  EXPECT_TRUE(r.line_start_fk);
  ASSERT_EQ(r.q0.size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(r.q0[static_cast<size_t>(i)], q[i]) << i;
  const Controller resumed(r);
  EXPECT_EQ(resumed.task().start(), p);
  EXPECT_LE((resumed.task().end() - original.task().end()).norm(), 1e-12);

  // Everything else is kept.
  EXPECT_EQ(r.name, "paper_resumed");
  EXPECT_EQ(r.scheme, sc.scheme);
  EXPECT_EQ(r.hold, sc.hold);
  EXPECT_EQ(r.rate_hz, sc.rate_hz);
  EXPECT_EQ(r.mu_p, sc.mu_p);
  EXPECT_EQ(r.gains.task_kp, sc.gains.task_kp);
  EXPECT_EQ(r.urdf, sc.urdf);
  EXPECT_EQ(r.frame, sc.frame);
}

TEST(ControlResume, DurationScalesWithTheRemainingLength) {
  const Scenario sc = Paper();
  const model::Model m = LoadScenarioModel(sc);
  // From q0 itself: the whole line is left, the whole duration.
  const ResumePlan whole = PlanResume(m, sc, Q0(sc));
  EXPECT_NEAR(whole.remaining_m, whole.original_length_m, 1e-12);
  EXPECT_NEAR(whole.scenario.duration, sc.duration, 1e-9);
  // Part-way: T * remaining / L.
  const ResumePlan part = PlanResume(m, sc, Moved(sc));
  const double expected = sc.duration * part.remaining_m / part.original_length_m;
  ASSERT_GT(expected, 1.0);
  EXPECT_NEAR(part.scenario.duration, expected, 1e-12);
  EXPECT_LT(part.scenario.duration, sc.duration);
  // Measured 0.1 mm before the end of a 0.5 m line: 10 s * 0.0002 is below the 1 s minimum.
  Scenario nearly = sc;
  const Eigen::Vector3d p0 = Fk(m, sc.frame, Q0(sc));
  nearly.line_start_fk = false;
  nearly.line_start = p0 - Eigen::Vector3d(0.4999, 0.0, 0.0);
  nearly.line_delta = Eigen::Vector3d(0.5, 0.0, 0.0);
  const ResumePlan tiny = PlanResume(m, nearly, Q0(sc));
  EXPECT_NEAR(tiny.remaining_m, 1e-4, 1e-12);
  EXPECT_EQ(tiny.scenario.duration, kMinResumeDuration);
}

TEST(ControlResume, ExplicitLineStartKeepsItsEndPoint) {
  Scenario sc = Paper();
  sc.line_start_fk = false;
  sc.line_start = Eigen::Vector3d(0.7, -0.1, 0.8);
  sc.line_delta = Eigen::Vector3d(-0.3, 0.4, 0.05);
  const model::Model m = LoadScenarioModel(sc);
  const ResumePlan plan = PlanResume(m, sc, Moved(sc));
  EXPECT_LE((plan.end - Eigen::Vector3d(0.4, 0.3, 0.85)).norm(), 1e-12);
  EXPECT_LE((plan.start + plan.scenario.line_delta - plan.end).norm(), 1e-12);
  EXPECT_TRUE(plan.scenario.line_start_fk);
}

TEST(ControlResume, NameGetsTheSuffixOnce) {
  const Scenario sc = Paper();
  const Scenario once = ResumeScenario(sc, Moved(sc));
  const Scenario twice = ResumeScenario(once, Moved(sc));
  EXPECT_EQ(once.name, "paper_resumed");
  EXPECT_EQ(twice.name, "paper_resumed");
}

TEST(ControlResume, BadMeasuredQThrowsANamedError) {
  const Scenario sc = Paper();
  EXPECT_NE(ErrorOf(sc, Eigen::VectorXd::Zero(7)).find("measured q: expected 6 joints, got 7"), std::string::npos)
      << ErrorOf(sc, Eigen::VectorXd::Zero(7));
  EXPECT_NE(ErrorOf(sc, Eigen::VectorXd()).find("expected 6 joints, got 0"), std::string::npos);
  Eigen::VectorXd q = Q0(sc);
  q[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(ErrorOf(sc, q).find("measured q[2] is not finite"), std::string::npos) << ErrorOf(sc, q);
  q = Q0(sc);
  q[4] = std::numeric_limits<double>::infinity();
  EXPECT_NE(ErrorOf(sc, q).find("measured q[4] is not finite"), std::string::npos) << ErrorOf(sc, q);
  q = Q0(sc);
  q[1] = 10.0;  // beyond joint 2's limit
  EXPECT_NE(ErrorOf(sc, q).find("measured q[1] = 10 is outside the joint limits"), std::string::npos)
      << ErrorOf(sc, q);
  // The original's q0 is checked too (its end point depends on fk(q0)).
  Scenario bad = sc;
  bad.q0.pop_back();
  EXPECT_NE(ErrorOf(bad, Q0(sc)).find("q0: expected 6 joint positions, got 5"), std::string::npos)
      << ErrorOf(bad, Q0(sc));
}

TEST(ControlResume, RestartMidTaskFinishesAtTheOriginalEndPoint) {
  // The original task in closed loop with the exact model for 4 s, then "killed": the arm is
  // held where it is (at rest, as the plant's safe mode does), a new controller resumes from
  // the measured q and runs its whole (shorter) task.
  const Scenario sc = Paper();
  Controller first(sc);
  const model::Model& m = first.model();
  testing::ExactPlant plant(m);
  JointState st;
  st.q = Q0(sc);
  st.qd = Eigen::VectorXd::Zero(6);
  const double dt = 1.0 / sc.rate_hz;
  for (int k = 0; k < 4000; ++k) {
    st.t = k * dt;
    st.seq = k;
    const Command& c = first.Step(st, st.t);
    plant.Step(st.q, st.qd, c.tau, dt);
  }
  const Scenario r = ResumeScenario(sc, st.q);
  EXPECT_GT(r.duration, 1.0);
  EXPECT_LT(r.duration, sc.duration);
  Controller second(r);
  const testing::LoopResult res = testing::RunClosedLoop(second);
  EXPECT_EQ(res.fallbacks, 0) << res.first_failure;
  EXPECT_EQ(res.position_violations, 0);
  EXPECT_LE(res.final_ee_error, 1e-4);
  EXPECT_LE(res.max_ee_error, 1e-3);
  EXPECT_LE((second.task().end() - first.task().end()).norm(), 1e-12);
}

}  // namespace
}  // namespace lvi::control
