// Tests of the paper's network (30) run against the moving QP (qp::LviNetwork, and through
// qp::QpSolver with method network).
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "qp/lvi_network.h"
#include "qp/network_solver.h"
#include "qp/qp_solver.h"
#include "tests/qp/qp_test_util.h"

namespace lvi::qp {
namespace {

using testing::KnownQp;
using testing::LviResidual;
using testing::MakeKnownQp;

TEST(LviNetworkTest, ConvergesOnFixedQp) {
  std::mt19937 rng(21);
  const KnownQp k = MakeKnownQp(rng, 6, 3, 10, 1, 1, 0);
  LviNetwork net(6, 3);
  double first = 0.0;
  for (int tick = 0; tick < 3000; ++tick) {
    net.Step(k.qp);
    if (tick == 0) first = net.info().kkt_residual;
  }
  EXPECT_GT(first, 1e3 * net.info().kkt_residual);
  EXPECT_LE(LviResidual(k.qp, net.x(), net.y()), 1e-7);
  EXPECT_LE((net.x() - k.x).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LE(net.xdot().cwiseAbs().maxCoeff(), 1e-3);  // at equilibrium dx/dt vanishes
}

// A QP whose solution moves at a known constant rate: x*(t) = x0 + t v with v = 0 on the
// active bounds (so the active set and the multipliers nu stay fixed), y*(t) = y0 + t w,
// b(t) = nu - W x*(t) + J' y*(t), d(t) = J x*(t); W, J and the bounds fixed.
struct MovingKnown {
  KnownQp k;
  Eigen::VectorXd v, w, nu;
  QpProblem At(double t) const {
    QpProblem qp = k.qp;
    const Eigen::VectorXd x = k.x + t * v, y = k.y + t * w;
    qp.b = nu - qp.W * x + qp.J.transpose() * y;
    qp.d = qp.J * x;
    return qp;
  }
};

MovingKnown MakeMoving(int seed) {
  std::mt19937 rng(seed);
  MovingKnown mk;
  mk.k = MakeKnownQp(rng, 6, 3, 10, 1, 1, 0);
  const QpProblem& qp = mk.k.qp;
  mk.nu = qp.W * mk.k.x + qp.b - qp.J.transpose() * mk.k.y;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  mk.v.resize(6);
  mk.w.resize(3);
  for (int i = 0; i < 6; ++i) {
    const bool active = mk.k.x[i] <= qp.xi_lower[i] || mk.k.x[i] >= qp.xi_upper[i];
    mk.v[i] = active ? 0.0 : 0.5 * u(rng);  // |v| <= 0.5/s: over 0.3 s the free x move <= 0.15
  }
  for (int c = 0; c < 3; ++c) mk.w[c] = 0.5 * u(rng);
  return mk;
}

// For data that move linearly in t, the explicit-Euler network has an affine steady state
// u_k = alpha + k h v': its increments equal the solution's, so its dx/dt is exactly v (up to
// round-off) once the transient has decayed. That is what the velocity-level schemes use as
// the joint acceleration. Holding the QP over the tick instead (interpolate = false, the old
// mode) leaves dx/dt the decayed transient of a relaxation, nowhere near v.
TEST(LviNetworkTest, XdotOfTheMovingQpIsTheSolutionsRate) {
  const MovingKnown mk = MakeMoving(23);
  NetworkSettings s;
  s.gamma = 1e5;
  s.dt_s = 1e-3;
  NetworkSettings held = s;
  held.interpolate = false;
  LviNetwork net(6, 3, s), old(6, 3, held);
  const int ticks = 300;
  for (int tick = 0; tick <= ticks; ++tick) {
    const QpProblem qp = mk.At(tick * s.dt_s);
    net.Step(qp);
    old.Step(qp);
  }
  const double vmax = mk.v.cwiseAbs().maxCoeff();
  ASSERT_GT(vmax, 0.1);
  EXPECT_LE((net.xdot() - mk.v).cwiseAbs().maxCoeff(), 1e-6 * vmax);
  EXPECT_GE((old.xdot() - mk.v).cwiseAbs().maxCoeff(), 0.5 * vmax);
  // x lags the moving solution by a small constant: the lag (gamma A)^-1 v is O(v / gamma).
  const Eigen::VectorXd xstar = mk.k.x + ticks * s.dt_s * mk.v;
  EXPECT_LE((net.x() - xstar).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(LviNetworkTest, StateSurvivesAFailedTickOnlyResetClearsIt) {
  const MovingKnown mk = MakeMoving(29);
  Settings s;
  s.method = Method::kNetwork;
  QpSolver a(6, 3, s), b(6, 3, s);
  for (int tick = 0; tick < 50; ++tick) {
    const QpProblem qp = mk.At(tick * 1e-3);
    a.Solve(qp);
    b.Solve(qp);
    b.ResetAfterFailure();  // what the controller calls on a fallback tick
    for (int i = 0; i < 6; ++i) ASSERT_EQ(a.x()[i], b.x()[i]) << "tick " << tick;
  }
  b.Reset();
  b.Solve(mk.At(50e-3));
  a.Solve(mk.At(50e-3));
  EXPECT_GT((a.x() - b.x()).cwiseAbs().maxCoeff(), 1e-3);  // Reset starts from u = 0 again
}

TEST(LviNetworkTest, SettleTimeStartsFromASettledNetwork) {
  const MovingKnown mk = MakeMoving(31);
  NetworkSettings s;
  s.settle_time_s = 1.0;
  LviNetwork net(6, 3, s);
  net.Step(mk.At(0.0));
  EXPECT_LE(LviResidual(mk.At(0.0), net.x(), net.y()), 1e-8);
  EXPECT_GT(net.info().iterations, s.min_substeps);
}

TEST(LviNetworkTest, SubstepsFollowDtAndGammaAndBadInputIsRejected) {
  std::mt19937 rng(33);
  const KnownQp k = MakeKnownQp(rng, 6, 3, 10, 1, 1, 0);
  NetworkSettings s1, s2;
  s1.integrator = s2.integrator = NetworkIntegrator::kExplicitEuler;
  s1.dt_s = 1e-3;
  s2.dt_s = 2e-3;
  LviNetwork a(6, 3, s1), b(6, 3, s2);
  a.Step(k.qp);
  b.Step(k.qp);
  // Stability-driven count ceil(dt gamma (1 + |M|) |M|): proportional to dt (within rounding).
  EXPECT_NEAR(b.info().iterations, 2 * a.info().iterations, 2);
  QpProblem nan = k.qp;
  nan.d[0] = std::nan("");
  EXPECT_EQ(a.Step(nan).status, PcStatus::kInvalidInput);
  EXPECT_THROW(LviNetwork(6, 3, [] {
                 NetworkSettings s;
                 s.dt_s = 0.0;
                 return s;
               }()),
               std::invalid_argument);
}

// Eq. (30) written again here, independently of lvi_network.cc: du/dt for a QP held fixed.
Eigen::VectorXd Rhs30(const QpProblem& qp, double gamma, const Eigen::VectorXd& u) {
  const int n = qp.n(), m = qp.m();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = qp.W;
  M.topRightCorner(n, m) = -qp.J.transpose();
  M.bottomLeftCorner(m, n) = qp.J;
  Eigen::VectorXd q(n + m);
  q << qp.b, -qp.d;
  Eigen::VectorXd z = u - (M * u + q);
  for (int i = 0; i < n; ++i) z[i] = std::min(std::max(z[i], qp.xi_lower[i]), qp.xi_upper[i]);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n + m, n + m);
  return gamma * (I + M.transpose()) * (z - u);
}

// One tick of the implicit network against classical RK4 with 5e4 steps per tick (step
// 2e-8 s: gamma h (1 + |M|)|M| = 4e-5, far inside RK4's stability region; its own error is
// O(h^4), < 1e-12 here) on small QPs held over the tick, from a state off the solution, at
// gamma dt = 2 (the transient is mid-way: neither end point is the equilibrium). The bound:
// backward Euler is first order, global error <= C h |u''| T with h = dt / S; with S = 10
// substeps and |u''| <= (gamma |I + M'||M|)^2 |u0 - u*| this is loose, so the test states the
// observed-order claim instead: the error with 40 substeps is < 0.3 x the error with 10
// (first order: 0.25; a wrong step would not shrink), and the error with 40 substeps is below
// 2e-2 |u0 - u_end| (the distance the tick moved).
TEST(LviNetworkTest, OneTickAgreesWithFineRk4AndConvergesAtFirstOrder) {
  std::mt19937 rng(41);
  for (int trial = 0; trial < 3; ++trial) {
    const KnownQp k = MakeKnownQp(rng, 4, 2, 10, 1, 1, 0);
    const int n = 4, m = 2;
    const double dt = 1e-3;
    double mnorm = 0.0;
    {
      Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
      M.topLeftCorner(n, n) = k.qp.W;
      M.topRightCorner(n, m) = -k.qp.J.transpose();
      M.bottomLeftCorner(m, n) = k.qp.J;
      mnorm = M.cwiseAbs().rowwise().sum().maxCoeff();
    }
    const double gamma = 2.0 / (dt * (1.0 + mnorm) * mnorm);
    // Reference: from u = 0 (the network's start), RK4.
    Eigen::VectorXd u = Eigen::VectorXd::Zero(n + m);
    const int steps = 50000;
    const double h = dt / steps;
    for (int s = 0; s < steps; ++s) {
      const Eigen::VectorXd k1 = Rhs30(k.qp, gamma, u);
      const Eigen::VectorXd k2 = Rhs30(k.qp, gamma, u + 0.5 * h * k1);
      const Eigen::VectorXd k3 = Rhs30(k.qp, gamma, u + 0.5 * h * k2);
      const Eigen::VectorXd k4 = Rhs30(k.qp, gamma, u + h * k3);
      u += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    double err[2];
    const int subs[2] = {10, 40};
    for (int c = 0; c < 2; ++c) {
      NetworkSettings s;
      s.gamma = gamma;
      s.dt_s = dt;
      s.implicit_substeps = subs[c];
      LviNetwork net(n, m, s);
      net.Step(k.qp);
      Eigen::VectorXd got(n + m);
      got << net.x(), net.y();
      err[c] = (got - u).cwiseAbs().maxCoeff();
    }
    EXPECT_LT(err[1], 0.3 * err[0]) << "trial " << trial << ": " << err[0] << " " << err[1];
    EXPECT_LT(err[1], 2e-2 * u.cwiseAbs().maxCoeff()) << "trial " << trial;
  }
}


// NetworkSolver's answer on the active set (network_solver.h). The network approaches an
// active bound continuously, so its state sits a distance delta inside it while the bound's
// multiplier is large; the QP: W = I, b = (-10, 0, 0), J = [0 1 1], d = 1, box [-1, 1]^3, so
// x* = (1, 0.5, 0.5), y* = 0.5, nu_0 = -9 at the upper bound of x_0. A second LviNetwork with
// the same settings gives the state (the integration is deterministic). On every tick whose
// state has residual (29) r <= the acceptance 1e-3 (recomputed here from the QP): the status is
// usable (solved or inaccurate, never max_iterations), x_0 is exactly on its bound, x_1, x_2
// and y are the state's bit for bit, |answer - state| <= r, and the answer's KKT conditions,
// recomputed here, hold to 1e-3 with the multiplier sign at the bound (nu_0 <= 0). gamma =
// 1e3 puts several ticks in the regime 1e-6 < r <= 1e-3 (asserted, so the test exercises it).
TEST(NetworkSolverTest, AnswerOnTheActiveSetIsUsableWheneverTheStateIs) {
  QpProblem qp;
  qp.Resize(3, 1);
  qp.W.setIdentity();
  qp.b << -10.0, 0.0, 0.0;
  qp.J << 0.0, 1.0, 1.0;
  qp.d << 1.0;
  qp.xi_lower.setConstant(-1.0);
  qp.xi_upper.setConstant(1.0);
  NetworkSolverSettings s;
  s.gamma = 1e3;
  s.inaccurate_tolerance = 1e-3;
  NetworkSolver dut(3, 1, 0, s);
  LviNetwork state(3, 1, s);
  int regime = 0;
  for (int tick = 0; tick < 200; ++tick) {
    state.Step(qp);
    const Info& info = dut.Solve(qp);
    const Eigen::VectorXd& xs = state.x();
    const double r = LviResidual(qp, xs, state.y());
    if (r > s.inaccurate_tolerance) continue;
    regime += r > 1e-6;
    const Eigen::VectorXd& x = dut.result().x;
    EXPECT_TRUE(info.status == Status::kSolved || info.status == Status::kInaccurate)
        << "tick " << tick << ", state residual " << r << ", status " << ToString(info.status);
    EXPECT_EQ(x[0], 1.0) << "tick " << tick;
    EXPECT_EQ(x[1], xs[1]);
    EXPECT_EQ(x[2], xs[2]);
    EXPECT_EQ(dut.result().y[0], state.y()[0]);
    EXPECT_LE((x - xs).cwiseAbs().maxCoeff(), r);
    const Eigen::VectorXd nu = qp.W * x + qp.b - qp.J.transpose() * dut.result().y;
    EXPECT_LE(nu[0], 0.0);
    EXPECT_LE(std::max(std::abs(nu[1]), std::abs(nu[2])), 1e-3);
    EXPECT_LE(std::abs((qp.J * x - qp.d)[0]), 1e-3);
  }
  EXPECT_GE(regime, 3);  // 4 here
}

}  // namespace
}  // namespace lvi::qp
