// The projection method's infeasibility test (PcSolver: a Farkas certificate from its own
// iterates, docs/SOLVER.md "Projection: infeasible ticks"), on the generated hard QPs of
// tests/qp/qp_generators.h, whose feasibility is known by construction (independent oracle):
//   - every `infeasible` QP (d beyond the reachable set by 1e-6..1 relative) ends kInfeasible,
//     within 2000 iterations (the cap is 10000), x inside the box and finite, y = 0;
//   - no feasible QP of the hard classes (random, rank_deficient, ill_conditioned, degenerate,
//     edge_of_reach: a few hundred each, cold and warm) is ever reported kInfeasible.
#include <algorithm>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "qp/pc_solver.h"
#include "tests/qp/qp_generators.h"

namespace lvi::qp {
namespace {

using testing::GenerateHardQp;
using testing::HardClass;

constexpr int kCap = 10000;  // PcSettings' default max_iterations
// The stated bound: 2000 iterations, ~180 us at lvi_pc_bench's ~90 ns per iteration (n = 6),
// inside the 200 us a tick may take.
constexpr int kBound = 2000;

TEST(PcInfeasibleTest, InfeasibleQpsEndInfeasibleBeforeTheCap) {
  std::mt19937 rng(20);
  int worst = 0;
  long total = 0;
  const int count = 300;
  for (int t = 0; t < count; ++t) {
    const testing::GeneratedQp g = GenerateHardQp(HardClass::kInfeasible, rng);
    ASSERT_FALSE(g.feasible);
    const int n = g.qp.n(), m = g.qp.m();
    PcSolver dut(n, m);
    const PcInfo& info = dut.Solve(g.qp);
    EXPECT_EQ(info.status, PcStatus::kInfeasible) << "QP " << t << " n " << n << " m " << m;
    EXPECT_LE(info.iterations, kBound) << "QP " << t;
    EXPECT_LT(info.iterations, kCap);
    EXPECT_TRUE(dut.x().allFinite());
    EXPECT_EQ(dut.y().cwiseAbs().maxCoeff(), 0.0);
    for (int i = 0; i < n; ++i) {
      EXPECT_GE(dut.x()[i], g.qp.xi_lower[i]);
      EXPECT_LE(dut.x()[i], g.qp.xi_upper[i]);
    }
    worst = std::max(worst, info.iterations);
    total += info.iterations;
  }
  RecordProperty("max_iterations", worst);
  RecordProperty("mean_iterations", std::to_string(static_cast<double>(total) / count));
  std::printf("infeasible QPs: max %d, mean %.1f iterations to the certificate\n", worst,
              static_cast<double>(total) / count);
}

TEST(PcInfeasibleTest, FeasibleHardQpsAreNeverReportedInfeasible) {
  std::mt19937 rng(21);
  PcSettings s;
  s.max_iterations = 3000;  // the claim is about the status, not convergence
  for (const HardClass c : {HardClass::kRandom, HardClass::kRankDeficient,
                            HardClass::kIllConditioned, HardClass::kDegenerate,
                            HardClass::kEdgeOfReach}) {
    int flagged = 0;
    for (int t = 0; t < 150; ++t) {
      const testing::GeneratedQp g = GenerateHardQp(c, rng);
      ASSERT_TRUE(g.feasible);
      PcSolver dut(g.qp.n(), g.qp.m(), s);
      flagged += dut.Solve(g.qp).status == PcStatus::kInfeasible;
      // Warm: a second, perturbed solve from the first one's state.
      QpProblem q2 = g.qp;
      q2.b *= 1.1;
      flagged += dut.Solve(q2).status == PcStatus::kInfeasible;
    }
    EXPECT_EQ(flagged, 0) << testing::ToString(c);
  }
}

// After a certified infeasible tick the warm start does not carry the diverging dual: the
// next (feasible) QP is solved.
TEST(PcInfeasibleTest, FeasibleTickAfterAnInfeasibleOneIsSolved) {
  std::mt19937 rng(22);
  const testing::GeneratedQp bad = GenerateHardQp(HardClass::kInfeasible, rng, 6, 3);
  QpProblem good = bad.qp;
  // d = J x0 with x0 the box midpoint: feasible.
  const Eigen::VectorXd mid = 0.5 * (good.xi_lower + good.xi_upper);
  good.d = good.J * mid;
  PcSolver dut(6, 3);
  EXPECT_EQ(dut.Solve(bad.qp).status, PcStatus::kInfeasible);
  EXPECT_EQ(dut.Solve(good).status, PcStatus::kSolved);
}

// Consecutive infeasible ticks (a torque or obstacle row out of reach for a while): the
// objective moves (b changes every tick) but J, d and the box, which alone decide
// feasibility, stay, so every tick is infeasible by construction (the generator's oracle).
// After the first certified tick the next one starts its least-squares refinement from the
// last tick's point at the first certificate test (iteration kFarkasPeriod - 1 = 3): the
// stated bound is that every later tick ends kInfeasible within 4 iterations, against a
// cold tick's mean 21 and max 195 (InfeasibleQpsEndInfeasibleBeforeTheCap prints them).
TEST(PcInfeasibleTest, InfeasibleTicksAfterAnInfeasibleOneAreCertifiedAtTheFirstTest) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int worst = 0, ticks = 0;
  for (int t = 0; t < 200; ++t) {
    const testing::GeneratedQp g = GenerateHardQp(HardClass::kInfeasible, rng);
    ASSERT_FALSE(g.feasible);
    QpProblem q = g.qp;
    PcSolver dut(q.n(), q.m());
    ASSERT_EQ(dut.Solve(q).status, PcStatus::kInfeasible) << "QP " << t;
    for (int k = 1; k <= 5; ++k) {
      for (int i = 0; i < q.n(); ++i) q.b[i] += 0.05 * u(rng) * (1.0 + std::abs(q.b[i]));
      const PcInfo& info = dut.Solve(q);
      EXPECT_EQ(info.status, PcStatus::kInfeasible) << "QP " << t << ", tick " << k;
      EXPECT_LE(info.iterations, 4) << "QP " << t << ", tick " << k;
      EXPECT_EQ(dut.y().cwiseAbs().maxCoeff(), 0.0);
      worst = std::max(worst, info.iterations);
      ++ticks;
    }
  }
  RecordProperty("max_iterations", worst);
  EXPECT_EQ(ticks, 1000);
}

}  // namespace
}  // namespace lvi::qp
