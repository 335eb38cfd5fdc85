// Tests of the discrete-time LVI solver: optimality on random QPs against exact references,
// infeasible and invalid input, warm start, no allocation, network mode, xdot.
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "qp/active_set_solver.h"
#include "qp/certificate.h"
#include "qp/lvi_solver.h"
#include "tests/qp/qp_generators.h"
#include "tests/qp/qp_test_util.h"

namespace lvi::qp {
namespace {

using testing::KnownQp;
using testing::LviResidual;
using testing::MakeKnownQp;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Exact reference for small n, independent of the solver: enumerate every assignment of
// {free, lower, upper} to the variables, solve the equality KKT system with a full-pivot LU,
// and keep the feasible point with the right multiplier signs.
bool EnumerateReference(const QpProblem& qp, Eigen::VectorXd* x_out) {
  const int n = qp.n(), m = qp.m();
  int total = 1;
  for (int i = 0; i < n; ++i) total *= 3;
  for (int code = 0; code < total; ++code) {
    std::vector<int> st(n);
    int c = code;
    for (int i = 0; i < n; ++i) {
      st[i] = c % 3 - 1;
      c /= 3;
    }
    int na = 0;
    for (int i = 0; i < n; ++i) na += st[i] != 0;
    // Unknowns: x (n), y (m), nu_a (na). Rows: stationarity (n), Jx = d (m), x_a = bound (na).
    const int dim = n + m + na;
    Eigen::MatrixXd k = Eigen::MatrixXd::Zero(dim, dim);
    Eigen::VectorXd r = Eigen::VectorXd::Zero(dim);
    k.topLeftCorner(n, n) = qp.W;
    k.block(0, n, n, m) = -qp.J.transpose();
    r.head(n) = -qp.b;
    k.block(n, 0, m, n) = qp.J;
    r.segment(n, m) = qp.d;
    int a = 0;
    for (int i = 0; i < n; ++i) {
      if (st[i] == 0) continue;
      k(i, n + m + a) = -1.0;
      k(n + m + a, i) = 1.0;
      r[n + m + a] = st[i] < 0 ? qp.xi_lower[i] : qp.xi_upper[i];
      ++a;
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(k);
    if (lu.rank() < dim) continue;
    const Eigen::VectorXd s = lu.solve(r);
    bool ok = true;
    a = 0;
    for (int i = 0; i < n && ok; ++i) {
      if (st[i] == 0) {
        ok = s[i] >= qp.xi_lower[i] - 1e-9 && s[i] <= qp.xi_upper[i] + 1e-9;
      } else {
        const double nu = s[n + m + a++];
        ok = st[i] < 0 ? nu >= -1e-9 : nu <= 1e-9;
      }
    }
    if (ok) {
      *x_out = s.head(n);
      return true;
    }
  }
  return false;
}

TEST(LviSolverTest, MatchesEnumeratedReferenceOnSmallRandomQps) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 5, m = 1 + trial % 3;
    if (m >= n) continue;
    QpProblem qp(n, m);
    Eigen::MatrixXd a(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) a(i, j) = u(rng);
    qp.W = a * a.transpose() + 0.05 * Eigen::MatrixXd::Identity(n, n);
    for (int i = 0; i < n; ++i) qp.b[i] = 3.0 * u(rng);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < n; ++j) qp.J(i, j) = u(rng);
    Eigen::VectorXd x0(n);
    for (int i = 0; i < n; ++i) {
      x0[i] = 0.5 * u(rng);
      qp.xi_lower[i] = x0[i] - 0.2 - std::abs(u(rng));
      qp.xi_upper[i] = x0[i] + 0.2 + std::abs(u(rng));
    }
    qp.d = qp.J * x0;  // feasible
    Eigen::VectorXd ref;
    ASSERT_TRUE(EnumerateReference(qp, &ref)) << "trial " << trial;
    LviSolver dut(n, m);
    const Info& info = dut.Solve(qp);
    ASSERT_EQ(info.status, Status::kSolved) << "trial " << trial;
    EXPECT_LE(LviResidual(qp, dut.x(), dut.y()), 1e-9);
    EXPECT_LE((dut.x() - ref).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

struct Case {
  int n, m;
  double cond;
  int n_lower, n_upper, n_degenerate;
};

class KnownSolutionTest : public ::testing::TestWithParam<Case> {};

TEST_P(KnownSolutionTest, SolvesToTolerance) {
  const Case c = GetParam();
  std::mt19937 rng(777 + c.n * 31 + c.m);
  for (int trial = 0; trial < 20; ++trial) {
    KnownQp k = MakeKnownQp(rng, c.n, c.m, c.cond, c.n_lower, c.n_upper, c.n_degenerate);
    Settings s;
    s.time_cap_us = 0.0;  // exactness, not timing (a preempted solve would trip the cap)
    LviSolver dut(c.n, c.m, s);
    const Info& info = dut.Solve(k.qp);
    ASSERT_EQ(info.status, Status::kSolved)
        << "trial " << trial << " kkt " << info.kkt_residual << " iters " << info.iterations
        << " phase " << info.phase;
    const double r = LviResidual(k.qp, dut.x(), dut.y());
    EXPECT_LE(r, 1e-9) << "trial " << trial;
    EXPECT_NEAR(r, info.kkt_residual, 1e-11);
    // x is unique. (x, y) is the exact KKT point of the QP with b and d perturbed by the
    // residuals: b -> x is 1/lambda_min(W)-Lipschitz (W-projection onto a fixed set), and a
    // d perturbation moves x by at most sqrt(cond W) |dd| / sigma_min(J). Here lambda_min(W)
    // = |W|/cond and sigma_min(J) is computed, so the bound is the residual's, not cond's.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(k.qp.W);
    const double lmin = es.eigenvalues().minCoeff(), lmax = es.eigenvalues().maxCoeff();
    const double smin =
        c.m > 0 ? Eigen::JacobiSVD<Eigen::MatrixXd>(k.qp.J).singularValues().minCoeff() : 1.0;
    const Eigen::VectorXd nu = k.qp.W * dut.x() + k.qp.b - k.qp.J.transpose() * dut.y();
    double dual = 0.0, primal = c.m > 0 ? (k.qp.J * dut.x() - k.qp.d).cwiseAbs().maxCoeff() : 0.0;
    for (int i = 0; i < c.n; ++i)
      dual = std::max(dual, std::abs(dut.x()[i] - std::clamp(dut.x()[i] - nu[i], k.qp.xi_lower[i],
                                                             k.qp.xi_upper[i])));
    const double bound =
        10.0 * std::sqrt(double(c.n)) * (dual / lmin + primal * std::sqrt(lmax / lmin) / smin) +
        1e-13;
    EXPECT_LE((dut.x() - k.x).cwiseAbs().maxCoeff(), bound) << "trial " << trial;
    EXPECT_LT(bound, 1e-3);  // meaningful: well below the scale of x (|x| ~ 1)
  }
}

INSTANTIATE_TEST_SUITE_P(
    Random, KnownSolutionTest,
    ::testing::Values(Case{6, 3, 1e1, 0, 0, 0}, Case{6, 3, 1e2, 1, 1, 0}, Case{6, 3, 1e3, 2, 1, 1},
                      Case{6, 3, 1e6, 2, 1, 0}, Case{6, 3, 1e6, 1, 1, 2},
                      Case{10, 4, 1e4, 3, 3, 2}, Case{30, 6, 1e2, 8, 8, 3},
                      Case{30, 6, 1e6, 10, 10, 4}, Case{30, 6, 1e6, 12, 12, 0},
                      Case{20, 1, 1e5, 9, 9, 9}, Case{8, 0, 1e3, 3, 3, 1}));

// The per-stage iteration cap (SoftTaskSolver's stage 2): set_max_iterations holds for the next
// solves, and the full budget comes back when it is put back. Oracle: the QP's known solution.
TEST(LviSolverTest, IterationCapSetBetweenSolvesHoldsAndIsPutBack) {
  std::mt19937 rng(31);
  const KnownQp k = MakeKnownQp(rng, 30, 6, 1e2, 8, 8, 3);  // 16 active bounds from a cold start
  Settings s;
  s.time_cap_us = 0.0;  // the iteration cap alone: a preempted cold solve must not trip the CPU-time cap
  ActiveSetSolver dut(30, 6, 0, s);
  const int full = dut.settings().max_iterations;
  dut.set_max_iterations(1);
  EXPECT_EQ(dut.settings().max_iterations, 1);
  EXPECT_NE(dut.Solve(k.qp).status, Status::kSolved);  // one KKT solve cannot find 16 bounds
  dut.set_max_iterations(full);
  dut.Reset();
  const Info& info = dut.Solve(k.qp);
  EXPECT_EQ(info.status, Status::kSolved);
  EXPECT_LE((dut.x() - k.x).lpNorm<Eigen::Infinity>(), 1e-8 * (1.0 + k.x.lpNorm<Eigen::Infinity>()));
  EXPECT_THROW(dut.set_max_iterations(0), std::invalid_argument);
  LviSolver lvi(30, 6);
  EXPECT_THROW(lvi.set_max_iterations(-1), std::invalid_argument);
}

TEST(LviSolverTest, InfeasibleReturnsBestEffortInsideBox) {
  // x1 + x2 = 5 with both in [0, 1]: out of reach.
  QpProblem qp(2, 1);
  qp.W.setIdentity();
  qp.J << 1.0, 1.0;
  qp.d << 5.0;
  qp.xi_lower << 0.0, 0.0;
  qp.xi_upper << 1.0, 1.0;
  LviSolver dut(2, 1);
  const Info& info = dut.Solve(qp);
  EXPECT_EQ(info.status, Status::kInfeasible);
  EXPECT_TRUE(dut.x().allFinite());
  EXPECT_NEAR(dut.x()[0], 1.0, 1e-9);  // least squares on J x = d inside the box
  EXPECT_NEAR(dut.x()[1], 1.0, 1e-9);
  // y: the multipliers of the QP on the reachable target J x = 2 (x = (1, 1) there).
  QpProblem reach = qp;
  reach.d << 2.0;
  EXPECT_LE(LviResidual(reach, dut.x(), dut.y()), 1e-9);
}

TEST(LviSolverTest, InfeasibleSixJointTarget) {
  std::mt19937 rng(5);
  KnownQp k = MakeKnownQp(rng, 6, 3, 100.0, 0, 0, 0);
  k.qp.d *= 100.0;  // far out of reach of the box
  LviSolver dut(6, 3);
  const Info& info = dut.Solve(k.qp);
  EXPECT_EQ(info.status, Status::kInfeasible);
  for (int i = 0; i < 6; ++i) {
    EXPECT_GE(dut.x()[i], k.qp.xi_lower[i] - 1e-12);
    EXPECT_LE(dut.x()[i], k.qp.xi_upper[i] + 1e-12);
  }
  // Least squares: no box point does better (checked on random box points).
  const double best = (k.qp.J * dut.x() - k.qp.d).norm();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int t = 0; t < 2000; ++t) {
    Eigen::VectorXd z(6);
    for (int i = 0; i < 6; ++i)
      z[i] = k.qp.xi_lower[i] + u(rng) * (k.qp.xi_upper[i] - k.qp.xi_lower[i]);
    EXPECT_GE((k.qp.J * z - k.qp.d).norm(), best - 1e-6);
  }
}

// After an out-of-reach solve, phase 1 of the next starts on the bounds it ended on (hot
// phase 1). The same QP again is then at its phase-1 optimum from the first step: one phase-1
// step (no descent left, no bound to free) and one phase-0 KKT solve on the relaxed target,
// and the same answer as the first solve.
TEST(LviSolverTest, OutOfReachQpSolvedAgainTakesOnePhaseOneStep) {
  for (int seed = 5; seed < 25; ++seed) {
    std::mt19937 rng(seed);
    KnownQp k = MakeKnownQp(rng, 6, 3, 100.0, 0, 0, 0);
    k.qp.d *= 100.0;  // far out of reach of the box
    LviSolver dut(6, 3);
    ASSERT_EQ(dut.Solve(k.qp).status, Status::kInfeasible) << "seed " << seed;
    const Eigen::VectorXd x1 = dut.x();
    const Info& info = dut.Solve(k.qp);
    EXPECT_EQ(info.status, Status::kInfeasible) << "seed " << seed;
    EXPECT_EQ(info.phase, 1) << "seed " << seed;
    EXPECT_EQ(info.iterations, 2) << "seed " << seed;
    EXPECT_LE((dut.x() - x1).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + x1.cwiseAbs().maxCoeff()))
        << "seed " << seed;
  }
}

// A slowly moving out-of-reach sequence (the target turns, the box shifts): every warm (hot
// phase 1) answer is the box least-squares optimum a fresh solver finds from nothing, and the
// residuals it reports are its own point's against d, recomputed here from x and y.
TEST(LviSolverTest, OutOfReachSequenceMatchesColdSolvesAndReportsItsResidualsAgainstD) {
  std::mt19937 rng(7);
  KnownQp k = MakeKnownQp(rng, 6, 3, 100.0, 0, 0, 0);
  const Eigen::VectorXd d0 = 100.0 * k.qp.d, lo0 = k.qp.xi_lower, hi0 = k.qp.xi_upper;
  LviSolver warm(6, 3);
  int out_of_reach = 0;
  for (int t = 0; t < 200; ++t) {
    const double a = 1e-3 * t;
    QpProblem qp = k.qp;
    qp.d = d0 * std::cos(a);
    qp.d[0] += 100.0 * std::sin(a);
    qp.xi_lower = lo0.array() + 0.02 * std::sin(3.0 * a);
    qp.xi_upper = hi0.array() + 0.02 * std::sin(3.0 * a);
    const Info& info = warm.Solve(qp);
    LviSolver cold(6, 3);
    const Info& cinfo = cold.Solve(qp);
    ASSERT_EQ(info.status, cinfo.status) << "tick " << t;
    if (info.status != Status::kInfeasible) continue;
    ++out_of_reach;
    const Eigen::VectorXd& x = warm.x();
    EXPECT_LE((x - cold.x()).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + x.cwiseAbs().maxCoeff()))
        << "tick " << t;
    double primal = 0.0, dual = 0.0;
    const Eigen::VectorXd jx = qp.J * x, nu = qp.W * x + qp.b - qp.J.transpose() * warm.y();
    for (int i = 0; i < 6; ++i) {
      primal = std::max({primal, qp.xi_lower[i] - x[i], x[i] - qp.xi_upper[i]});
      dual = std::max(dual, std::abs(x[i] - std::clamp(x[i] - nu[i], qp.xi_lower[i], qp.xi_upper[i])));
    }
    for (int r = 0; r < 3; ++r) primal = std::max(primal, std::abs(jx[r] - qp.d[r]));
    EXPECT_GT(primal, 1.0) << "tick " << t;  // far out of reach
    EXPECT_NEAR(info.primal_residual, primal, 1e-12 * primal) << "tick " << t;
    EXPECT_NEAR(info.dual_residual, dual, 1e-12 * (1.0 + nu.cwiseAbs().maxCoeff())) << "tick " << t;
  }
  EXPECT_EQ(out_of_reach, 200);
}

