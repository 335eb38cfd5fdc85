// Schemes: W, b, d, xi+- against hand-computed values at a known state; eq. (9) other case;
// names; pseudoinverse schemes; velocity-level xdot (= qdd) vs finite differences.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <limits>

#include <gtest/gtest.h>

#include "model/arm_model.h"
#include "qp/lvi_solver.h"
#include "qp/schemes.h"

namespace lvi::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

class SchemesTest : public ::testing::Test {
 protected:
  SchemesTest() : model_(model::LoadUrdfFile(LVI_DEFAULT_URDF)), data_(model_) {
    // Hand-set terms for a 3-joint slice would need a 3-joint model; use the PUMA560's size
    // with simple, hand-computable numbers instead.
    n_ = model_.nq;
    Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
    h.diagonal() << 1, 2, 3, 4, 5, 6;
    h(0, 1) = h(1, 0) = 0.5;
    data_.H = h;
    Eigen::Matrix<double, 6, 1> c6 = Eigen::Matrix<double, 6, 1>::Constant(0.1), g6;
    g6 << 0, 2, 0, 0, 0, 0;
    data_.c = c6;
    data_.g = g6;
    data_.p = Eigen::Vector3d(0.1, 0.2, 0.3);
    Eigen::Matrix<double, 3, 6> j = Eigen::Matrix<double, 3, 6>::Zero();
    j(0, 0) = 1.0;
    j(1, 1) = 2.0;
    j(2, 2) = 3.0;
    data_.J = j;
    data_.Jdot_qd = Eigen::Vector3d(0.01, 0.02, 0.03);
    limits_.q_min.setConstant(n_, -2.0);
    limits_.q_max.setConstant(n_, 2.0);
    limits_.qd_max.setConstant(n_, 1.0);
    limits_.qdd_max.setConstant(n_, 5.0);
    q_.setZero(n_);
    qd_.setZero(n_);
    ref_.r = Eigen::Vector3d(0.2, 0.2, 0.3);
    ref_.rd = Eigen::Vector3d(0.5, 0.0, 0.0);
    ref_.rdd = Eigen::Vector3d(0.0, 1.0, 0.0);
  }
  model::Model model_;
  model::Data data_;
  int n_ = 0;
  JointLimits limits_;
  Eigen::VectorXd q_, qd_;
  TaskReference ref_;
  SchemeSettings s_;
};

TEST_F(SchemesTest, NamesRoundTrip) {
  for (const char* name : kSchemeNames) EXPECT_STREQ(ToString(ParseScheme(name)), name);
  try {
    ParseScheme("foo");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("foo"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("pinv_mvn"), std::string::npos);
  }
  EXPECT_TRUE(IsVelocityLevel(Scheme::kMke));
  EXPECT_TRUE(IsVelocityLevel(Scheme::kPinvMvn));
  EXPECT_FALSE(IsVelocityLevel(Scheme::kMtn));
  EXPECT_TRUE(IsConventional(Scheme::kConventionalMtn));
}

