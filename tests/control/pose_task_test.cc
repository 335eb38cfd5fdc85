// Full-pose tasks: SO(3) Log/Exp against Eigen's AngleAxis, the orientation error's time
// derivative and Jacobian by finite differences on the Panda, the slerp reference, and the
// Panda in closed loop (exact model, RK4) on a straight line with a fixed orientation (6 task
// rows) for each of the five QP schemes.
#include <cmath>
#include <random>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "controller/control/task.h"
#include "model/arm_model.h"
#include "tests/control/closed_loop.h"

namespace lvi::control {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::VectorXd;

constexpr double kPi = 3.14159265358979323846;

Matrix3d AA(const Vector3d& w) {
  const double th = w.norm();
  if (th == 0.0) return Matrix3d::Identity();
  return Eigen::AngleAxisd(th, w / th).toRotationMatrix();
}

TEST(So3, ExpAndLogAgreeWithAngleAxis) {
  std::mt19937 rng(3);
  std::normal_distribution<double> nd;
  for (int k = 0; k < 2000; ++k) {
    Vector3d u(nd(rng), nd(rng), nd(rng));
    u.normalize();
    // Angles from 1e-12 up to pi - 1e-9, log-spaced near both ends.
    const double pick = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
    const double th = k % 3 == 0 ? std::pow(10.0, -12.0 + 12.0 * pick)
                    : k % 3 == 1 ? kPi - std::pow(10.0, -9.0 + 9.0 * pick)
                                 : kPi * pick;
    const Vector3d w = th * u;
    EXPECT_LT((ExpSO3(w) - AA(w)).norm(), 1e-15 + 1e-15 * th) << th;
    const Vector3d back = LogSO3(AA(w));
    // Near pi the axis is determined to ~ eps / (pi - th); compare rotations there.
    EXPECT_LT((AA(back) - AA(w)).norm(), 1e-14) << th;
    if (kPi - th > 1e-6) {
      EXPECT_LT((back - w).norm(), 1e-13 + 1e-13 / (kPi - th)) << th;
    }
    EXPECT_LE(back.norm(), kPi + 1e-15);
  }
  EXPECT_EQ(LogSO3(Matrix3d::Identity()), Vector3d::Zero());
  // Exactly pi about x, y, z and a diagonal axis.
  for (const Vector3d& u : {Vector3d(Vector3d::UnitX()), Vector3d(Vector3d::UnitY()),
                            Vector3d(Vector3d::UnitZ()), Vector3d(Vector3d(1, 1, 1).normalized())}) {
    const Vector3d e = LogSO3(AA(kPi * u));
    EXPECT_NEAR(e.norm(), kPi, 1e-12);
    EXPECT_NEAR(std::fabs(e.normalized().dot(u)), 1.0, 1e-12);
  }
}

TEST(So3, OrientationErrorTurnsRIntoRd) {
  std::mt19937 rng(4);
  std::normal_distribution<double> nd;
  for (int k = 0; k < 500; ++k) {
    const Matrix3d R = AA(Vector3d(nd(rng), nd(rng), nd(rng)));
    const Matrix3d Rd = AA(Vector3d(nd(rng), nd(rng), nd(rng)));
    const Vector3d e = OrientationError(Rd, R);
    EXPECT_LT((ExpSO3(e) * R - Rd).norm(), 1e-13);
    // Its size is the angle between the two, acos((tr(Rd R') - 1) / 2).
    const double angle = std::acos(std::clamp(((Rd * R.transpose()).trace() - 1.0) / 2.0, -1.0, 1.0));
    EXPECT_NEAR(e.norm(), angle, 1e-7);
  }
}

class PandaOrientation : public ::testing::Test {
 protected:
  PandaOrientation()
      : model_(model::LoadUrdfFile(LVI_SOURCE_DIR "/models/panda/panda.urdf")), data_(model_) {
    tcp_ = model_.FrameId("panda_hand_tcp");
  }
  Matrix3d R(const VectorXd& q) { return model::FramePose(model_, data_, tcp_, q).linear(); }
  model::Model model_;
  model::Data data_;
  int tcp_;
};

TEST_F(PandaOrientation, ErrorJacobianAndDerivativeByFiniteDifferences) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    VectorXd q(7), qd(7);
    for (int i = 0; i < 7; ++i) {
      q[i] = 0.5 * (model_.q_min[i] + model_.q_max[i]) + 0.4 * (model_.q_max[i] - model_.q_min[i]) * u(rng);
      qd[i] = u(rng);
    }
    model::ComputeKinematics(model_, data_, tcp_, q);
    const Eigen::MatrixXd Jw = data_.J_pose.bottomRows<3>();
    // At zero error: de/dq = -J_w (the rows the controller puts in the QP, with e's sign).
    const Matrix3d Rd0 = R(q);
    for (int i = 0; i < 7; ++i) {
      VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const Vector3d de = (OrientationError(Rd0, R(qp)) - OrientationError(Rd0, R(qm))) / (2 * h);
      EXPECT_LT((de + Jw.col(i)).norm(), 1e-8) << i;
    }
    // At any error below pi: d/dt (|e|^2 / 2) = -e . w exactly (the feedback kp e drives |e|
    // down at every size, not only near zero).
    const Matrix3d Rd = AA(Vector3d(u(rng), u(rng), u(rng)) * 1.5) * Rd0;
    const Vector3d e = OrientationError(Rd, R(q));
    const double ep = OrientationError(Rd, R(q + h * qd)).squaredNorm();
    const double em = OrientationError(Rd, R(q - h * qd)).squaredNorm();
    EXPECT_NEAR(0.5 * (ep - em) / (2 * h), -e.dot(Jw * qd), 1e-7 * (1 + e.norm()));
  }
}

