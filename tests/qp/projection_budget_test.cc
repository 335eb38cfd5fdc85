// The projection method's per-tick iteration budget in the soft task
// (SoftTaskSettings::projection_max_iterations and projection_stall_window, docs/SOLVER.md
// "Projection: the per-tick budget"):
//   * a tick is capped exactly when the uncapped projection iteration needs more than the budget
//     or stalls before it (oracle: separate PcSolvers without the stall rule on the same QP, same
//     cold start: the uncapped one, and one capped at k for every k, whose residuals the test
//     judges by the rule as stated, re-implemented here);
//   * a stalled solve stops at the first iteration the stated rule names, at the same point as
//     the iteration capped there;
//   * a capped (feasible) tick is solved by the active-set method, not relaxed, and its x agrees
//     with a separate active-set solver's optimum of the same QP (two certified answers, KKT
//     residual <= 1e-9, of one strictly convex QP of this class: within 1e-6 (1 + |x*|));
//   * the tick after a capped one starts from that answer (Solver::WarmStart) and is solved by the
//     projection within the budget;
//   * a capped tick, and a solve stopped by the stall rule, do not allocate.
// Generated QPs of the controller's shape (n = 7, m = 3), fixed seeds.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "qp/active_set_solver.h"
#include "qp/pc_solver.h"
#include "qp/projection_solver.h"
#include "qp/soft_task.h"
#include "tests/common/alloc_counter.h"
#include "tests/qp/qp_generators.h"