TEST_F(SchemesTest, MtnTermsByHand) {
  QpProblem qp;
  q_[0] = 1.9;   // inside the critical zone [1.8, 2]
  qd_[1] = 0.9;  // near the velocity limit
  qd_[2] = 0.3;
  BuildQp(Scheme::kMtn, s_, limits_, data_, q_, qd_, ref_, qp);
  // W = H^2: (0,0) = 1 + 0.25, (0,1) = 0.5*1 + 2*0.5 = 1.5, (1,1) = 0.25 + 4.
  EXPECT_DOUBLE_EQ(qp.W(0, 0), 1.25);
  EXPECT_DOUBLE_EQ(qp.W(0, 1), 1.5);
  EXPECT_DOUBLE_EQ(qp.W(1, 1), 4.25);
  EXPECT_DOUBLE_EQ(qp.W(2, 2), 9.0);
  // b = H (c + g): c + g = (0.1, 2.1, 0.1, ...): b0 = 0.1 + 0.5*2.1, b1 = 0.05 + 4.2.
  EXPECT_DOUBLE_EQ(qp.b[0], 0.1 + 1.05);
  EXPECT_DOUBLE_EQ(qp.b[1], 0.05 + 4.2);
  EXPECT_DOUBLE_EQ(qp.b[2], 0.3);
  // d = rdd - Jdot qd (zero gains).
  EXPECT_DOUBLE_EQ(qp.d[0], -0.01);
  EXPECT_DOUBLE_EQ(qp.d[1], 1.0 - 0.02);
  EXPECT_DOUBLE_EQ(qp.d[2], -0.03);
  // eq. (14), joint 0: max(20 (0.9*-2 - 1.9), 20 (-1 - 0), -5) = -5;
  //                    min(20 (1.8 - 1.9), 20 (1 - 0), 5) = -2.
  EXPECT_DOUBLE_EQ(qp.xi_lower[0], -5.0);
  EXPECT_NEAR(qp.xi_upper[0], -2.0, 1e-12);
  // joint 1: lower max(-36, 20 (-1 - 0.9) = -38, -5) = -5; upper min(36, 20 (0.1) = 2, 5) = 2.
  EXPECT_DOUBLE_EQ(qp.xi_lower[1], -5.0);
  EXPECT_NEAR(qp.xi_upper[1], 2.0, 1e-12);
  // joint 2: upper min(36, 20*0.7 = 14, 5) = 5.
  EXPECT_DOUBLE_EQ(qp.xi_upper[2], 5.0);
}

TEST_F(SchemesTest, IwtManAndFeedback) {
  QpProblem qp;
  s_.kp = 100.0;
  s_.kd = 10.0;
  qd_[0] = 0.2;
  BuildQp(Scheme::kIwt, s_, limits_, data_, q_, qd_, ref_, qp);
  EXPECT_EQ(qp.W, data_.H);
  EXPECT_DOUBLE_EQ(qp.b[1], 2.1);
  // d0 = rdd0 + kd (rd0 - J qd) + kp (r0 - p0) - Jdot_qd0 = 0 + 10 (0.5 - 0.2) + 100 (0.1) - 0.01.
  EXPECT_NEAR(qp.d[0], 3.0 + 10.0 - 0.01, 1e-12);
  BuildQp(Scheme::kMan, s_, limits_, data_, q_, qd_, ref_, qp);
  EXPECT_TRUE(qp.W.isIdentity());
  EXPECT_TRUE(qp.b.isZero());
}

// Self-motion damping (opt-in): b += lambda W qd for the QP acceleration-level schemes only.
TEST_F(SchemesTest, SelfMotionDampingByHand) {
  QpProblem plain, damped;
  qd_ << 0.2, -0.1, 0.3, 0.4, -0.5, 0.6;
  SchemeSettings d = s_;
  d.self_motion_damping = 7.0;
  for (Scheme sc : {Scheme::kMtn, Scheme::kIwt, Scheme::kMan}) {
    BuildQp(sc, s_, limits_, data_, q_, qd_, ref_, plain);
    BuildQp(sc, d, limits_, data_, q_, qd_, ref_, damped);
    EXPECT_EQ(damped.W, plain.W) << ToString(sc);
    const Eigen::VectorXd expect = plain.b + 7.0 * plain.W * qd_;
    EXPECT_LT((damped.b - expect).cwiseAbs().maxCoeff(), 1e-12) << ToString(sc);
    EXPECT_GT((damped.b - plain.b).norm(), 1.0) << ToString(sc);
    EXPECT_EQ(damped.d, plain.d) << ToString(sc);
    EXPECT_EQ(damped.xi_lower, plain.xi_lower) << ToString(sc);
    EXPECT_EQ(damped.xi_upper, plain.xi_upper) << ToString(sc);
  }
  // The paper's baseline and the velocity-level schemes ignore it.
  for (Scheme sc : {Scheme::kConventionalMtn, Scheme::kPinvMan, Scheme::kPinvMvn, Scheme::kMke, Scheme::kMvn}) {
    BuildQp(sc, s_, limits_, data_, q_, qd_, ref_, plain);
    BuildQp(sc, d, limits_, data_, q_, qd_, ref_, damped);
    EXPECT_EQ(damped.b, plain.b) << ToString(sc);
  }
}