TEST(OrientationTaskTest, SlerpRestToRestWithItsOwnAngularVelocity) {
  const Matrix3d start = AA(Vector3d(0.3, -0.2, 0.5));
  const Vector3d rot(0.4, 0.1, -0.6);
  const OrientationTask task(start, rot, 2.0);
  EXPECT_EQ(task.At(0.0).R, start);
  EXPECT_EQ(task.At(-1.0).w, Vector3d::Zero());
  EXPECT_LT((task.At(2.0).R - AA(rot) * start).norm(), 1e-15);
  EXPECT_EQ(task.At(5.0).w, Vector3d::Zero());
  const double h = 1e-6;
  for (double t : {0.1, 0.5, 1.0, 1.7}) {
    const OrientationReference r = task.At(t);
    const Vector3d w_fd = LogSO3(task.At(t + h).R * task.At(t - h).R.transpose()) / (2 * h);
    EXPECT_LT((r.w - w_fd).norm(), 1e-8) << t;
    const Vector3d wd_fd = (task.At(t + h).w - task.At(t - h).w) / (2 * h);
    EXPECT_LT((r.wd - wd_fd).norm(), 1e-7) << t;
  }
  const OrientationTask still(start, Vector3d::Zero(), 2.0);
  EXPECT_EQ(still.At(1.0).R, start);
  EXPECT_THROW(OrientationTask(2.0 * start, rot, 1.0), std::invalid_argument);
  EXPECT_THROW(OrientationTask(start, rot, 0.0), std::invalid_argument);
  EXPECT_EQ(ParseTaskType("pose"), TaskType::kPose);
  EXPECT_EQ(TaskRows(TaskType::kPose), 6);
  EXPECT_EQ(TaskRows(TaskType::kOrientation), 3);
  EXPECT_THROW(ParseTaskType("Pose"), std::invalid_argument);
}

