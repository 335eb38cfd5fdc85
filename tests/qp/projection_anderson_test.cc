// The projection method's Anderson acceleration (PcSettings::anderson_memory, pc_solver.h) on
// badly conditioned QPs (cond(W) = 1e3-1e5, the range of W = H^2 on a 7-joint arm): the
// accelerated solve reaches the known solution, in far fewer iterations than the plain one.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "qp/pc_solver.h"
#include "tests/qp/qp_test_util.h"

namespace lvi::qp {
namespace {

using testing::KnownQp;
using testing::LviResidual;
using testing::MakeKnownQp;

// Equality-constrained QPs (no bound active, the box infinite): there the extragradient step
// is an affine map once beta has settled, and Anderson with memory >= n + m is as GMRES on
// it, i.e. exact in about n + m accelerated steps, whatever cond(W); the plain iteration's
// count grows with the conditioning. Every accelerated answer must be solved, with the
// residual (29) recomputed here within the tolerance, and x within 10 cond(W) n tolerance of
// the known solution (the residual-to-error factor of the LVI is O(cond) here).
TEST(ProjectionAndersonTest, IllConditionedEqualityQpsSolvedInAFifthOfThePlainIterations) {
  long plain_total = 0, acc_total = 0;
  PcSettings plain, acc;
  plain.anderson_memory = 0;
  plain.max_iterations = acc.max_iterations = 200000;
  ASSERT_GT(acc.anderson_memory, 0);  // the default is the accelerated method
  const double inf = std::numeric_limits<double>::infinity();
  for (const double cond : {1e3, 1e4, 1e5}) {
    std::mt19937 rng(static_cast<unsigned>(cond));
    for (int trial = 0; trial < 4; ++trial) {
      const int n = 7, m = 3;
      KnownQp k = MakeKnownQp(rng, n, m, cond, 0, 0, 0);
      k.qp.xi_lower.setConstant(-inf);
      k.qp.xi_upper.setConstant(inf);
      PcSolver sp(n, m, plain), sa(n, m, acc);
      ASSERT_EQ(sp.Solve(k.qp).status, Status::kSolved) << "plain, trial " << trial;
      ASSERT_EQ(sa.Solve(k.qp).status, Status::kSolved) << "accelerated, trial " << trial;
      EXPECT_LE(LviResidual(k.qp, sa.x(), sa.y()), acc.tolerance * (1.0 + 1e-6));
      EXPECT_LE((sa.x() - k.x).cwiseAbs().maxCoeff(), 10.0 * cond * n * acc.tolerance)
          << "cond " << cond << ", trial " << trial;
      plain_total += sp.info().iterations;
      acc_total += sa.info().iterations;
    }
  }
  // The plain count is measured here on the same QPs; the bound is the property (the
  // acceleration pays for its ~3x cost per iteration), not a pinned figure.
  EXPECT_LE(5 * acc_total, plain_total) << "accelerated " << acc_total << ", plain " << plain_total;
}

// The safeguard must let the GMRES-like points through: on an affine map of dimension
// N = n + m <= the memory, type-II Anderson reaches the fixed point within N + 1 steps in exact
// arithmetic (Walker & Ni 2011: it is GMRES there), whatever the conditioning. The bound asserted
// per solve, 5 (N + 1), is O(N) with a factor 5 for round-off and beta settling in the first
// steps (measured worst 31 of 55 for m = 3, 51 of 70 for m = 6). A safeguard that rejects most
// accelerated points (the previous rule, each accepted point below 0.9 x the last accepted
// residual: ~9 of 10 rejected on the Panda's MTN tail, n = 7, m = 6) runs the plain step in
// between: 72-103 for m = 3 and up to 386 for m = 6 on these QPs, red. Shapes of the
// controller's QPs: n = 7, m = 3 and 6.
TEST(ProjectionAndersonTest, EqualityQpsSolvedWithinFiveTimesGmresFiniteTermination) {
  const PcSettings acc;
  ASSERT_GE(acc.anderson_memory, 7 + 6);  // the property needs memory >= N
  const double inf = std::numeric_limits<double>::infinity();
  int worst = 0, solves = 0;
  for (const int m : {3, 6}) {
    for (const double cond : {1e1, 1e2, 1e3}) {
      std::mt19937 rng(static_cast<unsigned>(cond) + 17u * static_cast<unsigned>(m));
      for (int trial = 0; trial < 8; ++trial) {
        const int n = 7;
        KnownQp k = MakeKnownQp(rng, n, m, cond, 0, 0, 0);
        k.qp.xi_lower.setConstant(-inf);
        k.qp.xi_upper.setConstant(inf);
        PcSolver sa(n, m, acc);
        ASSERT_EQ(sa.Solve(k.qp).status, Status::kSolved) << "m " << m << ", trial " << trial;
        EXPECT_LE(LviResidual(k.qp, sa.x(), sa.y()), acc.tolerance * (1.0 + 1e-6));
        const int it = sa.info().iterations;
        EXPECT_LE(it, 5 * (n + m + 1)) << "m " << m << ", cond " << cond << ", trial " << trial;
        worst = std::max(worst, it);
        ++solves;
      }
    }
  }
  RecordProperty("worst_iterations", worst);
  EXPECT_EQ(solves, 48);
}

TEST(ProjectionAndersonTest, MemoryOutOfRangeIsRejected) {
  PcSettings s;
  s.anderson_memory = -1;
  EXPECT_THROW(PcSolver(4, 2, s), std::invalid_argument);
  s.anderson_memory = kMaxAndersonMemory + 1;
  EXPECT_THROW(PcSolver(4, 2, s), std::invalid_argument);
}

}  // namespace
}  // namespace lvi::qp