// What the damping is for: with J fixed and the task at rest (d = 0), MAN leaves a self-motion
// velocity untouched (x = 0); damped, the solver's x = -lambda P qd makes it decay as
// (1 - lambda dt)^k while the task velocity J qd stays zero.
TEST(SelfMotionDamping, SelfMotionVelocityDecays) {
  const auto model = model::LoadUrdfFile(LVI_DEFAULT_URDF);
  model::Data data(model);
  const int n = model.nq;
  Eigen::VectorXd q(n), qd0(n);
  q << 0.1, 0.7, -2.4, 0.3, 0.5, 0.2;
  model::ComputeAll(model, data, model.FrameId("tool0"), q, Eigen::VectorXd::Zero(n));
  data.Jdot_qd.setZero();
  // A self-motion velocity: the part of (1, ..., 1) in J's null space.
  const Eigen::MatrixXd J = data.J;
  const Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, n) - J.transpose() * (J * J.transpose()).inverse() * J;
  qd0 = P * Eigen::VectorXd::Ones(n);
  ASSERT_GT(qd0.norm(), 0.5);
  JointLimits lim;
  lim.q_min.setConstant(n, -kInf);
  lim.q_max.setConstant(n, kInf);
  lim.qd_max.setConstant(n, kInf);
  lim.qdd_max.setConstant(n, kInf);
  TaskReference ref;
  ref.r = data.p;
  const double dt = 1e-3;
  const int steps = 200;
  for (double lambda : {0.0, 10.0}) {
    SchemeSettings s;
    s.self_motion_damping = lambda;
    LviSolver solver(n, 3);
    QpProblem qp;
    Eigen::VectorXd qd = qd0;
    for (int k = 0; k < steps; ++k) {
      BuildQp(Scheme::kMan, s, lim, data, q, qd, ref, qp);
      ASSERT_EQ(solver.Solve(qp).status, Status::kSolved);
      qd += dt * solver.x();
    }
    EXPECT_LT((J * qd).norm(), 1e-9) << lambda;
    const double expect = std::pow(1.0 - lambda * dt, steps) * qd0.norm();
    EXPECT_NEAR(qd.norm(), expect, 1e-6 * qd0.norm()) << lambda;
  }
}

TEST_F(SchemesTest, VelocityLevelTermsByHand) {
  QpProblem qp;
  q_[3] = 1.98;
  s_.kp = 2.0;
  BuildQp(Scheme::kMke, s_, limits_, data_, q_, qd_, ref_, qp);
  EXPECT_EQ(qp.W, data_.H);
  EXPECT_TRUE(qp.b.isZero());
  // d = rd + kp (r - p).
  EXPECT_NEAR(qp.d[0], 0.5 + 2.0 * 0.1, 1e-12);
  EXPECT_NEAR(qp.d[1], 0.0, 1e-12);
  // eq. (22), joint 3: upper min(20 (2 - 1.98), 1) = 0.4; lower max(20 (-3.98), -1) = -1.
  EXPECT_NEAR(qp.xi_upper[3], 0.4, 1e-12);
  EXPECT_DOUBLE_EQ(qp.xi_lower[3], -1.0);
  EXPECT_DOUBLE_EQ(qp.xi_upper[0], 1.0);
  BuildQp(Scheme::kMvn, s_, limits_, data_, q_, qd_, ref_, qp);
  EXPECT_TRUE(qp.W.isIdentity());
}