TEST(LviSolverTest, InvertedBoxFixesMidpointAndReportsInfeasible) {
  QpProblem qp(3, 1);
  qp.W.setIdentity();
  qp.J << 1.0, 1.0, 1.0;
  qp.d << 1.0;
  qp.xi_lower << -1.0, 0.4, -1.0;
  qp.xi_upper << 1.0, 0.2, 1.0;  // joint 1 inverted
  LviSolver dut(3, 1);
  const Info& info = dut.Solve(qp);
  EXPECT_EQ(info.status, Status::kInfeasible);
  EXPECT_NEAR(dut.x()[1], 0.3, 1e-12);
  EXPECT_NEAR(dut.x()[0], 0.35, 1e-9);
  EXPECT_NEAR(dut.x()[2], 0.35, 1e-9);
}

TEST(LviSolverTest, NanOrInfIsInvalidInputWithoutIteration) {
  std::mt19937 rng(9);
  KnownQp k = MakeKnownQp(rng, 6, 3, 10.0, 1, 1, 0);
  LviSolver dut(6, 3);
  for (int which = 0; which < 5; ++which) {
    QpProblem qp = k.qp;
    const double bad = which % 2 ? std::numeric_limits<double>::quiet_NaN() : kInf;
    if (which == 0) qp.W(1, 2) = bad;
    if (which == 1) qp.b[3] = bad;
    if (which == 2) qp.J(0, 0) = bad;
    if (which == 3) qp.d[2] = bad;
    if (which == 4) qp.xi_lower[0] = std::numeric_limits<double>::quiet_NaN();
    const Info& info = dut.Solve(qp);
    EXPECT_EQ(info.status, Status::kInvalidInput) << which;
    EXPECT_EQ(info.iterations, 0);
    EXPECT_TRUE(dut.x().allFinite());
  }
  QpProblem wrong(5, 3);
  EXPECT_EQ(dut.Solve(wrong).status, Status::kInvalidInput);
  EXPECT_STREQ(ToString(Status::kInvalidInput), "invalid_input");
  EXPECT_STREQ(ToString(Status::kSolved), "solved");
}

