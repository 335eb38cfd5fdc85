// Torque rows of the acceleration-level schemes (SchemeSettings::torque_rows) on the PUMA560
// model, and the distance rows of qp/distance_rows.h against finite differences of
// the model's own kinematics.
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "qp/distance_rows.h"
#include "qp/qp_solver.h"
#include "qp/schemes.h"
#include "model/arm_model.h"

namespace lvi::qp {
namespace {

Settings WithMethod(Method method) {
  Settings s;
  s.time_cap_us = 0.0;
  s.method = method;
  if (method == Method::kProjection) {
    s.max_iterations = 200000;
    s.tolerance = 1e-10;
  }
  return s;
}

// A state and task on which MTN's unconstrained optimum needs more torque on some joint than a
// limit set just below it; the rowed QP keeps every |tau_i| within its limit and J qdd = d.
TEST(TorqueRowsTest, MtnViolatesALimitUnconstrainedAndMeetsItWithRows) {
  const model::Model model = model::LoadUrdfFile(LVI_DEFAULT_URDF);
  const int n = model.nq, frame = model.FrameId("tool0");
  model::Data data(model);
  Eigen::VectorXd q(n), qd(n);
  q << 0.3, -0.4, 0.8, 0.2, 0.5, -0.3;
  qd << 0.5, -0.4, 0.6, 0.3, -0.2, 0.4;
  model::ComputeAll(model, data, frame, q, qd);
  TaskReference ref;
  ref.r = data.p;
  ref.rdd = Eigen::Vector3d(1.5, -1.0, 2.0);
  JointLimits limits = JointLimits::FromModel(model);
  SchemeSettings plain;
  QpProblem qp0;
  BuildQp(Scheme::kMtn, plain, limits, data, q, qd, ref, qp0);
  ASSERT_EQ(qp0.r(), 0);  // off by default: the paper's QP
  QpSolver free_solver(n, 3, WithMethod(Method::kActiveSet));
  ASSERT_EQ(free_solver.Solve(qp0).status, Status::kSolved);
  const Eigen::VectorXd tau0 = data.H * free_solver.x() + data.c + data.g;
  int worst = 0;
  tau0.cwiseAbs().maxCoeff(&worst);
  // Limit the most loaded joint to 80% of what the unconstrained optimum uses.
  limits.tau_max[worst] = 0.8 * std::abs(tau0[worst]);
  ASSERT_GT(std::abs(tau0[worst]), limits.tau_max[worst] + 1e-3);  // violated without rows
  SchemeSettings rowed;
  rowed.torque_rows = true;
  ASSERT_EQ(TorqueRowCount(Scheme::kMtn, rowed, n), n);
  EXPECT_EQ(TorqueRowCount(Scheme::kMke, rowed, n), 0);  // velocity level: none
  QpProblem qp;
  BuildQp(Scheme::kMtn, rowed, limits, data, q, qd, ref, qp);
  ASSERT_EQ(qp.r(), n);
  for (Method method : {Method::kActiveSet, Method::kProjection}) {
    QpSolver dut(n, 3, n, WithMethod(method));
    const Info& info = dut.Solve(qp);
    ASSERT_EQ(info.status, Status::kSolved) << ToString(method);
    const Eigen::VectorXd tau = data.H * dut.x() + data.c + data.g;
    for (int i = 0; i < n; ++i)
      EXPECT_LE(std::abs(tau[i]), limits.tau_max[i] + 1e-6) << ToString(method) << " joint " << i;
    EXPECT_LE((qp.J * dut.x() - qp.d).cwiseAbs().maxCoeff(), 1e-8) << ToString(method);
    for (int i = 0; i < n; ++i) {
      EXPECT_GE(dut.x()[i], qp.xi_lower[i] - 1e-9);
      EXPECT_LE(dut.x()[i], qp.xi_upper[i] + 1e-9);
    }
    EXPECT_NEAR(std::abs(tau[worst]), limits.tau_max[worst], 1e-6);  // the limit is active
    EXPECT_GT(info.active_rows, 0);
  }
}

double DistanceAt(const model::Model& model, model::Data& data, int frame, const Eigen::VectorXd& q,
                  const Sphere& s, double margin) {
  model::ComputeKinematics(model, data, frame, q);
  return (data.p - s.center).norm() - s.radius - margin;
}

TEST(DistanceRowsTest, RowsMatchFiniteDifferencesOfTheModel) {
  const model::Model model = model::LoadUrdfFile(LVI_DEFAULT_URDF);
  const int n = model.nq, frame = model.FrameId("tool0");
  model::Data data(model), scratch(model);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < 5; ++t) {
    Eigen::VectorXd q(n), qd(n), qdd(n);
    for (int i = 0; i < n; ++i) {
      q[i] = 0.8 * u(rng);
      qd[i] = u(rng);
      qdd[i] = 2.0 * u(rng);
    }
    model::ComputeAll(model, data, frame, q, qd);
    Sphere s;
    s.center = data.p + Eigen::Vector3d(0.2 * u(rng), 0.2 * u(rng), 0.3);
    s.radius = 0.1;
    const double margin = 0.02, k = 5.0, k1 = 20.0, k2 = 100.0;
    Eigen::RowVectorXd a(n), b(n);
    const double vlow = VelocityDistanceRow(data.p, data.J, s, margin, k, a);
    const double d0 = DistanceAt(model, scratch, frame, q, s, margin);
    EXPECT_NEAR(vlow, -k * d0, 1e-12);
    // d/dt d along qd: the velocity row's left side a qd.
    const double h = 1e-6;
    const double rate_fd = (DistanceAt(model, scratch, frame, q + h * qd, s, margin) -
                            DistanceAt(model, scratch, frame, q - h * qd, s, margin)) / (2 * h);
    EXPECT_NEAR(a.dot(qd), rate_fd, 1e-7) << t;
    const DistanceTerms terms = Distance(data.p, data.J, qd, s, margin);
    EXPECT_NEAR(terms.rate, rate_fd, 1e-7);
    // Second derivative along theta(t) = q + qd t + qdd t^2 / 2: ddd = n' pddot + curvature,
    // and the acceleration row's left side plus its offset is n' pddot.
    const double alow = AccelerationDistanceRow(data.p, data.J, data.Jdot_qd, qd, s, margin, k1, k2, b);
    EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 0.0);  // same row vector n' J
    const double n_pddot = b.dot(qdd) - (alow + k1 * terms.rate + k2 * terms.distance);
    const Eigen::Vector3d pdot = data.J * qd;
    const Eigen::Vector3d perp = pdot - terms.normal * terms.normal.dot(pdot);
    const double curvature = perp.squaredNorm() / (data.p - s.center).norm();
    const double h2 = 1e-4;
    auto path = [&](double tt) { return Eigen::VectorXd(q + qd * tt + 0.5 * qdd * tt * tt); };
    const double dd_fd = (DistanceAt(model, scratch, frame, path(h2), s, margin) - 2.0 * d0 +
                          DistanceAt(model, scratch, frame, path(-h2), s, margin)) / (h2 * h2);
    EXPECT_NEAR(n_pddot + curvature, dd_fd, 1e-4 * (1.0 + std::abs(dd_fd))) << t;
    EXPECT_GE(curvature, 0.0);  // so the row (without it) is the conservative one
  }
}