TEST_F(SchemesTest, Eq9OtherCase) {
  double lo = 0, hi = 0;
  CriticalPositions(0.9, -2.0, 2.0, &lo, &hi);  // the paper's case
  EXPECT_DOUBLE_EQ(lo, -1.8);
  EXPECT_DOUBLE_EQ(hi, 1.8);
  // Both limits positive: the paper's eta theta- = 0.45 would lie *outside* [0.5, 2.5]
  // and eta theta+ = 2.25 inside: measure from the midpoint 1.5 instead.
  CriticalPositions(0.9, 0.5, 2.5, &lo, &hi);
  EXPECT_DOUBLE_EQ(lo, 1.5 - 0.9);
  EXPECT_DOUBLE_EQ(hi, 1.5 + 0.9);
  CriticalPositions(0.9, -3.0, -1.0, &lo, &hi);
  EXPECT_DOUBLE_EQ(lo, -2.9);
  EXPECT_DOUBLE_EQ(hi, -1.1);
  CriticalPositions(0.9, 0.0, 1.0, &lo, &hi);  // a zero limit is the other case too
  EXPECT_DOUBLE_EQ(lo, 0.05);
  EXPECT_DOUBLE_EQ(hi, 0.95);
  CriticalPositions(0.9, -kInf, kInf, &lo, &hi);
  EXPECT_EQ(hi, kInf);
  // In the bounds: a joint in the middle of [0.5, 2.5] at rest is not decelerated by (9);
  // a joint inside the upper critical zone is.
  limits_.q_min.setConstant(n_, 0.5);
  limits_.q_max.setConstant(n_, 2.5);
  limits_.qdd_max.setConstant(n_, 1e3);
  limits_.qd_max.setConstant(n_, 1e3);
  q_.setConstant(n_, 1.5);
  q_[1] = 2.45;
  Eigen::VectorXd lower, upper;
  AccelerationBounds(s_, limits_, q_, qd_, lower, upper);
  EXPECT_NEAR(upper[0], 20.0 * 0.9, 1e-12);
  EXPECT_NEAR(lower[0], -20.0 * 0.9, 1e-12);
  EXPECT_LT(upper[1], 0.0);  // pushed back towards the middle
  EXPECT_NEAR(upper[1], 20.0 * (2.4 - 2.45), 1e-12);
}

TEST_F(SchemesTest, JointLimitConversionNames) {
  EXPECT_EQ(SchemeSettings().joint_limit_conversion, JointLimitConversion::kPaper);
  EXPECT_STREQ(ToString(ParseJointLimitConversion("paper")), "paper");
  EXPECT_STREQ(ToString(ParseJointLimitConversion("cascaded")), "cascaded");
  try {
    ParseJointLimitConversion("damped");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'damped'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("paper, cascaded"), std::string::npos) << e.what();
  }
}

