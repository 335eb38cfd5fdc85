// Schemes: W, b, d, xi+- against hand-computed values at a known state; eq. (9) other case;
// names; pseudoinverse schemes; velocity-level xdot (= qdd) vs finite differences.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "controller/model/arm_model.h"
#include "controller/qp/lvi_solver.h"
#include "controller/qp/schemes.h"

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
    QpDerivative dqp;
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