// The velocity-level row in a QP: the solution's distance rate is >= -k d when the task would
// drive the point into the sphere.
TEST(DistanceRowsTest, VelocityRowHoldsInTheQp) {
  const model::Model model = model::LoadUrdfFile(LVI_DEFAULT_URDF);
  const int n = model.nq, frame = model.FrameId("tool0");
  model::Data data(model);
  Eigen::VectorXd q(n);
  q << 0.3, -0.4, 0.8, 0.2, 0.5, -0.3;
  model::ComputeAll(model, data, frame, q, Eigen::VectorXd::Zero(n));
  Sphere s;
  s.center = data.p + Eigen::Vector3d(0.25, 0.0, 0.0);
  s.radius = 0.1;
  QpProblem qp(n, 0, 1);
  qp.W.setIdentity();
  qp.b = -data.J.transpose() * Eigen::Vector3d(1.0, 0.0, 0.0);  // pull the point towards +x
  qp.xi_lower.setConstant(-2.0);
  qp.xi_upper.setConstant(2.0);
  const double k = 2.0;
  qp.a_lower[0] = VelocityDistanceRow(data.p, data.J, s, 0.05, k, qp.A.row(0));
  const DistanceTerms t = Distance(data.p, data.J, Eigen::VectorXd(), s, 0.05);
  QpSolver free_solver(n, 0, 0, WithMethod(Method::kActiveSet));
  QpProblem free_qp(n, 0);
  free_qp.W = qp.W;
  free_qp.b = qp.b;
  free_qp.xi_lower = qp.xi_lower;
  free_qp.xi_upper = qp.xi_upper;
  free_solver.Solve(free_qp);
  ASSERT_LT(qp.A.row(0).dot(free_solver.x()), -k * t.distance - 1e-3);  // it would violate
  QpSolver dut(n, 0, 1, WithMethod(Method::kActiveSet));
  ASSERT_EQ(dut.Solve(qp).status, Status::kSolved);
  EXPECT_GE(qp.A.row(0).dot(dut.x()), -k * t.distance - 1e-9);
}

}  // namespace
}  // namespace lvi::qp
