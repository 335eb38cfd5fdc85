// The projection method's per-tick iteration budget in the soft task
// (SoftTaskSettings::projection_max_iterations, docs/SOLVER.md "Projection: the per-tick budget"):
//   * a tick is capped exactly when the uncapped projection iteration needs more than the budget
//     (oracle: a separate ProjectionSolver with the 10 000 cap on the same QP, same cold start);
//   * a capped (feasible) tick is solved by the active-set method, not relaxed, and its x agrees
//     with a separate active-set solver's optimum of the same QP (two certified answers, KKT
//     residual <= 1e-9, of one strictly convex QP of this class: within 1e-6 (1 + |x*|));
//   * the tick after a capped one starts from that answer (Solver::WarmStart) and is solved by the
//     projection within the budget;
//   * a capped tick does not allocate.
// Generated QPs of the controller's shape (n = 7, m = 3), fixed seeds.
#include <cmath>
#include <random>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "qp/active_set_solver.h"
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

TEST(ProjectionBudget, CappedExactlyWhenTheIterationNeedsMoreAndAnswerIsTheOptimum) {
  const int budget = SoftTaskSettings().projection_max_iterations;
  ASSERT_GT(budget, 0);
  std::mt19937 rng(20261225);
  int hard = 0, easy = 0, far_capped = 0;
  for (int trial = 0; trial < 400 && hard < 12; ++trial) {
    testing::GeneratedQp g = testing::GenerateHardQp(testing::HardClass::kRandom, rng, kN, kM);
    // Oracle for "needs more than the budget": the uncapped iteration from the same cold start.
    ProjectionSolver uncapped(kN, kM, 0, ProjectionSolver::Settings());
    const Info& iu = uncapped.Solve(g.qp);
    if (iu.status != Status::kSolved) continue;  // only QPs the projection does solve
    SoftTaskSolver soft(kN, kM, ProjectionMethod());
    const SoftTaskInfo& is = soft.Solve(g.qp);
    const bool needs_more = iu.iterations > budget;
    EXPECT_EQ(is.capped, needs_more) << "trial " << trial << ": uncapped " << iu.iterations;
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
  EXPECT_GE(easy, 1);
  EXPECT_GE(far_capped, 1);  // the heap-free check covered a capped tick
}

}  // namespace
}  // namespace lvi::qp
