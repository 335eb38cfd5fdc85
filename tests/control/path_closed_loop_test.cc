// Issue 22: the waypoint path (PUMA 560, position task) and the circle (Panda, pose task) in
// closed loop with an exact integration of the model's dynamics (tests/control/closed_loop.h),
// every QP scheme. The errors are computed here from the plant's state by forward kinematics
// against the reference (the path generators themselves are checked analytically in
// path_test.cc); limits are the controller model's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "controller/control/resume.h"
#include "tests/control/closed_loop.h"
#include "tests/control/rows_bullet_loop.h"

namespace lvi::control {
namespace {

using Eigen::Matrix3d;
using Eigen::VectorXd;

struct PathRun {
  double max_pos = 0.0, max_rot = 0.0, final_pos = 0.0;
  int fallbacks = 0, clamped = 0, pos_viol = 0, vel_viol = 0, acc_viol = 0;
};

PathRun RunPath(Scenario s) {
  Controller ctl(s);
  const model::Model& m = ctl.model();
  const int n = m.nq;
  testing::ExactPlant plant(m);
  model::Data data(m);
  JointState st;
  st.q = Eigen::Map<const VectorXd>(s.q0.data(), n);
  st.qd = VectorXd::Zero(n);
  const int f = m.FrameId(s.frame);
  const double dt = 1.0 / s.rate_hz;
  const int steps = static_cast<int>(std::llround(s.total_time() / dt));
  const double tol = 1e-9;
  PathRun r;
  TaskReference ref;
  OrientationReference rot;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    st.t = t;
    st.seq = k;
    const Command& c = ctl.Step(st, t);
    const Eigen::Isometry3d X = model::FramePose(m, data, f, st.q);
    ctl.Reference(t, ref, rot);
    r.max_pos = std::max(r.max_pos, (ref.r - X.translation()).norm());
    const double cosang =
        std::clamp(((rot.R.transpose() * X.linear()).trace() - 1.0) / 2.0, -1.0, 1.0);
    r.max_rot = std::max(r.max_rot, std::acos(cosang));
    r.fallbacks += c.status.fallback;
    r.clamped += c.status.clamped_joints > 0;
    const VectorXd& qdd = plant.Accel(st.q, st.qd, c.tau);
    bool pv = false, vv = false, av = false;
    for (int i = 0; i < n; ++i) {
      pv |= st.q[i] < m.q_min[i] - tol || st.q[i] > m.q_max[i] + tol;
      vv |= std::fabs(st.qd[i]) > m.qd_max[i] + tol;
      av |= std::fabs(qdd[i]) > m.qdd_max[i] + 1e-6;
    }
    r.pos_viol += pv;
    r.vel_viol += vv;
    r.acc_viol += av;
    if (k < steps) plant.Step(st.q, st.qd, c.tau, dt);
  }
  return r;
}

void ExpectTracked(const PathRun& r, const std::string& what, bool oriented) {
  EXPECT_EQ(r.fallbacks, 0) << what;
  EXPECT_EQ(r.clamped, 0) << what;
  EXPECT_EQ(r.pos_viol, 0) << what;
  EXPECT_EQ(r.vel_viol, 0) << what;
  EXPECT_EQ(r.acc_viol, 0) << what;
  EXPECT_LT(r.max_pos, 1e-4) << what;  // the goal
  if (oriented) {
    EXPECT_LT(r.max_rot, 1e-4) << what;
  }
  std::printf("%s: max |e_p| = %.3g m, max angle = %.3g rad\n", what.c_str(), r.max_pos, r.max_rot);
}

class PathClosedLoop : public ::testing::TestWithParam<const char*> {};

TEST_P(PathClosedLoop, PumaWaypoints) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/puma_waypoints.toml");
  ASSERT_EQ(s.path, Scenario::Path::kWaypoints);
  s.scheme = GetParam();
  ExpectTracked(RunPath(s), std::string("puma_waypoints ") + GetParam(), false);
}

TEST_P(PathClosedLoop, PandaCircle) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_circle.toml");
  ASSERT_EQ(s.path, Scenario::Path::kCircle);
  ASSERT_EQ(s.task_type, "pose");
  s.scheme = GetParam();
  ExpectTracked(RunPath(s), std::string("panda_circle ") + GetParam(), true);
}

INSTANTIATE_TEST_SUITE_P(FiveSchemes, PathClosedLoop,
                         ::testing::Values("mtn", "iwt", "man", "mke", "mvn"));

// The reference the loop tracks is the scenario's path: the waypoints are passed at their
// times, and the circle returns to its start.
TEST(PathReference, ControllerReferenceIsTheScenarioPath) {
  const Scenario w = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/puma_waypoints.toml");
  Controller cw(w);
  TaskReference ref;
  OrientationReference rot;
  for (size_t k = 0; k < w.waypoints.points.size(); ++k) {
    cw.Reference(w.waypoints.times[k], ref, rot);
    EXPECT_LT((ref.r - w.waypoints.points[k]).norm(), 1e-12) << k;
  }
  const Scenario c = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_circle.toml");
  Controller cc(c);
  TaskReference r0, r1, rh;
  cc.Reference(0.0, r0, rot);
  cc.Reference(c.duration, r1, rot);
  // The ramp covers w_c ramp / 2 = pi / 3 (one sixth of a turn); a third of a period later the
  // angle is pi: the point opposite the start, one diameter away.
  cc.Reference(c.circle.ramp + c.circle.period / 3.0, rh, rot);
  EXPECT_LT((r0.r - r1.r).norm(), 1e-12);
  EXPECT_NEAR((r0.r - rh.r).norm(), 0.2, 1e-5);  // radius 0.1 m (the centre is given to 1e-5 m)
}

// --resume re-plans a line from where the arm is; a path of another kind cannot be resumed, and
// says so in one line instead of resuming something else.
TEST(PathReference, OnlyALineCanBeResumed) {
  const Scenario w = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/puma_waypoints.toml");
  const model::Model m = LoadScenarioModel(w);
  try {
    PlanResume(m, w, Eigen::Map<const VectorXd>(w.q0.data(), m.nq));
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("only a [line] task can be resumed"), std::string::npos) << e.what();
  }
}

// The circle on the Bullet plant (lockstep, one 1 ms plant step per tick), the torque-minimising
// schemes: the wrist orientation within the 1e-4 rad, every URDF limit kept. Without the
// scenario's self-motion damping MTN's self-motion reaches 2.2 rad/s and the plant's first-order
// step costs 1.4e-4 rad (docs/results/paths_targets.md).
TEST(PathBullet, PandaCircleOrientationOfTheTorqueMinimisingSchemes) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_circle.toml");
  for (const char* scheme : {"mtn", "iwt"}) {
    s.scheme = scheme;
    const testing::RowsLoopResult r = testing::RunRowsBullet(s);
    EXPECT_LE(r.rot_max, 1e-4) << scheme;
    EXPECT_LE(r.ee_max, 1e-4) << scheme;
    EXPECT_EQ(r.limit_violation_ticks, 0) << scheme;
    EXPECT_EQ(r.fallbacks + r.relaxed, 0) << scheme;
    std::printf("panda_circle on Bullet, %s: max |e_p| = %.3g m, max angle = %.3g rad\n", scheme,
                r.ee_max, r.rot_max);
  }
}

}  // namespace
}  // namespace lvi::control