TEST(LviSolverTest, InfiniteBoundsAreAllowed) {
  std::mt19937 rng(3);
  KnownQp k = MakeKnownQp(rng, 6, 3, 50.0, 0, 0, 0);
  k.qp.xi_lower.setConstant(-kInf);
  k.qp.xi_upper.setConstant(kInf);
  LviSolver dut(6, 3);
  EXPECT_EQ(dut.Solve(k.qp).status, Status::kSolved);
  EXPECT_LE((dut.x() - k.x).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(dut.info().iterations, 1);  // one KKT solve
}

// A moving QP (smoothly varying data), solved tick by tick.
QpProblem MovingQp(const KnownQp& base, double t) {
  QpProblem qp = base.qp;
  for (int i = 0; i < qp.n(); ++i) {
    qp.b[i] += 0.3 * std::sin(2.0 * t + i);
    qp.xi_lower[i] += 0.05 * std::sin(t + 0.5 * i);
    qp.xi_upper[i] += 0.05 * std::cos(t + 0.3 * i);
  }
  for (int k = 0; k < qp.m(); ++k) qp.d[k] += 0.2 * std::sin(1.5 * t + k);
  for (int j = 0; j < qp.n(); ++j) qp.J(0, j) += 0.1 * std::sin(t + j);
  return qp;
}

TEST(LviSolverTest, WarmStartReducesIterations) {
  std::mt19937 rng(42);
  KnownQp k = MakeKnownQp(rng, 12, 4, 1e3, 3, 3, 0);
  {
    Settings warm, cold;
    warm.max_iterations = cold.max_iterations = 2000000;
    warm.time_cap_us = cold.time_cap_us = 0.0;  // the projection runs are long: no cap
    cold.warm_start = false;
    LviSolver dw(12, 4, warm), dc(12, 4, cold);
    long iw = 0, ic = 0;
    for (int tick = 0; tick < 50; ++tick) {
      const QpProblem qp = MovingQp(k, 0.01 * tick);
      ASSERT_EQ(dw.Solve(qp).status, Status::kSolved);
      ASSERT_EQ(dc.Solve(qp).status, Status::kSolved);
      iw += dw.info().iterations;
      ic += dc.info().iterations;
      EXPECT_LE((dw.x() - dc.x()).cwiseAbs().maxCoeff(), 1e-6);
    }
    EXPECT_LT(iw, ic);
  }
}

TEST(LviSolverTest, DeterministicBitIdentical) {
  std::mt19937 rng(8);
  KnownQp k = MakeKnownQp(rng, 6, 3, 1e4, 2, 1, 1);
  LviSolver a(6, 3), b(6, 3);
  for (int tick = 0; tick < 20; ++tick) {
    const QpProblem qp = MovingQp(k, 0.02 * tick);
    a.Solve(qp);
    b.Solve(qp);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(a.x()[i], b.x()[i]);
  }
}

// The certificate LviSolver hands to ActiveSetSolver from its last Residual's sums
// (certificate(), r = 0) is Certify's on the same answer, bit for bit: Certify (certificate.cc)
// is the oracle. Every r = 0 hard class, cold and warm (one solver per size, QPs in a row).
TEST(LviSolverTest, CertificateFromResidualIsCertifyBitForBit) {
  auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  std::mt19937 rng(20);
  int given = 0, total = 0;
  for (const testing::HardClass c : testing::AllHardClasses()) {
    for (int k = 0; k < 150; ++k) {
      const testing::GeneratedQp g = testing::GenerateHardQp(c, rng);
      const int n = g.qp.n(), m = g.qp.m();
      InputGate gate(n, m, 0, true);
      const QpProblem* q = gate.Admit(g.qp);
      ASSERT_NE(q, nullptr);
      LviSolver s(n, m);
      for (int rep = 0; rep < 2; ++rep) {  // cold, then warm from its own answer
        s.SolveAdmitted(*q);
        ++total;
        const Certificate* have = s.certificate();
        if (have == nullptr) continue;
        ++given;
        const Certificate want = Certify(*q, s.x(), s.y(), Eigen::VectorXd(), 1e-9, 1e-9);
        const std::string where = std::string(testing::ToString(c)) + " #" + std::to_string(k);
        EXPECT_EQ(have->ok, want.ok) << where;
        EXPECT_TRUE(same(have->primal, want.primal)) << where;
        EXPECT_TRUE(same(have->dual, want.dual)) << where << " " << have->dual << " " << want.dual;
        EXPECT_TRUE(same(have->primal_tol, want.primal_tol)) << where;
        EXPECT_TRUE(same(have->dual_tol, want.dual_tol)) << where;
        EXPECT_TRUE(same(have->relative, want.relative)) << where;
        EXPECT_EQ(have->active_bounds, want.active_bounds) << where;
      }
    }
  }
  // Handed over on most answers (not for infeasible or inverted QPs, whose target or box is
  // not the QP's): the comparison is not vacuous.
  EXPECT_GT(given, total / 2) << given << " of " << total;
}

// SolveDoesNotAllocate lives in lvi_solver_alloc_test.cc: it needs the malloc counter.

// (The 94LVI projection and the network that LviSolver used to carry as second copies are
// ProjectionSolver / NetworkSolver now: pc_solver_test, lvi_network_test.)

TEST(LviSolverTest, XdotMatchesFiniteDifferenceAlongMovingQp) {
  // QP(t) with analytic derivatives; xdot from the sensitivity vs central differences of
  // independently solved QPs at t +- h.
  std::mt19937 rng(31);
  KnownQp k = MakeKnownQp(rng, 8, 3, 1e2, 2, 2, 0);
  auto at = [&](double t, QpProblem* qp, QpData* dqp) {
    *qp = k.qp;
    dqp->Resize(8, 3);
    for (int i = 0; i < 8; ++i) {
      qp->b[i] += 0.3 * std::sin(2.0 * t + i);
      dqp->b[i] = 0.6 * std::cos(2.0 * t + i);
      qp->xi_lower[i] += 0.05 * std::sin(t + 0.5 * i);
      dqp->xi_lower[i] = 0.05 * std::cos(t + 0.5 * i);
      qp->xi_upper[i] += 0.05 * std::cos(t + 0.3 * i);
      dqp->xi_upper[i] = -0.05 * std::sin(t + 0.3 * i);
      for (int j = 0; j < 8; ++j) {
        qp->W(i, j) += 0.1 * std::sin(t) * (i == j ? 1.0 : 0.0) * k.qp.W(i, i);
        dqp->W(i, j) = 0.1 * std::cos(t) * (i == j ? 1.0 : 0.0) * k.qp.W(i, i);
      }
    }
    for (int c = 0; c < 3; ++c) {
      qp->d[c] += 0.2 * std::sin(1.5 * t + c);
      dqp->d[c] = 0.3 * std::cos(1.5 * t + c);
      for (int j = 0; j < 8; ++j) {
        qp->J(c, j) += 0.1 * std::sin(t + j + c);
        dqp->J(c, j) = 0.1 * std::cos(t + j + c);
      }
    }
  };
  QpProblem qp, qp_p, qp_m;
  QpData dqp, dummy;
  int checked = 0;
  for (double t = 0.0; t < 3.0; t += 0.1) {
    at(t, &qp, &dqp);
    LviSolver dut(8, 3), plus(8, 3), minus(8, 3);
    ASSERT_EQ(dut.Solve(qp, dqp).status, Status::kSolved);
    const double h = 1e-6;
    at(t + h, &qp_p, &dummy);
    at(t - h, &qp_m, &dummy);
    plus.Solve(qp_p);
    minus.Solve(qp_m);
    if (plus.info().active_bounds != dut.info().active_bounds ||
        minus.info().active_bounds != dut.info().active_bounds)
      continue;  // active set switches inside [t-h, t+h]: one-sided
    const Eigen::VectorXd fd = (plus.x() - minus.x()) / (2.0 * h);
    EXPECT_LE((dut.xdot() - fd).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + fd.cwiseAbs().maxCoeff()))
        << "t = " << t;
    ++checked;
  }
  EXPECT_GT(checked, 20);
  // Solve(qp) alone gives no derivative.
  LviSolver dut(8, 3);
  dut.Solve(qp);
  EXPECT_EQ(dut.xdot().cwiseAbs().maxCoeff(), 0.0);
}