// Hand-computed: limits [-2, 2] rad, eta_p = 0.9 (critical positions +-1.8), mu_p = mu_v = 20,
// qd_max = 1 rad/s, qdd_max = 5 rad/s^2.
TEST_F(SchemesTest, CascadedBoundsByHand) {
  SchemeSettings paper = s_;
  SchemeSettings cascaded = s_;
  cascaded.joint_limit_conversion = JointLimitConversion::kCascaded;
  q_ << 1.78, 0.0, -1.9, 1.0, 0.0, 0.0;
  qd_ << 0.5, 0.9, -0.2, 0.0, 0.0, 0.0;
  Eigen::VectorXd pl, pu, cl, cu;
  AccelerationBounds(paper, limits_, q_, qd_, pl, pu);
  AccelerationBounds(cascaded, limits_, q_, qd_, cl, cu);
  // Joint 0, 0.02 rad before the upper critical position, moving towards it at 0.5 rad/s:
  //   paper:    min(20 (1.8 - 1.78) = 0.4, 20 (1 - 0.5) = 10, 5) = 0.4
  //   cascaded: min(0.4, 20 (min(1, 0.4) - 0.5) = -2, 10, 5) = -2 (already braking)
  EXPECT_NEAR(pu[0], 0.4, 1e-12);
  EXPECT_NEAR(cu[0], -2.0, 1e-12);
  //   lower: max(20 (-1.8 - 1.78) = -71.6, 20 (max(-1, -71.6) - 0.5) = -30, -5) = -5 (both)
  EXPECT_NEAR(pl[0], -5.0, 1e-12);
  EXPECT_NEAR(cl[0], -5.0, 1e-12);
  // Joint 1 in the middle: mu_p (1.8 - 0) = 36 >= qd_max, the forms agree:
  //   upper = min(36, 20 (1 - 0.9) = 2, 5) = 2; lower = max(-36, 20 (-1 - 0.9) = -38, -5) = -5.
  EXPECT_NEAR(pu[1], 2.0, 1e-12);
  EXPECT_NEAR(cu[1], 2.0, 1e-12);
  EXPECT_NEAR(pl[1], -5.0, 1e-12);
  EXPECT_NEAR(cl[1], -5.0, 1e-12);
  // Joint 2, 0.1 rad inside the lower critical zone, still moving out at -0.2 rad/s:
  //   paper lower:    max(20 (-1.8 + 1.9) = 2, 20 (-1 + 0.2) = -16, -5) = 2
  //   cascaded lower: max(2, 20 (max(-1, 2) + 0.2) = 44, -5) = 44 (above qdd_max: an
  //                   inverted box, the solver reports it infeasible)
  //   upper (both):   min(20 (1.8 + 1.9) = 74, 20 (1 + 0.2) = 24, 5) = 5
  EXPECT_NEAR(pl[2], 2.0, 1e-12);
  EXPECT_NEAR(cl[2], 44.0, 1e-12);
  EXPECT_NEAR(pu[2], 5.0, 1e-12);
  EXPECT_NEAR(cu[2], 5.0, 1e-12);
  // Joint 3 at q = 1 at rest: 20 (1.8 - 1) = 16 >= qd_max: upper = min(16, 20, 5) = 5.
  EXPECT_NEAR(cu[3], 5.0, 1e-12);
  EXPECT_NEAR(pu[3], 5.0, 1e-12);
  // Continuous joint: infinite position terms stay infinite, the velocity term remains.
  limits_.q_min[4] = -kInf;
  limits_.q_max[4] = kInf;
  limits_.qdd_max[4] = kInf;
  qd_[4] = 0.25;
  AccelerationBounds(cascaded, limits_, q_, qd_, cl, cu);
  EXPECT_NEAR(cu[4], 20.0 * (1.0 - 0.25), 1e-12);
  EXPECT_NEAR(cl[4], 20.0 * (-1.0 - 0.25), 1e-12);
  // BuildQp uses the setting; velocity level (eq. 22) does not depend on it.
  QpProblem a, b;
  BuildQp(Scheme::kMan, cascaded, limits_, data_, q_, qd_, ref_, a);
  EXPECT_NEAR(a.xi_upper[0], -2.0, 1e-12);
  BuildQp(Scheme::kMvn, paper, limits_, data_, q_, qd_, ref_, a);
  BuildQp(Scheme::kMvn, cascaded, limits_, data_, q_, qd_, ref_, b);
  EXPECT_EQ(a.xi_lower, b.xi_lower);
  EXPECT_EQ(a.xi_upper, b.xi_upper);
}

// One free joint (a double integrator, like MTN's torque-free wrist joint 5) coasting at
// 2.4 rad/s towards its upper limit 100 deg, with the URDF's wrist limits (3 rad/s,
// 20 rad/s^2), eta_p = 0.9, mu_v = 20. Each 1 ms tick the QP min |qdd - 0|^2 in the box gives
// qdd = clamp(0, xi-, xi+) (xi+ when the box is inverted); semi-implicit Euler. The paper's
// bound (9) is an undamped spring on the acceleration: the joint overshoots the critical
// position 90 deg by about v / sqrt(mu_p) and passes the limit. The cascaded bound stops it.
struct FreeSwing {
  double q_max = 0.0;        // rad, largest position reached
  double max_abs_qdd = 0.0;  // rad/s^2
  int inverted_ticks = 0;    // ticks with xi- > xi+
};