namespace lvi::qp {
namespace {

constexpr int kN = 7;
constexpr int kM = 3;

Settings ProjectionMethod() {
  Settings s;
  s.method = Method::kProjection;
  return s;
}

// The stall rule as docs/SOLVER.md states it, on the residuals r[k - 1] after iteration k = 1,
// 2, ...: the first k >= max(window, 20) with r[k - 1] > 1e-6 (unusable) and the last `window`
// residuals within a spread of 2 % (max <= 1.02 min); 0 if none. *near: some k had a spread
// within 1e-9 of the threshold (rounding could decide it).
int FirstStall(const std::vector<double>& r, int window, bool* near) {
  *near = false;
  for (int k = std::max(window, 20); k <= static_cast<int>(r.size()); ++k) {
    if (!(r[k - 1] > 1e-6)) continue;
    double lo = r[k - 1], hi = r[k - 1];
    for (int j = k - window; j < k; ++j) {
      lo = std::min(lo, r[j]);
      hi = std::max(hi, r[j]);
    }
    if (std::abs(hi / lo - 1.02) < 1e-9) *near = true;
    if (hi <= 1.02 * lo) return k;
  }
  return 0;
}

// Residual (29) after each of the first `iterations` iterations of the projection method from
// a cold start, stall rule off: the k-th from a solver capped at k (the same arithmetic as the
// first k iterations of any longer solve). x_at: the iterate capped at `at` (if > 0).
std::vector<double> ResidualsPerIteration(const QpProblem& qp, int iterations, int at,
                                          Eigen::VectorXd* x_at) {
  std::vector<double> r;
  for (int k = 1; k <= iterations; ++k) {
    PcSettings s;
    s.max_iterations = k;
    PcSolver pc(kN, kM, s);
    const Info& i = pc.Solve(qp);
    if (i.iterations != k) break;  // converged (or certified) before k
    r.push_back(i.kkt_residual);
    if (k == at) *x_at = pc.x();
  }
  return r;
}

TEST(ProjectionBudget, CappedExactlyWhenTheIterationNeedsMoreOrStallsAndAnswerIsTheOptimum) {
  const int budget = SoftTaskSettings().projection_max_iterations;
  const int window = SoftTaskSettings().projection_stall_window;
  ASSERT_GT(budget, 0);
  ASSERT_GT(window, 0);
  std::mt19937 rng(20261225);
  int hard = 0, easy = 0, far_capped = 0, stalls = 0, checked_stops = 0;
  for (int trial = 0; trial < 400 && hard < 12; ++trial) {
    testing::GeneratedQp g = testing::GenerateHardQp(testing::HardClass::kRandom, rng, kN, kM);
    // Oracle for "needs more than the budget": the uncapped iteration from the same cold start.
    ProjectionSolver uncapped(kN, kM, 0, ProjectionSolver::Settings());
    const Info& iu = uncapped.Solve(g.qp);
    if (iu.status != Status::kSolved) continue;  // only QPs the projection does solve
    // Oracle for "stalls before": the stated rule on the residual of every iteration.
    bool near = false;
    const std::vector<double> r =
        ResidualsPerIteration(g.qp, std::min(iu.iterations, budget), 0, nullptr);
    const int stall = FirstStall(r, window, &near);
    if (near) continue;  // rounding could decide this one
    SoftTaskSolver soft(kN, kM, ProjectionMethod());
    const SoftTaskInfo& is = soft.Solve(g.qp);
    const bool needs_more = iu.iterations > budget || stall > 0;
    stalls += stall > 0;
    EXPECT_EQ(is.capped, needs_more) << "trial " << trial << ": uncapped " << iu.iterations
                                     << ", stall rule at " << stall;
    if (stall > 0) {
      // The stalled solve itself (rule on, cap 10 000) stops at that iteration, at the point of
      // the iteration capped there.
      PcSettings on;
      on.stall_window = window;
      PcSolver pc(kN, kM, on);
      lvi::test::ArmAllocCounter(true);  // the stall rule's bookkeeping does not allocate
      const Info& ip = pc.Solve(g.qp);
      lvi::test::ArmAllocCounter(false);
      EXPECT_EQ(lvi::test::AllocCount(), 0) << "trial " << trial;
      Eigen::VectorXd x_at;
      ResidualsPerIteration(g.qp, stall, stall, &x_at);
      EXPECT_TRUE(pc.stalled()) << "trial " << trial;
      EXPECT_EQ(ip.iterations, stall) << "trial " << trial;
      EXPECT_EQ(ip.status, Status::kMaxIterations) << "trial " << trial;
      ASSERT_EQ(x_at.size(), kN);
      EXPECT_EQ((pc.x() - x_at).lpNorm<Eigen::Infinity>(), 0.0) << "trial " << trial;
      ++checked_stops;
    }
    if (!needs_more) {
      ++easy;
      continue;
    }
    ++hard;
    EXPECT_FALSE(is.relaxed);  // feasible: solved exactly by the active-set method
    EXPECT_TRUE(is.usable);
    EXPECT_STREQ(is.status_name, kCappedName);
    ActiveSetSolver exact(kN, kM, 0, Settings());
    ASSERT_EQ(exact.Solve(g.qp).status, Status::kSolved);
    const double scale = 1.0 + exact.x().lpNorm<Eigen::Infinity>();
    EXPECT_LE((soft.x() - exact.x()).lpNorm<Eigen::Infinity>(), 1e-6 * scale) << "trial " << trial;
    // Next tick: the QP moved a little; it starts from the capped tick's answer.
    QpProblem next = g.qp;
    next.b *= 1.0 + 1e-4;
    const SoftTaskInfo& in = soft.Solve(next);
    EXPECT_FALSE(in.capped) << "trial " << trial;
    EXPECT_EQ(in.status, Status::kSolved) << "trial " << trial;
    EXPECT_LE(in.iterations, budget);
    // A capped tick does not allocate (the solver is warm: every buffer sized).
    lvi::test::ArmAllocCounter(true);
    QpProblem& far = g.qp;
    far.b *= -1.0;  // far from the warm start: capped again on most of these QPs
    const SoftTaskInfo& ic = soft.Solve(far);
    lvi::test::ArmAllocCounter(false);
    EXPECT_EQ(lvi::test::AllocCount(), 0) << "trial " << trial << " capped " << ic.capped;
    far_capped += ic.capped;
  }
  EXPECT_GE(hard, 10) << "too few QPs needing more than the budget (" << easy << " easy)";
  EXPECT_GE(stalls, 3) << "too few QPs that stall before the budget";
  EXPECT_EQ(checked_stops, stalls);
  EXPECT_GE(easy, 1);
  EXPECT_GE(far_capped, 1);  // the heap-free check covered a capped tick
}

// An infeasible tick (generator class kInfeasible: no x in the box meets J x = d, by
// construction, and the active-set method's stage-free solve reports it) is relaxed either way;
// its status names how: certified by the projection within the budget -> task_relaxed; capped
// first (a budget of 2 iterations, before the first certificate test at iteration 3) ->
// capped_relaxed, so that the capped ticks can be counted.
TEST(ProjectionBudget, InfeasibleTickCappedFirstIsNamedCappedRelaxed) {
  std::mt19937 rng(20261226);
  SoftTaskSettings tiny;
  tiny.projection_max_iterations = 2;
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    testing::GeneratedQp g = testing::GenerateHardQp(testing::HardClass::kInfeasible, rng, kN, kM);
    ActiveSetSolver exact(kN, kM, 0, Settings());
    if (exact.Solve(g.qp).status != Status::kInfeasible) continue;  // the oracle must agree
    SoftTaskSolver capped(kN, kM, ProjectionMethod(), tiny);
    const SoftTaskInfo& ic = capped.Solve(g.qp);
    EXPECT_TRUE(ic.capped) << "trial " << trial;
    EXPECT_TRUE(ic.relaxed) << "trial " << trial;
    EXPECT_STREQ(ic.status_name, kCappedRelaxedName) << "trial " << trial;
    SoftTaskSolver budget(kN, kM, ProjectionMethod());
    const SoftTaskInfo& ib = budget.Solve(g.qp);
    if (ib.capped) continue;  // not certified within the budget: named as above
    EXPECT_EQ(ib.status, Status::kInfeasible) << "trial " << trial;
    EXPECT_TRUE(ib.relaxed) << "trial " << trial;
    EXPECT_STREQ(ib.status_name, kTaskRelaxedName) << "trial " << trial;
    ++checked;
  }
  EXPECT_GE(checked, 20);
}

}  // namespace
}  // namespace lvi::qp
