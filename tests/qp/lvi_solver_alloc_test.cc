// LviSolver::Solve allocates nothing: on a solved, an infeasible and a NaN problem, with the
// sensitivity (xdot) overload, without the active-set step and in the network method.
// The detector is live in the solver's own code: the malloc-level counter linked into this
// binary (tests/common/malloc_counter.cc: malloc, calloc, realloc, free, aligned allocators,
// operator new), around calls into lvi_qp as it ships.
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "qp/active_set_solver.h"
#include "qp/lvi_solver.h"
#include "qp/network_solver.h"
#include "qp/projection_solver.h"
#include "qp/qp_solver.h"
#include "qp/soft_task.h"
#include "tests/common/no_heap.h"
#include "tests/qp/qp_generators.h"
#include "tests/qp/qp_judge.h"
#include "tests/qp/qp_test_util.h"

namespace lvi::qp {
namespace {

void* volatile g_sink = nullptr;

using testing::KnownQp;
using testing::MakeKnownQp;

TEST(LviSolverTest, SolveDoesNotAllocate) {
  std::mt19937 rng(11);
  KnownQp k = MakeKnownQp(rng, 6, 3, 1e3, 2, 1, 0);
  QpData dqp = QpData::Derivative(6, 3);
  dqp.b.setOnes();
  LviSolver dut(6, 3);
  ProjectionSolver pure(6, 3, 0, [] {
    ProjectionSettings s;
    s.max_iterations = 50;
    return s;
  }());
  NetworkSolver net(6, 3);
  // The library's class for the default method: the certificate, the input gate's copy (limits
  // at 1e20 are absent) and the proximal loop (semidefinite W: W's last row/column zeroed).
  ActiveSetSolver exact(6, 3);
  QpProblem absent = k.qp;
  absent.xi_upper[0] = 1e20;
  absent.xi_lower[1] = -1e30;
  QpProblem semidefinite = k.qp;
  semidefinite.W.row(5).setZero();
  semidefinite.W.col(5).setZero();
  Status prox = Status::kInvalidInput;
  int prox_iters = 0;
  QpProblem infeasible = k.qp;
  infeasible.d *= 100.0;
  QpProblem nan = k.qp;
  nan.b[0] = std::numeric_limits<double>::quiet_NaN();
  QpProblem unit = k.qp;  // W = I: the diagonal-W kernels (dense_kernels.h)
  unit.W.setIdentity();
  Status first = Status::kInvalidInput, inf = Status::kSolved, bad = Status::kSolved;
  Status diag = Status::kInvalidInput;
  const test::HeapUse h = test::NoHeap([&] {
    for (int tick = 0; tick < 10; ++tick) {
      first = dut.Solve(k.qp).status;
      dut.Solve(k.qp, dqp);
      inf = dut.Solve(infeasible).status;
      bad = dut.Solve(nan).status;
      diag = dut.Solve(unit, dqp).status;
      pure.Solve(k.qp);
      net.Solve(k.qp);
      exact.Solve(absent);
      exact.Solve(absent, dqp);
      exact.Reset();
      prox = exact.Solve(semidefinite).status;
      prox_iters = exact.info().proximal_iterations;
    }
  });
  EXPECT_EQ(h.allocs, 0) << "heap allocations in 100 solves";
  EXPECT_EQ(h.frees, 0) << "frees in 100 solves";
  EXPECT_EQ(prox, Status::kSolved);
  EXPECT_GT(prox_iters, 0);  // the proximal path was the one exercised
  // The paths meant to be exercised were: solved, infeasible, invalid input.
  EXPECT_EQ(first, Status::kSolved);
  EXPECT_NE(inf, Status::kSolved);
  EXPECT_EQ(bad, Status::kInvalidInput);
  EXPECT_EQ(diag, Status::kSolved);
  EXPECT_EQ(dut.Solve(k.qp).status, Status::kSolved);
}

// The same with inequality rows (r = 4, one-sided and two-sided, some active): the lifted
// problem and the inner solvers are sized in the constructors; the discrete and the projection
// method, with and without xdot, a feasible, an infeasible-row and a NaN-row QP, and the
// soft-task solver that the controller uses.
TEST(LviSolverTest, SolveWithRowsDoesNotAllocate) {
  std::mt19937 rng(12);
  KnownQp k = MakeKnownQp(rng, 6, 3, 1e3, 2, 1, 0);
  QpProblem qp(6, 3, 4);
  qp.W = k.qp.W;
  qp.b = k.qp.b;
  qp.J = k.qp.J;
  qp.d = k.qp.d;
  qp.xi_lower = k.qp.xi_lower;
  qp.xi_upper = k.qp.xi_upper;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int r = 0; r < 4; ++r) {
    for (int j = 0; j < 6; ++j) qp.A(r, j) = u(rng);
    const double ax = qp.A.row(r).dot(k.x);
    qp.a_lower[r] = r == 1 ? -std::numeric_limits<double>::infinity() : ax - 0.01;
    qp.a_upper[r] = r == 2 ? std::numeric_limits<double>::infinity() : ax + 0.01;
  }
  // Row 0 excludes the row-free optimum k.x: it must be active at the solution.
  qp.a_lower[0] += 0.02;
  qp.a_upper[0] += 0.05;
  QpData dqp = QpData::Derivative(6, 3, 4);
  dqp.b.setOnes();
  dqp.A.setConstant(0.1);
  QpProblem infeasible = qp;
  infeasible.a_lower[0] = 1e3;
  infeasible.a_upper[0] = 2e3;
  QpProblem nan = qp;
  nan.A(3, 3) = std::numeric_limits<double>::quiet_NaN();
  // The fast path's square case (m + active rows = n, every bound free: SquareRows): row 0 of
  // `square` has a- = a+ (active at every feasible point), row 1 is far, the box wide.
  QpProblem square(3, 2, 2);
  square.W = k.qp.W.topLeftCorner(3, 3);
  square.b = k.qp.b.head(3);
  square.J = k.qp.J.topLeftCorner(2, 3);
  square.A = qp.A.topLeftCorner(2, 3);
  square.d = square.J * Eigen::Vector3d(0.1, -0.2, 0.3);
  square.a_lower[0] = square.a_upper[0] = square.A.row(0).dot(Eigen::Vector3d(0.1, -0.2, 0.3));
  square.a_lower[1] = -std::numeric_limits<double>::infinity();
  square.a_upper[1] = 1e3;
  square.xi_lower.setConstant(-1e3);
  square.xi_upper.setConstant(1e3);
  LviSolver sq(3, 2, 2, Settings());
  Settings ps;
  ps.method = Method::kProjection;
  ps.max_iterations = 2000;
  LviSolver dut(6, 3, 4, Settings());
  QpSolver proj(6, 3, 4, ps);
  SoftTaskSolver soft(6, 3, 4, Settings());
  Status first = Status::kInvalidInput, inf = Status::kSolved, bad = Status::kSolved;
  Status pfirst = Status::kInvalidInput, soft_inf = Status::kSolved;
  const test::HeapUse h = test::NoHeap([&] {
    for (int tick = 0; tick < 10; ++tick) {
      first = dut.Solve(qp).status;
      dut.Solve(qp, dqp);
      inf = dut.Solve(infeasible).status;
      bad = dut.Solve(nan).status;
      pfirst = proj.Solve(qp).status;
      proj.Solve(qp, dqp);
      soft.Solve(qp);
      soft_inf = soft.Solve(infeasible).status;
      sq.Solve(square);
    }
  });
  EXPECT_EQ(sq.square_solves(), 9);  // every tick but the first (no active rows known yet)
  EXPECT_EQ(h.allocs, 0) << "heap allocations in 90 solves with rows";
  EXPECT_EQ(h.frees, 0);
  EXPECT_EQ(first, Status::kSolved);
  EXPECT_EQ(inf, Status::kInfeasible);
  EXPECT_EQ(bad, Status::kInvalidInput);
  EXPECT_NE(pfirst, Status::kInvalidInput);
  EXPECT_EQ(soft_inf, Status::kInfeasible);
  EXPECT_GT(dut.Solve(qp).active_rows, 0);  // the rows were active, not decorative
}

// ActiveSetSolver's refinement step (an answer certified only inside the certificate's rounding
// floor): the ill_conditioned QP #2909 of `lvi_qp_bench --generate --seed-chunk 3`, the one that
// takes that path (lvi_solver_hard_test), solved cold and warm: no allocation, and the answer
// is the refined one (it passes the long-double judge, which the unrefined one failed).
// Every hard class's paths (phase 1, infeasible, inverted, degenerate, ...), with the default
// settings and with the time cap off. (Until this moved here from lvi_solver_hard_test.cc it
// armed only Eigen's guard, which NDEBUG compiles out in that binary: it could not fail.)
TEST(LviSolverAlloc, HardPathsDoNotAllocate) {
  std::mt19937 rng(2);
  std::vector<testing::GeneratedQp> qps;
  for (testing::HardClass c : testing::AllHardClasses())
    for (int t = 0; t < 20; ++t) qps.push_back(testing::GenerateHardQp(c, rng, 8, 4));
  Settings exact;
  exact.time_cap_us = 0.0;
  LviSolver dut(8, 4), uncapped(8, 4, exact);
  const test::HeapUse h = test::NoHeap([&] {
    for (const auto& g : qps) {
      dut.Solve(g.qp);
      uncapped.Solve(g.qp);
    }
  });
  EXPECT_EQ(h.allocs, 0);
  EXPECT_EQ(h.frees, 0);
  EXPECT_TRUE(dut.x().allFinite());
}

// Ill-conditioned QP #index of `lvi_qp_bench --generate --seed-chunk chunk`, solved four
// times (cold, warm, cold, warm) inside the no-heap region: no allocation, every solve
// `solved`, the answer judged right in long double.
void ExpectIllConditionedSolvesHeapFree(int chunk, int index, const char* what) {
  std::mt19937 rng(2026 + static_cast<int>(testing::HardClass::kIllConditioned) + 7919 * chunk);
  testing::GeneratedQp g;
  for (int i = 0; i <= index; ++i) g = testing::GenerateHardQp(testing::HardClass::kIllConditioned, rng);
  Settings s;
  s.time_cap_us = 0.0;
  ActiveSetSolver dut(g.qp.n(), g.qp.m(), 0, s);
  Status st[4] = {};
  const test::HeapUse h = test::NoHeap([&] {
    for (int k = 0; k < 4; ++k) {
      if (k % 2 == 0) dut.Reset();
      st[k] = dut.Solve(g.qp).status;
    }
  });
  EXPECT_EQ(h.allocs, 0) << "heap allocations in 4 " << what;
  EXPECT_EQ(h.frees, 0);
  for (Status x : st) EXPECT_EQ(x, Status::kSolved);
  EXPECT_TRUE(testing::Judge(g.qp, dut.x(), dut.y(), dut.lambda(), 1e-7L).optimal);
}

TEST(LviSolverAlloc, ActiveSetRefinementDoesNotAllocate) {
  ExpectIllConditionedSolvesHeapFree(3, 2909, "refined solves");
}

// Phase 1's retry from the box's interior (LviSolver::RunFeasibility, a marginal infeasible):
// ill_conditioned #4571 of `lvi_qp_bench --generate --seed-chunk 2` (n 4, m 2, cond(J) 3.6e7,
// feasible by construction), the QP whose first phase-1 pass ends 5.4x the tolerance from d.
// Solved cold and warm: no allocation, and `solved`, judged right in long double.
TEST(LviSolverAlloc, MarginalInfeasibleRetryDoesNotAllocate) {
  ExpectIllConditionedSolvesHeapFree(2, 4571, "solves through the retry");
}

// Phase 2's Schur steps (lvi_solver.cc SchurSolve): half_absent_box #3227 of `lvi_qp_bench
// --generate --seed-chunk 7` (lifted n + r = 12, a 15-step vertex walk in phase 2), solved cold
// and warm by LviSolver: no allocation, both cold solves' walks took Schur steps, and the answer
// is `solved`, judged right in long double.
TEST(LviSolverAlloc, SchurStepsDoNotAllocate) {
  std::mt19937 rng(4046 + static_cast<int>(testing::RowClass::kHalfAbsentBox) + 7919 * 7);
  testing::GeneratedQp g;
  for (int i = 0; i <= 3227; ++i) g = testing::GenerateRowClassQp(testing::RowClass::kHalfAbsentBox, rng);
  Settings s;
  s.time_cap_us = 0.0;
  LviSolver dut(g.qp.n(), g.qp.m(), g.qp.r(), s);
  Status st[4] = {};
  const test::HeapUse h = test::NoHeap([&] {
    for (int k = 0; k < 4; ++k) {
      if (k % 2 == 0) dut.Reset();
      st[k] = dut.Solve(g.qp).status;
    }
  });
  EXPECT_EQ(h.allocs, 0) << "heap allocations in 4 solves with Schur steps";
  EXPECT_EQ(h.frees, 0);
  EXPECT_GE(dut.schur_walks(), 2);
  EXPECT_EQ(dut.schur_redos(), 0);
  for (Status x : st) EXPECT_EQ(x, Status::kSolved);
  EXPECT_TRUE(testing::Judge(g.qp, dut.x(), dut.y(), dut.lambda(), 1e-7L).optimal);
}

// The proximal loop's two starts (docs/SOLVER.md "Semidefinite W and unbounded QPs"), QPs of
// `lvi_qp_bench --generate --seed-chunk 1`: unbounded #607 (its failed first solve lies ~1e16
// out: the loop restarts near 0) and semidefinite #2789 (rows; the first proximal step from the
// failed solve's point by phases 1 and 2), each solved cold and warm: no allocation, and the
// statuses their classes require (the semidefinite answer judged in long double).
TEST(LviSolverAlloc, ProximalStartsDoNotAllocate) {
  const auto nth = [](testing::RowClass c, int index) {
    std::mt19937 rng(4046 + static_cast<int>(c) + 7919 * 1);
    testing::GeneratedQp g;
    for (int i = 0; i <= index; ++i) g = testing::GenerateRowClassQp(c, rng);
    return g;
  };
  const testing::GeneratedQp unb = nth(testing::RowClass::kUnbounded, 607);
  const testing::GeneratedQp sd = nth(testing::RowClass::kSemidefinite, 2789);
  Settings s;
  s.time_cap_us = 0.0;
  ActiveSetSolver du(unb.qp.n(), unb.qp.m(), unb.qp.r(), s);
  ActiveSetSolver ds(sd.qp.n(), sd.qp.m(), sd.qp.r(), s);
  Status su[4] = {}, ss[4] = {};
  int prox = 0;
  const test::HeapUse h = test::NoHeap([&] {
    for (int k = 0; k < 4; ++k) {
      if (k % 2 == 0) {
        du.Reset();
        ds.Reset();
      }
      su[k] = du.Solve(unb.qp).status;
      ss[k] = ds.Solve(sd.qp).status;
      prox += ds.info().proximal_iterations;
    }
  });
  EXPECT_EQ(h.allocs, 0) << "heap allocations in 8 proximal solves";
  EXPECT_EQ(h.frees, 0);
  for (Status x : su) EXPECT_EQ(x, Status::kUnbounded);
  for (Status x : ss) EXPECT_EQ(x, Status::kSolved);
  EXPECT_GE(prox, 2);  // the cold solves went through the proximal loop
  EXPECT_TRUE(testing::Judge(sd.qp, ds.x(), ds.y(), ds.lambda(), 1e-7L).optimal);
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

// ...and the counter sees the solver library's own heap calls: the constructor sizes its Eigen
// workspaces in lvi_solver.cc.
TEST(LviSolverAllocSelfCheck, CounterSeesTheSolversAllocations) {
  const test::HeapUse h = test::NoHeap([] { LviSolver dut(6, 3); });
  EXPECT_GT(h.allocs, 0);
  EXPECT_EQ(h.frees, h.allocs);
}

}  // namespace
}  // namespace lvi::qp