TEST(PoseTaskScenario, TaskKeysParseAndBadOnesNameTheKey) {
  const std::string base = "name = \"t\"\nq0 = [0.0]\nduration = 1.0\n[line]\ndelta = [0.0, 0.0, 0.0]\n";
  const Scenario s = ParseScenario(base + "[task]\ntype = \"orientation\"\nframe = \"tool0\"\n"
                                          "rotation = [0.1, 0.2, 0.3]\n");
  EXPECT_EQ(s.task_type, "orientation");
  EXPECT_EQ(s.frame, "tool0");
  EXPECT_EQ(s.task_rotation, Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(ParseScenario(base).task_type, "position");  // the default: the paper's task
  auto error = [&](const std::string& task) {
    try {
      ParseScenario(base + "[task]\n" + task);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("type = \"full\"\n").find("task.type"), std::string::npos) << error("type = \"full\"\n");
  EXPECT_NE(error("rotation = [1.0]\n").find("task.rotation"), std::string::npos);
  EXPECT_NE(error("frames = \"x\"\n").find("task.frames"), std::string::npos);
}

// The Panda on scenarios/panda_line.toml in closed loop with the exact model (RK4, torque held
// over each 1 ms tick): every QP scheme tracks position and orientation and keeps the limits.
//
// Bounds (independent of what the run prints): the plant is the controller's model, so the
// only disturbance is the zero-order hold. Over one tick the commanded task acceleration is off
// by at most about dt * (reference jerk + |d/dt (Jdot qd)|) ~ 1e-3 * (0.17 m/s^3 + a few m/s^3);
// the feedback (kp = 400 1/s^2, kd = 40 1/s, critically damped) turns a task-acceleration error
// a into a steady error a / kp ~ 1e-5 m or rad. So 1e-4 m and 1e-4 rad (0.006 deg) leave a
// factor ~10. A scheme that lost the orientation rows (a position-only QP) would let the
// orientation drift with the self motion by 1e-2 rad or more.
class PandaLine : public ::testing::TestWithParam<const char*> {};

TEST_P(PandaLine, TracksPositionAndOrientationWithinLimits) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_line.toml");
  s.scheme = GetParam();
  ASSERT_EQ(s.task_type, "pose");
  Controller ctl(s);
  const model::Model& m = ctl.model();
  const int n = m.nq;
  ASSERT_EQ(n, 7);
  testing::ExactPlant plant(m);
  model::Data data(m);
  JointState st;
  st.q = Eigen::Map<const VectorXd>(s.q0.data(), n);
  st.qd = VectorXd::Zero(n);
  const int f = m.FrameId(s.frame);
  const Matrix3d R0 = model::FramePose(m, data, f, st.q).linear();
  const double dt = 1.0 / s.rate_hz;
  const int steps = static_cast<int>(std::llround(s.total_time() / dt));
  double max_pos = 0.0, max_rot = 0.0;
  int fallbacks = 0, clamped = 0, pos_viol = 0, vel_viol = 0, acc_viol = 0;
  const double tol = 1e-9;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    st.t = t;
    st.seq = k;
    const Command& c = ctl.Step(st, t);
    // Errors from the state, computed here: position against the line, orientation as the
    // angle between R(q) and R(q0), acos((tr(R0' R) - 1) / 2).
    const Eigen::Isometry3d X = model::FramePose(m, data, f, st.q);
    max_pos = std::max(max_pos, (ctl.task().At(t).r - X.translation()).norm());
    const double cosang = std::clamp(((R0.transpose() * X.linear()).trace() - 1.0) / 2.0, -1.0, 1.0);
    max_rot = std::max(max_rot, std::acos(cosang));
    fallbacks += c.status.fallback;
    clamped += c.status.clamped_joints > 0;
    const VectorXd& qdd = plant.Accel(st.q, st.qd, c.tau);
    bool pv = false, vv = false, av = false;
    for (int i = 0; i < n; ++i) {
      pv |= st.q[i] < m.q_min[i] - tol || st.q[i] > m.q_max[i] + tol;
      vv |= std::fabs(st.qd[i]) > m.qd_max[i] + tol;
      av |= std::fabs(qdd[i]) > m.qdd_max[i] + 1e-6;
    }
    pos_viol += pv;
    vel_viol += vv;
    acc_viol += av;
    if (k < steps) plant.Step(st.q, st.qd, c.tau, dt);
  }
  EXPECT_EQ(fallbacks, 0);
  EXPECT_EQ(clamped, 0);
  EXPECT_EQ(pos_viol, 0);
  EXPECT_EQ(vel_viol, 0);
  EXPECT_EQ(acc_viol, 0);
  EXPECT_LT(max_pos, 1e-4) << GetParam();
  EXPECT_LT(max_rot, 1e-4) << GetParam();
  EXPECT_LT(ctl.counters().max_orientation_error, 1e-4);
  // The line was travelled: the end point is reached.
  const Eigen::Isometry3d X = model::FramePose(m, data, f, st.q);
  EXPECT_LT((X.translation() - ctl.task().end()).norm(), 1e-4);
  RecordProperty("max_position_error_m", std::to_string(max_pos));
  RecordProperty("max_orientation_error_rad", std::to_string(max_rot));
  std::printf("%s: max |e_p| = %.3g m, max angle = %.3g rad\n", GetParam(), max_pos, max_rot);
}