// JacobiScaling (qp_problem.h) skips the square root and division for W_ii = 1 (exactly:
// 1 / sqrt(1) = 1). Every D_i must still be the definition's 1 / sqrt(W_ii) bit for bit, in
// particular for the diagonals next to 1 (1 -+ one ulp, 1 -+ 1e-12), and D_i = 1 for W_ii = 0;
// R_k is the definition's too.
TEST(LviSolverTest, JacobiScalingIsItsDefinitionNextToUnitDiagonals) {
  const double one_up = std::nextafter(1.0, 2.0), one_down = std::nextafter(1.0, 0.0);
  const double diag[] = {1.0, one_up, one_down, 1.0 + 1e-12, 1.0 - 1e-12, 4.0, 0.0, 1e-8};
  const int n = 8, m = 2;
  QpProblem qp(n, m, 0);
  qp.W.setZero();
  for (int i = 0; i < n; ++i) qp.W(i, i) = diag[i];
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < n; ++j) qp.J(k, j) = 0.3 * (k + 1) + 0.1 * j - 0.4;
  double dscale[n], rscale[m];
  JacobiScaling(qp, true, dscale, rscale);
  for (int i = 0; i < n; ++i) {
    const double want = diag[i] > 0.0 ? 1.0 / std::sqrt(diag[i]) : 1.0;
    EXPECT_EQ(std::memcmp(&dscale[i], &want, sizeof want), 0) << "i " << i << ": " << dscale[i];
  }
  for (int k = 0; k < m; ++k) {
    double sum = 0.0;
    for (int j = 0; j < n; ++j) sum += (qp.J(k, j) * dscale[j]) * (qp.J(k, j) * dscale[j]);
    EXPECT_EQ(rscale[k], 1.0 / std::sqrt(sum)) << "k " << k;
  }
}

TEST(LviSolverTest, ConstructorRejectsBadSettings) {
  Settings s;
  s.tolerance = 0.0;
  EXPECT_THROW(LviSolver(6, 3, s), std::invalid_argument);
  EXPECT_THROW(LviSolver(0, 3), std::invalid_argument);
}

}  // namespace
}  // namespace lvi::qp