FreeSwing RunFreeSwing(JointLimitConversion conversion, double mu_p) {
  JointLimits lim;
  lim.q_min = Eigen::VectorXd::Constant(1, -100.0 * M_PI / 180.0);
  lim.q_max = Eigen::VectorXd::Constant(1, 100.0 * M_PI / 180.0);
  lim.qd_max = Eigen::VectorXd::Constant(1, 3.0);
  lim.qdd_max = Eigen::VectorXd::Constant(1, 20.0);
  SchemeSettings s;
  s.mu_p = mu_p;
  s.joint_limit_conversion = conversion;
  Eigen::VectorXd q = Eigen::VectorXd::Constant(1, 0.0), qd = Eigen::VectorXd::Constant(1, 2.4);
  Eigen::VectorXd lo, hi;
  FreeSwing r;
  r.q_max = q[0];
  const double dt = 1e-3;
  for (int k = 0; k < 3000; ++k) {
    AccelerationBounds(s, lim, q, qd, lo, hi);
    r.inverted_ticks += lo[0] > hi[0];
    const double qdd = std::min(std::max(0.0, lo[0]), hi[0]);
    r.max_abs_qdd = std::max(r.max_abs_qdd, std::fabs(qdd));
    qd[0] += dt * qdd;
    q[0] += dt * qd[0];
    r.q_max = std::max(r.q_max, q[0]);
  }
  return r;
}

TEST(JointLimitConversion, PaperFormOvershootsTheLimitCascadedDoesNot) {
  const double limit = 100.0 * M_PI / 180.0, crit = 0.9 * limit;
  const FreeSwing paper20 = RunFreeSwing(JointLimitConversion::kPaper, 20.0);
  const FreeSwing paper5 = RunFreeSwing(JointLimitConversion::kPaper, 5.0);
  const FreeSwing cascaded5 = RunFreeSwing(JointLimitConversion::kCascaded, 5.0);
  const FreeSwing cascaded20 = RunFreeSwing(JointLimitConversion::kCascaded, 20.0);
  std::printf("[ free swing ] max q: paper mu_p 20 %.4f, paper 5 %.4f, cascaded 5 %.4f, "
              "cascaded 20 %.4f rad (critical %.4f, limit %.4f); cascaded 20: %d inverted ticks\n",
              paper20.q_max, paper5.q_max, cascaded5.q_max, cascaded20.q_max, crit, limit,
              cascaded20.inverted_ticks);
  // Paper: about crit + 2.4 / sqrt(mu_p), past the 1.745 rad limit for both mu_p.
  EXPECT_GT(paper20.q_max, limit);
  EXPECT_NEAR(paper20.q_max, crit + 2.4 / std::sqrt(20.0), 0.02);
  EXPECT_GT(paper5.q_max, limit);
  // Cascaded, mu_p = 5 (mu_p qd_max <= qdd_max; damping ratio sqrt(mu_v / mu_p) / 2 = 1):
  // no overshoot of the critical position (beyond the 1 ms discretisation), the acceleration
  // limit holds, the box is never inverted.
  EXPECT_LT(cascaded5.q_max, crit + 1e-3);
  EXPECT_LE(cascaded5.max_abs_qdd, 20.0);
  EXPECT_EQ(cascaded5.inverted_ticks, 0);
  // Cascaded, mu_p = 20: the velocity bound mu_p (crit - q) shrinks at mu_p qd = 48 rad/s^2,
  // faster than the 20 rad/s^2 limit can brake: the box inverts (the QP would be infeasible,
  // as measured for MTN on the paper scenario with mu_p = 20).
  EXPECT_GT(cascaded20.inverted_ticks, 0);
}

TEST_F(SchemesTest, ConventionalSchemesMatchClosedForm) {
  QpProblem qp;
  BuildQp(Scheme::kPinvMvn, s_, limits_, data_, q_, qd_, ref_, qp);
  EXPECT_EQ(qp.xi_upper[0], kInf);
  PseudoinverseSolver pinv(n_, 3);
  const Eigen::VectorXd x = pinv.Solve(qp);
  // J^+ d with Eigen's complete orthogonal decomposition as the independent reference.
  const Eigen::VectorXd ref = qp.J.completeOrthogonalDecomposition().solve(qp.d);
  EXPECT_LE((x - ref).cwiseAbs().maxCoeff(), 1e-11);
  BuildQp(Scheme::kConventionalMtn, s_, limits_, data_, q_, qd_, ref_, qp);
  const Eigen::VectorXd xm = pinv.Solve(qp);
  // Optimality: J x = d and W x + b in the row space of J.
  EXPECT_LE((qp.J * xm - qp.d).cwiseAbs().maxCoeff(), 1e-11);
  const Eigen::VectorXd g = qp.W * xm + qp.b;
  const Eigen::VectorXd y = (qp.J * qp.J.transpose()).ldlt().solve(qp.J * g);
  EXPECT_LE((g - qp.J.transpose() * y).cwiseAbs().maxCoeff(), 1e-10);
  // The LVI solver agrees with the closed form when no bound is present.
  LviSolver lvi(n_, 3);
  EXPECT_EQ(lvi.Solve(qp).status, Status::kSolved);
  EXPECT_LE((lvi.x() - xm).cwiseAbs().maxCoeff(), 1e-10);
}

