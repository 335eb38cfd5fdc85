// Property test of the library's "solved" (issue 20): thousands of seeded QPs of every hard
// class (tests/qp/qp_generators.h: the r = 0 classes, and the semidefinite / absent-limit /
// row classes), each answer of ActiveSetSolver judged by tests/qp/qp_judge.h, which shares no
// code with the solver or its certificate: the KKT conditions recomputed in long double with
// limits at +-1e20 absent, the enumerated active-set minimum for small n + r, and what the
// class is by construction (infeasible, unbounded). A "solved" that the judge rejects, a
// feasible bounded QP called infeasible, or an infeasible / unbounded one called solved, is
// a failure.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "qp/active_set_solver.h"
#include "qp/projection_solver.h"
#include "tests/qp/qp_generators.h"
#include "tests/qp/qp_judge.h"

namespace lvi::qp {
namespace {

using testing::GeneratedQp;

// The judge's tolerance: 100x the solver's default (1e-9 abs + rel), so a rejection is a wrong
// answer, not a rounding difference between two residual formulas.
constexpr long double kJudgeEps = 1e-7L;

struct Tally {
  int total = 0, solved = 0, wrong_solved = 0, not_solved_feasible = 0, wrong_infeasible = 0;
  int unbounded_found = 0, infeasible_found = 0, enumerated = 0;
  std::string first_wrong;
};

void JudgeOne(const GeneratedQp& g, const Solver& s, const char* cls, int index, Tally* t) {
  const Info& info = s.info();
  ++t->total;
  const auto wrong = [&](const char* why) {
    ++t->wrong_solved;
    if (t->first_wrong.empty())
      t->first_wrong = std::string(cls) + " #" + std::to_string(index) + ": " + why + " (status " +
                       ToString(info.status) + ")";
  };
  if (info.status == Status::kSolved) {
    ++t->solved;
    if (!g.feasible) return wrong("solved, but the QP has no feasible point");
    if (!g.bounded) return wrong("solved, but the QP is unbounded below");
    const testing::Verdict v = testing::Judge(g.qp, s.x(), s.y(), s.lambda(), kJudgeEps);
    if (!v.optimal) return wrong("solved, but the long-double KKT check fails");
    // (Not for cond(J) >= 1e4: there a candidate 1e-9 from feasible can undercut the
    // minimum by more than the comparison's tolerance; the KKT judge above decides those.)
    if (g.qp.n() + g.qp.r() <= 6 && g.cond_j < 1e4) {
      ++t->enumerated;
      const testing::Enumerated e = testing::EnumerateMinimum(g.qp);
      const double f = testing::QpObjective(g.qp, s.x());
      if (e.any_feasible && f > e.objective + 1e-6 * (1.0 + std::abs(e.objective)))
        return wrong("solved, but the enumerated minimum is lower");
    }
    return;
  }
  if (info.status == Status::kUnbounded) {
    ++t->unbounded_found;
    if (g.bounded) wrong("unbounded, but the QP is bounded below");
    return;
  }
  if (info.status == Status::kInfeasible) ++t->infeasible_found;
  if (info.status == Status::kInfeasible && g.feasible) {
    ++t->wrong_infeasible;
    if (t->first_wrong.empty())
      t->first_wrong = std::string(cls) + " #" + std::to_string(index) + ": infeasible, but feasible";
    return;
  }
  if (g.feasible && g.bounded) ++t->not_solved_feasible;
}

void Report(const char* what, const Tally& t) {
  std::printf("%-18s %5d QPs  %5d solved  %d wrong solved  %d feasible not solved  %d wrong "
              "infeasible  %d unbounded  (%d enumerated)\n",
              what, t.total, t.solved, t.wrong_solved, t.not_solved_feasible, t.wrong_infeasible,
              t.unbounded_found, t.enumerated);
}

// Rows classes: the issue's semidefinite, absent-limit, duplicate and infeasible rows.
TEST(QpPropertyTest, ActiveSetSolvedIsAlwaysRightOnRowClasses) {
  std::mt19937 rng(20);
  for (testing::RowClass c : testing::AllRowClasses()) {
    Tally t;
    for (int i = 0; i < 300; ++i) {
      const GeneratedQp g = testing::GenerateRowClassQp(c, rng);
      Settings s;
      s.time_cap_us = 0.0;  // deterministic: no CPU-time cap in a test
      ActiveSetSolver dut(g.qp.n(), g.qp.m(), g.qp.r(), s);
      dut.Solve(g.qp);
      JudgeOne(g, dut, ToString(c), i, &t);
    }
    Report(ToString(c), t);
    EXPECT_EQ(t.wrong_solved, 0) << ToString(c) << ": " << t.first_wrong;
    EXPECT_EQ(t.wrong_infeasible, 0) << ToString(c) << ": " << t.first_wrong;
    // A convex QP with a minimiser is solved (semidefinite W included), within 1% here.
    EXPECT_LE(t.not_solved_feasible, t.total / 100) << ToString(c);
    if (c == testing::RowClass::kUnbounded) {
      EXPECT_GE(t.unbounded_found, t.total * 9 / 10);
    }
    if (c == testing::RowClass::kInfeasibleRows) {
      EXPECT_EQ(t.infeasible_found, t.total);
    }
    if (c == testing::RowClass::kSemidefinite || c == testing::RowClass::kNullSpacePd) {
      EXPECT_GE(t.solved, t.total * 99 / 100);
    }
  }
}

// The r = 0 hard classes (random, rank-deficient, ill-conditioned, degenerate, edge of reach,
// infeasible), cold and as a warm-started sequence, with a third of the box bounds moved to
// +-1e20 (absent) in every other QP.
TEST(QpPropertyTest, ActiveSetSolvedIsAlwaysRightOnHardClasses) {
  std::mt19937 rng(2020);
  for (testing::HardClass c : testing::AllHardClasses()) {
    if (c == testing::HardClass::kInverted) continue;  // bad input for the library (below)
    Tally t;
    Settings s;
    s.time_cap_us = 0.0;
    for (int i = 0; i < 300; ++i) {
      GeneratedQp g = testing::GenerateHardQp(c, rng);
      if (i % 2 == 1 && c != testing::HardClass::kInfeasible && c != testing::HardClass::kEdgeOfReach &&
          c != testing::HardClass::kDegenerate) {
        for (int k = 0; k < g.qp.n(); k += 3) {
          g.qp.xi_lower[k] = -1e20;
          if (k % 2 == 0) g.qp.xi_upper[k] = 1e25;
        }
      }
      ActiveSetSolver dut(g.qp.n(), g.qp.m(), 0, s);
      dut.Solve(g.qp);
      JudgeOne(g, dut, ToString(c), i, &t);
    }
    Report(ToString(c), t);
    EXPECT_EQ(t.wrong_solved, 0) << ToString(c) << ": " << t.first_wrong;
    EXPECT_EQ(t.wrong_infeasible, 0) << ToString(c) << ": " << t.first_wrong;
    if (c == testing::HardClass::kInfeasible) {
      EXPECT_EQ(t.infeasible_found, t.total);
    }
  }
}

// The projection method's "solved" passes the same judge (it may stop unsolved: its cap).
TEST(QpPropertyTest, ProjectionSolvedIsAlwaysRight) {
  std::mt19937 rng(30);
  Tally t;
  for (testing::RowClass c : testing::AllRowClasses()) {
    for (int i = 0; i < 40; ++i) {
      const GeneratedQp g = testing::GenerateRowClassQp(c, rng);
      ProjectionSettings s;
      s.max_iterations = 3000;
      ProjectionSolver dut(g.qp.n(), g.qp.m(), g.qp.r(), s);
      dut.Solve(g.qp);
      JudgeOne(g, dut, ToString(c), i, &t);
    }
  }
  Report("projection", t);
  EXPECT_EQ(t.wrong_solved, 0) << t.first_wrong;
  EXPECT_GT(t.solved, 0);  // it did solve some (the check was exercised)
}

// Bad input: a lower limit above its upper one, a limit at +1e20 on the lower side, NaN.
TEST(QpPropertyTest, BadLimitsAreInvalidInputNeverNaN) {
  std::mt19937 rng(40);
  for (int i = 0; i < 50; ++i) {
    GeneratedQp g = testing::GenerateRowClassQp(testing::RowClass::kOneSidedRows, rng);
    QpProblem bad = g.qp;
    switch (i % 4) {
      case 0: bad.xi_lower[0] = bad.xi_upper[0] + 0.1; break;
      case 1: bad.a_lower[0] = 1.0, bad.a_upper[0] = 0.5; break;
      case 2: bad.xi_lower[1] = 1e20; break;
      case 3: bad.W(0, 0) = std::nan(""); break;
    }
    ActiveSetSolver dut(bad.n(), bad.m(), bad.r());
    EXPECT_EQ(dut.Solve(bad).status, Status::kInvalidInput) << i;
    EXPECT_TRUE(dut.x().allFinite() && dut.y().allFinite() && dut.lambda().allFinite());
  }
}

// Bad input in every array and every position: NaN, +inf and -inf in W, b, J, d and A are each
// kInvalidInput (the gate's finiteness check covers every entry, not only the diagonal).
TEST(QpPropertyTest, EveryNonFiniteEntryIsInvalidInput) {
  std::mt19937 rng(41);
  const GeneratedQp g = testing::GenerateRowClassQp(testing::RowClass::kOneSidedRows, rng);
  ActiveSetSolver dut(g.qp.n(), g.qp.m(), g.qp.r());
  ASSERT_NE(dut.Solve(g.qp).status, Status::kInvalidInput);  // the clean QP is admitted
  const double kBad[] = {std::nan(""), INFINITY, -INFINITY};
  int tried = 0;
  for (int array = 0; array < 5; ++array) {
    QpProblem bad = g.qp;
    double* data[] = {bad.W.data(), bad.b.data(), bad.J.data(), bad.d.data(), bad.A.data()};
    const Eigen::Index size[] = {bad.W.size(), bad.b.size(), bad.J.size(), bad.d.size(),
                                 bad.A.size()};
    for (Eigen::Index e = 0; e < size[array]; ++e) {
      for (double v : kBad) {
        const double keep = data[array][e];
        data[array][e] = v;
        EXPECT_EQ(dut.Solve(bad).status, Status::kInvalidInput) << "array " << array << " entry " << e;
        EXPECT_TRUE(dut.x().allFinite() && dut.y().allFinite() && dut.lambda().allFinite());
        data[array][e] = keep;
        ++tried;
      }
    }
  }
  EXPECT_GT(tried, 30);
}

// The unbounded class (by construction: v in null(J), W v = 0, b'v < 0, the box open along
// v) of `lvi_qp_bench --generate --seed-chunk 1`, its first 800 QPs: every one ends
// `unbounded`. Among them #56, #83, #383, #455, #607, #674, #715 and #770, whose failed first
// solve leaves x ~1e16 out along v, where no proximal step can be told from round-off (they
// ended max_iterations before the proximal loop restarted from near 0).
TEST(QpPropertyTest, UnboundedClassEndsUnboundedFromAFarFirstSolve) {
  std::mt19937 rng(4046 + static_cast<int>(testing::RowClass::kUnbounded) + 7919 * 1);
  int unbounded = 0, far_first = 0;
  std::string first_other;
  for (int i = 0; i < 800; ++i) {
    const GeneratedQp g = testing::GenerateRowClassQp(testing::RowClass::kUnbounded, rng);
    ASSERT_FALSE(g.bounded);
    Settings s;
    s.time_cap_us = 0.0;
    ActiveSetSolver dut(g.qp.n(), g.qp.m(), 0, s);
    const Info& info = dut.Solve(g.qp);
    unbounded += info.status == Status::kUnbounded;
    if (info.status != Status::kUnbounded && first_other.empty())
      first_other = "#" + std::to_string(i) + " " + ToString(info.status);
    // The far first solve, seen independently: the same QP solved without the proximal loop.
    Settings no_prox = s;
    no_prox.proximal_max_iterations = 0;
    ActiveSetSolver first(g.qp.n(), g.qp.m(), 0, no_prox);
    first.Solve(g.qp);
    far_first += first.x().cwiseAbs().maxCoeff() > 1e12;
  }
  EXPECT_EQ(unbounded, 800) << "first not unbounded: " << first_other;
  EXPECT_GE(far_first, 8);  // the case this test is about is in the sample
}

// A bounded QP whose curvature on null(J) is small (5e-6, which the ray test's |W v| <= 1e-5
// cannot tell from zero): W = diag(1, 5e-6, 0), J = [0 0 1], b = (0, -1, 0), d = 1, no box.
// The minimiser is x = (0, 1 / 5e-6, 1) = (0, 2e5, 1) by hand (W x + b = J'y, y = 0). The
// proximal loop's steps along e2 shrink by rho / (rho + mu) = 1/6: bounded, not `unbounded`.
TEST(QpPropertyTest, SmallCurvatureOnNullSpaceIsNotUnbounded) {
  QpProblem qp(3, 1);
  qp.W.diagonal() << 1.0, 5e-6, 0.0;
  qp.b << 0.0, -1.0, 0.0;
  qp.J << 0.0, 0.0, 1.0;
  qp.d << 1.0;
  qp.xi_lower.setConstant(-1e20);
  qp.xi_upper.setConstant(1e20);
  ActiveSetSolver dut(3, 1);
  const Info& info = dut.Solve(qp);
  EXPECT_EQ(info.status, Status::kSolved) << ToString(info.status);
  EXPECT_NEAR(dut.x()[0], 0.0, 1e-6);
  EXPECT_NEAR(dut.x()[1], 2e5, 2e5 * 1e-6);
  EXPECT_NEAR(dut.x()[2], 1.0, 1e-9);
  // The same QP with the curvature removed (W = diag(1, 0, 0)) is unbounded along e2.
  qp.W(1, 1) = 0.0;
  dut.Reset();
  EXPECT_EQ(dut.Solve(qp).status, Status::kUnbounded);
}

}  // namespace
}  // namespace lvi::qp