INSTANTIATE_TEST_SUITE_P(FiveSchemes, PandaLine,
                         ::testing::Values("mtn", "iwt", "man", "mke", "mvn"));

// The position task stays the paper's: a position-only scenario builds a 3-row QP.
TEST(PoseTaskWiring, OrientationOnlyHoldsTheOrientationWhileThePositionIsFree) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_line.toml");
  s.task_type = "orientation";
  s.task_rotation = Vector3d(0.0, 0.0, 0.5);  // turn 0.5 rad about the base z axis
  s.scheme = "mvn";
  Controller ctl(s);
  testing::LoopResult r = testing::RunClosedLoop(ctl);
  EXPECT_EQ(r.fallbacks, 0);
  EXPECT_LT(ctl.counters().max_orientation_error, 1e-4);
  // Position is not a task row: it wanders from the line (here it stays where the rotation
  // leaves it), so the position error is large.
  EXPECT_GT(r.max_ee_error, 1e-3);
}

// Feedback on the log-map error: the plant starts 0.05 rad away on joint 7 (the flange roll,
// which moves the orientation about the TCP axis and not the TCP point) from the scenario's q0,
// whose orientation is the reference. Critically damped at 20 rad/s (kp = 400, kd = 40) or
// first order at 20 1/s (velocity level): after the 4.5 s run the initial 0.05 rad is below
// 0.05 e^-20 ~ 1e-10 rad plus the tracking error, so 1e-4 rad holds with room; without the
// kp e term (or with its sign flipped) it stays near 0.05 rad or grows.
class PandaOffset : public ::testing::TestWithParam<const char*> {};

TEST_P(PandaOffset, OrientationFeedbackRemovesAnInitialError) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_line.toml");
  s.scheme = GetParam();
  Controller ctl(s);
  const model::Model& m = ctl.model();
  testing::ExactPlant plant(m);
  JointState st;
  st.q = Eigen::Map<const VectorXd>(s.q0.data(), 7);
  st.q[6] += 0.05;
  st.qd = VectorXd::Zero(7);
  const double dt = 1.0 / s.rate_hz;
  const int steps = static_cast<int>(std::llround(s.total_time() / dt));
  double first = -1.0, last = 0.0;
  int fallbacks = 0;
  for (int k = 0; k <= steps; ++k) {
    st.t = k * dt;
    st.seq = k;
    const Command& c = ctl.Step(st, k * dt);
    if (first < 0) first = c.status.orientation_error;
    last = c.status.orientation_error;
    fallbacks += c.status.fallback;
    if (k < steps) plant.Step(st.q, st.qd, c.tau, dt);
  }
  EXPECT_NEAR(first, 0.05, 1e-12);  // a rotation of joint 7 alone: the angle is 0.05 rad
  EXPECT_LT(last, 1e-4) << GetParam();
  EXPECT_EQ(fallbacks, 0);
}

INSTANTIATE_TEST_SUITE_P(AccelerationAndVelocityLevel, PandaOffset, ::testing::Values("man", "mvn"));

}  // namespace
}  // namespace lvi::control
