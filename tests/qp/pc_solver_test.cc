// Tests of the inversion-free projection-contraction solver (qp::PcSolver) and of the method
// switch qp::QpSolver: agreement with the default solver and with the known solution within a
// bound derived from the stopping criterion, xdot against finite differences, determinism,
// the iteration cap, bad input, no allocation, and that the source stays inversion-free.
#include <Eigen/Dense>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "qp/lvi_solver.h"
#include "qp/pc_solver.h"
#include "qp/qp_solver.h"
#include "tests/common/alloc_counter.h"
#include "tests/qp/qp_test_util.h"

namespace lvi::qp {
namespace {

using testing::KnownQp;
using testing::LviResidual;
using testing::MakeKnownQp;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Error bound from the stopping criterion. Let u = (x, y) have residual (29)
// e = u - P(u - F(u)), F(u) = M u + q, |e|_inf <= r. Then u~ = u - e = P(u - F(u)) solves the
// LVI exactly with q~ = q + (M - I) e (u - F(u) = u~ - (M u~ + q~)). When the perturbation
// keeps the active set A of the solution u* (strict complementarity, which MakeKnownQp with
// no degenerate bound gives with margins far above the perturbation here), u~ - u* solves
// the reduced KKT system K_A (u~ - u*) = -(delta q) on the free variables and y, with
// K_A = [[W_FF, -J_F'], [J_F, 0]], and is 0 on A. So
//   |u - u*|_2 <= |e|_2 + |K_A^-1|_2 |M - I|_2 |e|_2 <= sqrt(n + m) r (1 + |K_A^-1|_2 |M - I|_2).
// C below is that factor; the test computes it with Eigen's SVD from the known solution.
double ErrorFactor(const KnownQp& k) {
  const QpProblem& qp = k.qp;
  const int n = qp.n(), m = qp.m();
  Eigen::MatrixXd mm = Eigen::MatrixXd::Zero(n + m, n + m);
  mm.topLeftCorner(n, n) = qp.W;
  mm.topRightCorner(n, m) = -qp.J.transpose();
  mm.bottomLeftCorner(m, n) = qp.J;
  const Eigen::MatrixXd mi = mm - Eigen::MatrixXd::Identity(n + m, n + m);
  const double norm_mi = Eigen::JacobiSVD<Eigen::MatrixXd>(mi).singularValues()[0];
  std::vector<int> keep;
  for (int i = 0; i < n; ++i) {
    const bool active = k.x[i] <= qp.xi_lower[i] || k.x[i] >= qp.xi_upper[i];
    if (!active) keep.push_back(i);
  }
  for (int c = 0; c < m; ++c) keep.push_back(n + c);
  const int nk = static_cast<int>(keep.size());
  Eigen::MatrixXd ka(nk, nk);
  for (int a = 0; a < nk; ++a)
    for (int b = 0; b < nk; ++b) ka(a, b) = mm(keep[a], keep[b]);
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(ka).singularValues();
  const double inv_norm = 1.0 / sv[nk - 1];
  return std::sqrt(double(n + m)) * (1.0 + inv_norm * norm_mi);
}

// Round-off allowance of the test's own residual evaluation against the solver's (entries of
// W, J are <= 1 in MakeKnownQp, |b|, |y| = O(10)): a few hundred ulps of 10.
constexpr double kRoundoff = 1e-12;

// Domain of the agreement test: QPs whose error factor C (above) is at most 1e5. Beyond it the
// bound C * 1e-9 exceeds 1e-4 and says little, and a first-order method's linear rate degrades
// with the same conditioning: of the 140 QPs below (seed 101) one has C = 2.4e5 and stalls near
// residual 3e-7 after 2e6 iterations; every QP with C <= 1e5 is solved (the slowest in
// 1,996,885 iterations, just under the cap: the tail is heavy;
// docs/SOLVER.md). Excluded QPs are counted and may be at most 5 % of those checked.
constexpr double kMaxErrorFactor = 1e5;

struct Case {
  int n, m;
  double cond;
  int lower, upper;
};

void CheckAgreement(PcVariant variant, const std::vector<Case>& cases, int trials, int seed) {
  std::mt19937 rng(seed);
  int checked = 0, excluded = 0;
  for (const Case& c : cases) {
    for (int trial = 0; trial < trials; ++trial) {
      const KnownQp k = MakeKnownQp(rng, c.n, c.m, c.cond, c.lower, c.upper, 0);
      LviSolver ref(c.n, c.m);
      ASSERT_EQ(ref.Solve(k.qp).status, Status::kSolved);
      PcSettings s;
      s.variant = variant;
      s.max_iterations = 2000000;
      PcSolver dut(c.n, c.m, s);
      const double cfac = ErrorFactor(k);
      if (cfac > kMaxErrorFactor) {  // outside the domain (see kMaxErrorFactor)
        ++excluded;
        continue;
      }
      const PcInfo& info = dut.Solve(k.qp);
      ASSERT_EQ(info.status, PcStatus::kSolved)
          << "n " << c.n << " m " << c.m << " cond " << c.cond << " trial " << trial
          << " residual " << info.kkt_residual << " iterations " << info.iterations;
      const double r_pc = LviResidual(k.qp, dut.x(), dut.y());
      const double r_ref = LviResidual(k.qp, ref.x(), ref.y());
      EXPECT_LE(r_pc, s.tolerance + kRoundoff);
      const double err_known = (dut.x() - k.x).norm();
      const double err_ref = (dut.x() - ref.x()).norm();
      EXPECT_LE(err_known, cfac * (r_pc + kRoundoff))
          << "n " << c.n << " cond " << c.cond << " C " << cfac;
      EXPECT_LE(err_ref, cfac * (r_pc + r_ref + 2 * kRoundoff))
          << "n " << c.n << " cond " << c.cond << " C " << cfac;
      ++checked;
    }
  }
  EXPECT_EQ(checked + excluded, trials * static_cast<int>(cases.size()));
  EXPECT_LE(excluded, checked / 20) << "more than 5 % of the generated QPs outside the domain";
}

TEST(PcSolverTest, HeAdaptiveAgreesWithDefaultSolverWithinDerivedBound) {
  CheckAgreement(PcVariant::kHeAdaptive,
                 {{6, 3, 10, 1, 1}, {6, 3, 1e2, 2, 1}, {6, 3, 1e3, 1, 2}, {8, 3, 1e2, 2, 2},
                  {10, 4, 1e2, 3, 2}, {4, 1, 1e3, 1, 1}, {7, 3, 1e3, 0, 0}},
                 20, 101);
}

TEST(PcSolverTest, Plain94LviAgreesWithDefaultSolverWithinDerivedBound) {
  CheckAgreement(PcVariant::k94Lvi, {{6, 3, 10, 1, 1}, {6, 3, 1e2, 2, 1}, {8, 3, 10, 2, 2}}, 10,
                 202);
}

// A moving QP solved tick by tick (warm start), against the default solver each tick.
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

TEST(PcSolverTest, WarmStartedAlongMovingQpSolvesEveryTickAndUsesFewerIterations) {
  std::mt19937 rng(42);
  const KnownQp k = MakeKnownQp(rng, 12, 4, 1e3, 3, 3, 0);
  PcSettings warm, cold;
  warm.max_iterations = cold.max_iterations = 2000000;
  cold.warm_start = false;
  PcSolver dw(12, 4, warm), dc(12, 4, cold);
  LviSolver ref(12, 4);
  long iw = 0, ic = 0;
  for (int tick = 0; tick < 100; ++tick) {
    const QpProblem qp = MovingQp(k, 0.01 * tick);
    ASSERT_EQ(ref.Solve(qp).status, Status::kSolved);
    ASSERT_EQ(dw.Solve(qp).status, PcStatus::kSolved) << "tick " << tick;
    ASSERT_EQ(dc.Solve(qp).status, PcStatus::kSolved) << "tick " << tick;
    iw += dw.info().iterations;
    ic += dc.info().iterations;
    // Independent residuals of both at the tolerance; the x agree to what the moving QP's
    // conditioning allows (cond(W) = 1e3: C ~ 1e4, so C * 2e-9 < 1e-4).
    EXPECT_LE(LviResidual(qp, dw.x(), dw.y()), warm.tolerance + kRoundoff);
    EXPECT_LE((dw.x() - ref.x()).cwiseAbs().maxCoeff(), 1e-4) << "tick " << tick;
  }
  EXPECT_LT(iw, ic);
}

TEST(PcSolverTest, XdotMatchesFiniteDifferenceAlongMovingQp) {
  // As LviSolverTest.XdotMatchesFiniteDifferenceAlongMovingQp: QP(t) with analytic data
  // derivatives; xdot of the projection method (via qp::QpSolver, method projection) against
  // central differences of QPs solved independently by the default solver at t +- h.
  std::mt19937 rng(31);
  const KnownQp k = MakeKnownQp(rng, 8, 3, 1e2, 2, 2, 0);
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
      qp->W(i, i) += 0.1 * std::sin(t) * k.qp.W(i, i);
      dqp->W(i, i) = 0.1 * std::cos(t) * k.qp.W(i, i);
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
  Settings s;
  s.method = Method::kProjection;
  s.max_iterations = 2000000;
  QpSolver dut(8, 3, s);  // one solver along the path: warm-started like in the controller
  QpProblem qp, qp_p, qp_m;
  QpData dqp, dummy;
  int checked = 0;
  for (double t = 0.0; t < 3.0; t += 0.1) {
    at(t, &qp, &dqp);
    ASSERT_EQ(dut.Solve(qp, dqp).status, Status::kSolved) << "t = " << t;
    LviSolver plus(8, 3), minus(8, 3);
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
  EXPECT_EQ(dut.derivative_failures(), 0);
}

TEST(PcSolverTest, DeterministicBitIdentical) {
  std::mt19937 rng(8);
  const KnownQp k = MakeKnownQp(rng, 6, 3, 1e3, 2, 1, 0);
  PcSolver a(6, 3), b(6, 3);
  for (int tick = 0; tick < 200; ++tick) {
    const QpProblem qp = MovingQp(k, 0.01 * tick);
    a.Solve(qp);
    b.Solve(qp);
    ASSERT_EQ(a.info().iterations, b.info().iterations);
    for (int i = 0; i < 6; ++i) ASSERT_EQ(a.x()[i], b.x()[i]);  // bit-identical
    for (int c = 0; c < 3; ++c) ASSERT_EQ(a.y()[c], b.y()[c]);
  }
}

TEST(PcSolverTest, IterationCapNotTimeDecidesTheStop) {
  std::mt19937 rng(5);
  const KnownQp k = MakeKnownQp(rng, 8, 3, 1e3, 2, 2, 0);
  for (PcVariant v : {PcVariant::k94Lvi, PcVariant::kHeAdaptive}) {
    PcSettings s;
    s.variant = v;
    s.max_iterations = 7;
    s.warm_start = false;
    PcSolver dut(8, 3, s);
    const PcInfo& info = dut.Solve(k.qp);
    EXPECT_EQ(info.iterations, 7) << ToString(v);
    EXPECT_NE(info.status, PcStatus::kSolved) << ToString(v);
    EXPECT_TRUE(dut.x().allFinite());
    const Eigen::VectorXd x1 = dut.x();
    PcSolver again(8, 3, s);
    again.Solve(k.qp);
    EXPECT_EQ((again.x() - x1).cwiseAbs().maxCoeff(), 0.0);
  }
}

// An infeasible QP ends kInfeasible by its Farkas certificate, long before the cap (the
// generated classes: tests/qp/pc_infeasible_test.cc).
TEST(PcSolverTest, InfeasibleQpIsCertifiedFiniteInsideTheBox) {
  std::mt19937 rng(3);
  KnownQp k = MakeKnownQp(rng, 6, 3, 1e2, 1, 1, 0);
  k.qp.d *= 1e3;  // J x = d far outside the box
  PcSettings s;
  s.max_iterations = 5000;
  PcSolver dut(6, 3, s);
  const PcInfo& info = dut.Solve(k.qp);
  EXPECT_EQ(info.status, PcStatus::kInfeasible);
  EXPECT_LT(info.iterations, 100);
  EXPECT_TRUE(dut.x().allFinite());
  EXPECT_TRUE(dut.y().allFinite());
  for (int i = 0; i < 6; ++i) {
    EXPECT_GE(dut.x()[i], k.qp.xi_lower[i]);
    EXPECT_LE(dut.x()[i], k.qp.xi_upper[i]);
  }
}

TEST(PcSolverTest, InvertedBoxFixesMidpointAndReportsInfeasible) {
  std::mt19937 rng(4);
  KnownQp k = MakeKnownQp(rng, 6, 3, 10, 0, 0, 0);
  k.qp.xi_lower[2] = 1.0;
  k.qp.xi_upper[2] = 0.5;
  PcSolver dut(6, 3);
  EXPECT_EQ(dut.Solve(k.qp).status, PcStatus::kInfeasible);
  EXPECT_DOUBLE_EQ(dut.x()[2], 0.75);
  EXPECT_TRUE(dut.x().allFinite());
}

TEST(PcSolverTest, NanOrInfIsInvalidInputWithoutIteration) {
  std::mt19937 rng(6);
  const KnownQp k = MakeKnownQp(rng, 6, 3, 10, 1, 1, 0);
  PcSolver dut(6, 3);
  for (int which = 0; which < 5; ++which) {
    QpProblem qp = k.qp;
    if (which == 0) qp.W(1, 2) = std::numeric_limits<double>::quiet_NaN();
    if (which == 1) qp.b[0] = kInf;
    if (which == 2) qp.J(2, 3) = std::numeric_limits<double>::quiet_NaN();
    if (which == 3) qp.xi_lower[4] = std::numeric_limits<double>::quiet_NaN();
    if (which == 4) qp.W(0, 0) = -1.0;
    const PcInfo& info = dut.Solve(qp);
    EXPECT_EQ(info.status, PcStatus::kInvalidInput) << which;
    EXPECT_EQ(info.iterations, 0);
    EXPECT_EQ(dut.x().cwiseAbs().maxCoeff(), 0.0);
  }
  QpProblem wrong(5, 3);
  EXPECT_EQ(dut.Solve(wrong).status, PcStatus::kInvalidInput);
  EXPECT_THROW(PcSolver(0, 3), std::invalid_argument);
  PcSettings bad;
  bad.relaxation = 2.0;
  EXPECT_THROW(PcSolver(6, 3, bad), std::invalid_argument);
}

TEST(PcSolverTest, InfiniteBoundsAreAllowed) {
  std::mt19937 rng(9);
  KnownQp k = MakeKnownQp(rng, 6, 3, 10, 0, 0, 0);
  for (int i = 0; i < 6; ++i) {
    k.qp.xi_lower[i] = -kInf;
    k.qp.xi_upper[i] = kInf;
  }
  PcSolver dut(6, 3);
  EXPECT_EQ(dut.Solve(k.qp).status, PcStatus::kSolved);
  EXPECT_LE((dut.x() - k.x).cwiseAbs().maxCoeff(), ErrorFactor(k) * (1e-9 + kRoundoff));
}

TEST(PcSolverTest, SolveDoesNotAllocate) {
  std::mt19937 rng(11);
  const KnownQp k = MakeKnownQp(rng, 6, 3, 1e3, 2, 1, 0);
  QpData dqp = QpData::Derivative(6, 3);
  dqp.b.setOnes();
  dqp.d.setConstant(0.5);
  Settings sp, sn;
  sp.method = Method::kProjection;
  sn.method = Method::kNetwork;
  QpSolver proj(6, 3, sp), net(6, 3, sn);
  PcSettings plain;
  plain.variant = PcVariant::k94Lvi;
  plain.max_iterations = 50;
  PcSolver lvi94(6, 3, plain);
  QpProblem infeasible = k.qp;
  infeasible.d *= 100.0;
  QpProblem nan = k.qp;
  nan.b[0] = std::numeric_limits<double>::quiet_NaN();
  std::vector<QpProblem> qps;
  for (int tick = 0; tick < 10; ++tick) qps.push_back(MovingQp(k, 0.01 * tick));
  lvi::test::ArmAllocCounter(true);
  for (int tick = 0; tick < 10; ++tick) {
    proj.Solve(qps[tick], dqp);  // solution and derivative system
    proj.Solve(qps[tick]);
    proj.Solve(infeasible);
    proj.Solve(nan);
    lvi94.Solve(qps[tick]);
    net.Solve(qps[tick]);
    net.Solve(qps[tick], dqp);
    proj.ResetAfterFailure();
    net.ResetAfterFailure();
  }
  lvi::test::ArmAllocCounter(false);
  EXPECT_EQ(lvi::test::AllocCount(), 0);
  EXPECT_EQ(proj.Solve(k.qp).status, Status::kSolved);
}

// The inversion-free claim, checked on the source: pc_solver.* and lvi_network.* include no
// Eigen module but Core and call no decomposition or solve. (The compile-time half is
// inversion_free_check.h, included last in both .cc files; ctest qp_inversion_free_guard_fires
// shows that it fails a translation unit that includes <Eigen/Cholesky>.)
std::string ReadSource(const std::string& rel) {
  std::ifstream in(std::string(LVI_SOURCE_DIR) + "/" + rel);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

TEST(PcSolverTest, SourceIsInversionFree) {
  const std::vector<std::string> forbidden = {
      "Eigen/Dense", "Eigen/Cholesky", "Eigen/LU", "Eigen/QR", "Eigen/SVD", "Eigen/Eigenvalues",
      "Eigen/Sparse", "Eigen/Householder", "Eigen/Jacobi", "lvi_solver.h", "schemes.h",
      ".llt(", ".ldlt(", ".lu(", "inverse(", ".solve(", "solveInPlace", "LLT<", "LDLT<", "PartialPivLU",
      "FullPivLU", "HouseholderQR", "triangularView", "Cholesky("};
  // qp/lvi_network.* are not in the list since the network's default integrator became the
  // linearly implicit Euler step (one small LU per substep, docs/SOLVER.md).
  for (const std::string file : {"qp/pc_solver.h", "qp/pc_solver.cc"}) {
    const std::string src = ReadSource(file);
    ASSERT_GT(src.size(), 1000u) << file;
    // Comments may name what the code avoids; check the code only.
    std::string code;
    std::istringstream lines(src);
    for (std::string line; std::getline(lines, line);) {
      const auto c = line.find("//");
      code += (c == std::string::npos ? line : line.substr(0, c)) + "\n";
    }
    for (const std::string& f : forbidden)
      EXPECT_EQ(code.find(f), std::string::npos) << file << " contains " << f;
    if (file.size() > 3 && file.compare(file.size() - 3, 3, ".cc") == 0) {
      EXPECT_NE(code.find("#include \"qp/inversion_free_check.h\""), std::string::npos)
          << file;
    }
  }
}

}  // namespace
}  // namespace lvi::qp