TEST_F(SchemesTest, BadSizesThrow) {
  QpProblem qp;
  Eigen::VectorXd q5(5);
  EXPECT_THROW(BuildQp(Scheme::kMtn, s_, limits_, data_, q5, qd_, ref_, qp),
               std::invalid_argument);
  EXPECT_THROW(SchemeBuilder(model_, 0, Scheme::kMtn, SchemeSettings{1.5, 20, 20, 0, 0}),
               std::invalid_argument);
}

// MKE on the real PUMA560 along a motion: the sensitivity xdot (joint acceleration) vs a
// central difference of independently solved QPs built at the states a step ahead and behind.
TEST(SchemesModelTest, MkeXdotMatchesFiniteDifferenceOfSolutions) {
  const auto model = model::LoadUrdfFile(LVI_DEFAULT_URDF);
  const int frame = model.FrameId("tool0");
  const int n = model.nq;
  model::Data data(model);
  for (const Scheme scheme : {Scheme::kMke, Scheme::kMvn}) {
    SchemeSettings ss;
    ss.kp = 5.0;
    SchemeBuilder builder(model, frame, scheme, ss);
    Eigen::VectorXd q(n), qd(n);
    q << 0.1, 0.7, -2.2, 0.3, 0.5, -0.4;
    qd << 0.3, -0.2, 0.4, 0.5, -0.6, 0.7;
    TaskReference ref;
    model::ComputeAll(model, data, frame, q, qd);
    ref.r = data.p + Eigen::Vector3d(0.01, -0.02, 0.0);
    ref.rd = Eigen::Vector3d(0.1, 0.05, -0.1);
    ref.rdd = Eigen::Vector3d(0.2, -0.1, 0.3);
    QpProblem qp;
    QpData dqp;
    builder.Build(data, q, qd, ref, qp);
    builder.BuildDerivative(data, q, qd, ref, dqp);
    LviSolver dut(n, 3);
    ASSERT_EQ(dut.Solve(qp, dqp).status, Status::kSolved);
    // Move the state along (q, qd) -> (q + h qd, qd + h qdd_guess) and the reference along
    // its own derivatives; qd's change only enters through the measured-error feedback, which
    // the derivative models via J qd: use qd as the motion and keep qd fixed.
    const double h = 1e-5;
    auto solve_at = [&](double s) {
      const Eigen::VectorXd qs = q + s * qd;
      TaskReference rs;
      rs.r = ref.r + s * ref.rd;
      rs.rd = ref.rd + s * ref.rdd;
      rs.rdd = ref.rdd;
      model::ComputeAll(model, data, frame, qs, qd);
      QpProblem p;
      builder.Build(data, qs, qd, rs, p);
      LviSolver sv(n, 3);
      sv.Solve(p);
      return Eigen::VectorXd(sv.x());
    };
    const Eigen::VectorXd fd = (solve_at(h) - solve_at(-h)) / (2.0 * h);
    EXPECT_LE((dut.xdot() - fd).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + fd.cwiseAbs().maxCoeff()))
        << ToString(scheme) << "\nxdot " << dut.xdot().transpose() << "\nfd   " << fd.transpose();
    EXPECT_GT(dut.xdot().cwiseAbs().maxCoeff(), 1e-3);
  }
}

}  // namespace
}  // namespace lvi::qp
