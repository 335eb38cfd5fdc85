// LviSolver::Solve allocates nothing: on a solved, an infeasible and a NaN problem, with the
// sensitivity (xdot) overload, without the active-set step and in the network method.
// Two detectors, both live in the solver's own code: the malloc-level counter linked into this
// binary (tests/common/malloc_counter.cc: malloc, calloc, realloc, free, aligned allocators,
// operator new) and Eigen's runtime guard compiled into lvi_qp_nomalloc (a copy of lvi_qp
// built with EIGEN_RUNTIME_NO_MALLOC and assertions on; cmake/LviTestHelpers.cmake).
// (Moved here from lvi_solver_test.cc, where only the test file had the guard and nothing
// counted malloc.)
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "controller/qp/lvi_solver.h"
#include "tests/common/no_heap.h"
#include "tests/qp/qp_test_util.h"

namespace lvi::qp {
namespace {

void* volatile g_sink = nullptr;

using testing::KnownQp;
using testing::MakeKnownQp;

TEST(LviSolverTest, SolveDoesNotAllocate) {
  std::mt19937 rng(11);
  KnownQp k = MakeKnownQp(rng, 6, 3, 1e3, 2, 1, 0);
  QpDerivative dqp(6, 3);
  dqp.b.setOnes();
  LviSolver dut(6, 3), pure(6, 3, [] {
    Settings s;
    s.active_set = false;
    s.max_iterations = 50;
    return s;
  }()), net(6, 3, [] {
    Settings s;
    s.method = Method::kNetwork;
    return s;
  }());
  QpProblem infeasible = k.qp;
  infeasible.d *= 100.0;
  QpProblem nan = k.qp;
  nan.b[0] = std::numeric_limits<double>::quiet_NaN();
  Status first = Status::kInvalidInput, inf = Status::kSolved, bad = Status::kSolved;
  const test::HeapUse h = test::NoHeap([&] {
    for (int tick = 0; tick < 10; ++tick) {
      first = dut.Solve(k.qp).status;
      dut.Solve(k.qp, dqp);
      inf = dut.Solve(infeasible).status;
      bad = dut.Solve(nan).status;
      pure.Solve(k.qp);
      net.Solve(k.qp);
    }
  });
  EXPECT_EQ(h.allocs, 0) << "heap allocations in 60 solves";
  EXPECT_EQ(h.frees, 0) << "frees in 60 solves";
  // The paths meant to be exercised were: solved, infeasible, invalid input.
  EXPECT_EQ(first, Status::kSolved);
  EXPECT_NE(inf, Status::kSolved);
  EXPECT_EQ(bad, Status::kInvalidInput);
  EXPECT_EQ(dut.Solve(k.qp).status, Status::kSolved);
}

// The detectors work in this binary: glibc's and operator new's allocations are counted...
TEST(LviSolverAllocSelfCheck, CounterSeesMallocAndNew) {
  ASSERT_TRUE(test::MallocIsInterposed());
  const test::HeapUse h = test::NoHeap([] {
    auto* v = new std::vector<int>(3);  // two allocations: the vector and its buffer
    g_sink = v;                         // escape both (volatile): neither can be elided
    g_sink = v->data();
    delete v;
  });
  EXPECT_EQ(h.allocs, 2);
  EXPECT_EQ(h.frees, 2);
}

// ...and Eigen's guard is armed in lvi_solver.cc: the constructor sizes its workspaces there.
TEST(LviSolverAllocSelfCheckDeathTest, EigenGuardIsLiveInTheSolver) {
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        LviSolver dut(6, 3);
      },
      "heap allocation is forbidden");
}

}  // namespace
}  // namespace lvi::qp
