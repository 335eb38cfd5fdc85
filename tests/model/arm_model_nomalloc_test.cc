// Per-tick evaluations allocate nothing once Data exists (Eigen's EIGEN_RUNTIME_NO_MALLOC
// guard plus a global operator new counter for non-Eigen allocations).
#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif
#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "controller/model/arm_model.h"

namespace {
std::atomic<long> g_news{0};
}  // namespace

void* operator new(std::size_t size) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace lvi::model {
namespace {

TEST(ArmModelNoMalloc, PerTickCallsDoNotAllocate) {
  const Model model = LoadUrdfFile(LVI_DEFAULT_URDF);
  Data data(model);
  const int frame = model.FrameId("tool0");
  Eigen::VectorXd q(6), qd(6), qdd(6), tau(6), out(6);
  q << 0.1, 0.7, -2.2, 0.3, 0.5, -0.4;
  qd << 0.3, -0.2, 0.4, 0.5, -0.6, 0.7;
  qdd << 0.1, 0.2, 0.3, -0.1, -0.2, -0.3;
  tau << 1, 2, 3, 0.1, 0.2, 0.3;

  const long before = g_news.load();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 3; ++k) {
    ComputeAll(model, data, frame, q, qd);
    ComputeKinematics(model, data, frame, q);
    ComputeDynamics(model, data, q, qd);
    ComputeMassMatrix(model, data, q);
    ComputeGravity(model, data, q);
    InverseDynamics(model, data, q, qd, qdd, out);
    ForwardDynamics(model, data, q, qd, tau, out);
    (void)FramePose(model, data, frame, q);
    q[0] += 0.01;
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(g_news.load() - before, 0);
}

// The guards themselves work in this binary: a heap-allocating Eigen expression aborts
// while forbidden, and operator new is counted.
TEST(ArmModelNoMallocDeathTest, EigenGuardIsActive) {
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v = Eigen::VectorXd::Zero(50);
        std::abort();  // not reached if the guard fires first
      },
      "heap allocation is forbidden");
}

TEST(ArmModelNoMalloc, NewCounterIsActive) {
  const long before = g_news.load();
  auto* v = new std::vector<int>(3);
  EXPECT_GE(g_news.load() - before, 1);
  delete v;
}

// A wrongly-sized output is the one place a call may allocate (it resizes): the guard sees it.
TEST(ArmModelNoMallocDeathTest, ResizingOutputIsCaught) {
  const Model model = LoadUrdfFile(LVI_DEFAULT_URDF);
  Data data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6), tau;
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        InverseDynamics(model, data, q, q, q, tau);
      },
      "heap allocation is forbidden");
}

}  // namespace
}  // namespace lvi::model
