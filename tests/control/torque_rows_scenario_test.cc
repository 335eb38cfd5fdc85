// Issue 14: torque rows and the obstacle as scenarios, closed loop with the Bullet plant
// in-process (tests/control/rows_bullet_loop.h). Bounds are independent of the implementation:
//   - torque: |tau_i| <= tau_max_i before the clamp (ControlStatus::tau_ratio <= 1, with 1e-9 for
//     the rounding of H qdd + c + g against the row bounds the solver meets to ~1e-12 relative);
//   - tracking: 1 cm, an order of magnitude below the 0.1 m at which lvi_sim calls a run diverged
//     (metrics/ divergence_criteria) and below the 0.137 m the clamp-after-the-fact run reaches;
//   - clearance: |p - c| - R from the model's forward kinematics of the measured q (not from the
//     rows), >= 0: the rows keep |p - c| >= R + margin with margin = 1 cm, which is the tolerance
//     for discrete time and for the Bullet plant departing from the controller's model.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "tests/control/rows_bullet_loop.h"

namespace lvi::control {
namespace {

Scenario Load(const char* file) {
  return LoadScenarioFile(std::string(LVI_SOURCE_DIR "/scenarios/") + file);
}

constexpr double kTrackBound = 0.01;  // m (see the header comment)

TEST(TorqueRowsScenario, RowsKeepTheTorqueLimitBeforeTheClampAndTheTask) {
  Scenario s = Load("puma_torque.toml");
  ASSERT_TRUE(s.torque_rows);
  s.scheme = "mtn";
  const testing::RowsLoopResult r = testing::RunRowsBullet(s);
  EXPECT_LE(r.max_tau_ratio, 1.0 + 1e-9);
  EXPECT_GE(r.max_tau_ratio, 1.0 - 1e-6) << "the limit never binds: the test proves nothing";
  EXPECT_EQ(r.tau_over_ticks, 0);
  EXPECT_LE(r.ee_max, kTrackBound);
  EXPECT_EQ(r.limit_violation_ticks, 0);
  EXPECT_EQ(r.fallbacks, 0);
}

// The same task with the torque clamped after the fact (the paper's QP): MTN asks for more than
// the limit before the clamp, and the clamped arm loses the line.
TEST(TorqueRowsScenario, WithoutRowsMtnExceedsTheLimitBeforeTheClampAndLosesTheLine) {
  Scenario s = Load("puma_torque.toml");
  s.torque_rows = false;
  s.scheme = "mtn";
  const testing::RowsLoopResult r = testing::RunRowsBullet(s);
  EXPECT_GT(r.tau_over_ticks, 0);
  EXPECT_GT(r.max_tau_ratio, 1.0);
  EXPECT_GT(r.ee_max, kTrackBound);
  std::printf("| puma_torque, torque_rows = false | mtn | %.3g | %.3g | %d | %d | %.4f | %d |\n", r.ee_max,
              r.ee_rms, r.limit_violation_ticks, r.tau_over_ticks, r.max_tau_ratio, r.relaxed);
}

// Every QP scheme keeps the limit before the clamp with the rows (IWT and MAN have them; MKE and
// MVN have none, TorqueRowCount = 0, and stay inside on this task anyway: the test says so).
TEST(TorqueRowsScenario, EveryQpSchemeStaysInsideTheLimitWithRows) {
  for (const char* scheme : {"mtn", "iwt", "man", "mke", "mvn"}) {
    Scenario s = Load("puma_torque.toml");
    s.scheme = scheme;
    const testing::RowsLoopResult r = testing::RunRowsBullet(s);
    EXPECT_EQ(r.tau_over_ticks, 0) << scheme;
    EXPECT_LE(r.ee_max, kTrackBound) << scheme;
    std::printf("| puma_torque | %s | %.3g | %.3g | %d | %d | %.4f | %d |\n", scheme, r.ee_max, r.ee_rms,
                r.limit_violation_ticks, r.tau_over_ticks, r.max_tau_ratio, r.relaxed);
  }
}

const std::vector<std::string>& ObstaclePoints(const Scenario& s) { return s.obstacle.points; }

// puma_obstacle: the PUMA560's wrist centre (tool0 task, m = 3); panda_obstacle: the Panda's
// elbow (panda_link4; pose task, m = 6, orientation error bound 0.01 rad, the same order as the
// position bound over the 0.1 m lever of a hand).
class ObstacleScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(ObstacleScenario, EveryQpSchemeKeepsThePointsOutsideTheSphere) {
  for (const char* scheme : {"mtn", "iwt", "man", "mke", "mvn"}) {
    Scenario s = Load(GetParam());
    ASSERT_TRUE(s.obstacle.enabled);
    s.scheme = scheme;
    const testing::RowsLoopResult r =
        testing::RunRowsBullet(s, ObstaclePoints(s), s.obstacle.center, s.obstacle.radius);
    EXPECT_GE(r.min_clearance, 0.0) << scheme;
    EXPECT_LE(r.ee_max, kTrackBound) << scheme;
    if (s.task_type != "position") {
      EXPECT_LE(r.rot_max, 0.01) << scheme;
    }
    EXPECT_EQ(r.limit_violation_ticks, 0) << scheme;
    EXPECT_EQ(r.fallbacks, 0) << scheme;
    std::printf("| %s | %s | %.3g | %.3g | %.3g | %.3g | %d | %d | %.4f | %d |\n", GetParam(), scheme,
                r.ee_max, r.ee_rms, r.rot_max, r.rot_rms, r.limit_violation_ticks, r.tau_over_ticks,
                r.min_clearance, r.relaxed);
  }
}

// The obstacle is really on the path: the pseudoinverse schemes (no rows) run the point into the
// sphere (clearance from forward kinematics of the measured q, not from the rows).
TEST_P(ObstacleScenario, ConventionalSchemesRunThePointThroughTheSphere) {
  for (const char* scheme : {"pinv_man", "pinv_mvn"}) {
    Scenario s = Load(GetParam());
    s.scheme = scheme;
    const testing::RowsLoopResult r =
        testing::RunRowsBullet(s, ObstaclePoints(s), s.obstacle.center, s.obstacle.radius);
    EXPECT_LT(r.min_clearance, 0.0) << scheme;
    std::printf("| %s | %s | %.3g | %.3g | %.3g | %.3g | %d | %d | %.4f | %d |\n", GetParam(), scheme,
                r.ee_max, r.ee_rms, r.rot_max, r.rot_rms, r.limit_violation_ticks, r.tau_over_ticks,
                r.min_clearance, r.relaxed);
  }
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ObstacleScenario,
                         ::testing::Values("puma_obstacle.toml", "panda_obstacle.toml"));

TEST(ObstacleTable, BadObstacleTablesAreOneLineErrors) {
  const std::string head =
      "name = \"x\"\nq0 = [0,0.5,-2,0,0,0]\nduration = 1.0\n[line]\ndelta = [0.1,0,0]\n";
  auto err = [&](const std::string& tail) {
    try {
      ParseScenario(head + tail);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(err("[obstacle]\ncenter = [0,0,0]\nradius = 0.1\n").find("obstacle.points"),
            std::string::npos);
  EXPECT_NE(err("[obstacle]\ncenter = [0,0,0]\nradius = 0.1\npoints = []\n").find("obstacle.points"),
            std::string::npos);
  EXPECT_NE(err("[obstacle]\ncenter = [0,0]\nradius = 0.1\npoints = [\"link3\"]\n")
                .find("obstacle.center"),
            std::string::npos);
  EXPECT_NE(err("[obstacle]\ncenter = [0,0,0]\nradius = -1\npoints = [\"link3\"]\n")
                .find("obstacle.radius"),
            std::string::npos);
  EXPECT_NE(err("[obstacle]\ncenter = [0,0,0]\nradius = 0.1\npoints = [\"link3\"]\nk1 = 10\nk2 = 100\n")
                .find("obstacle.k1"),
            std::string::npos);
  EXPECT_NE(err("[obstacle]\ncenter = [0,0,0]\nradius = 0.1\npoints = [\"link3\"]\nfoo = 1\n")
                .find("obstacle.foo"),
            std::string::npos);
  EXPECT_NE(err("[bounds]\ntorque_rows = 1\n").find("bounds.torque_rows"), std::string::npos);
  // A point that is no frame of the model: the Controller names it.
  Scenario s = ParseScenario(head + "[obstacle]\ncenter = [0,0,0]\nradius = 0.1\npoints = [\"nope\"]\n");
  try {
    Controller c(s);
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lvi::control
