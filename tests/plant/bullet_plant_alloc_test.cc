// Proves that BulletPlant::Step() allocates nothing after construction: this binary replaces
// malloc and friends (which Eigen, Bullet's btAlignedAlloc and operator new all end in) with
// counting wrappers around glibc's, and also runs the step under Eigen's
// EIGEN_RUNTIME_NO_MALLOC guard.
#define EIGEN_RUNTIME_NO_MALLOC
#include <Eigen/Core>

#include <atomic>
#include <cstddef>
#include <cstdlib>

#include <gtest/gtest.h>

#include "controller/model/arm_model.h"
#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/safe_stop.h"

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace {
std::atomic<bool> g_armed{false};
std::atomic<long> g_allocs{0};
void* volatile g_sink = nullptr;
void Count() {
  if (g_armed.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(size_t n) {
  Count();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  Count();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  Count();
  return __libc_realloc(p, n);
}
void* memalign(size_t a, size_t n) {
  Count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  Count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** p, size_t a, size_t n) {
  Count();
  *p = __libc_memalign(a, n);
  return *p == nullptr ? 12 : 0;
}
void free(void* p) { __libc_free(p); }
}

namespace lvi::plant {
namespace {

long CountAllocs(const std::function<void()>& f) {
  g_allocs = 0;
  g_armed = true;
  Eigen::internal::set_is_malloc_allowed(false);
  f();
  Eigen::internal::set_is_malloc_allowed(true);
  g_armed = false;
  return g_allocs.load();
}

TEST(BulletPlantAllocTest, CounterSeesAllocations) {
  // The counter must be able to fail.
  const long n = CountAllocs([&] {
    g_sink = std::malloc(64);  // stored in a volatile: the allocation cannot be elided
    std::free(g_sink);
    Eigen::VectorXd* v = new Eigen::VectorXd;  // operator new ends in malloc
    g_sink = v;
    delete v;
  });
  EXPECT_EQ(n, 2);
}

TEST(BulletPlantAllocTest, StepAllocatesNothingFreeOrAtAStop) {
  const model::Model m = model::LoadUrdfFile(LVI_DEFAULT_URDF);
  PlantSettings s;
  s.substeps = 2;
  BulletPlant dut(m, s);
  Eigen::VectorXd q(6), qd = Eigen::VectorXd::Zero(6), tau(6);
  q << 0.1, 0.7, -2.2, 0.3, 0.5, -0.4;
  dut.Reset(q, qd);
  // Warm up both paths once: free motion and joint 3 pushed into its stop (the world's solver).
  tau.setZero();
  tau[2] = m.tau_max[2];
  for (int k = 0; k < 3000; ++k) dut.Step(tau);
  ASSERT_TRUE(dut.at_limit());
  dut.Reset(q, qd);
  for (int k = 0; k < 10; ++k) dut.Step(tau);

  const long free_allocs = CountAllocs([&] {
    for (int k = 0; k < 500; ++k) dut.Step(tau);
  });
  EXPECT_EQ(free_allocs, 0) << "allocations in 500 free steps";
  const long stop_allocs = CountAllocs([&] {
    for (int k = 0; k < 3000; ++k) dut.Step(tau);
  });
  EXPECT_TRUE(dut.at_limit());
  EXPECT_EQ(stop_allocs, 0) << "allocations in 3000 steps reaching and holding a stop";
  CommandFilter filter(6);
  SafeStop stop(m, s.dt);
  // The safe stop from a moving state: engage, brake, hold, release, engage again.
  Eigen::VectorXd qd_moving(6);
  qd_moving << 1.5, -1.5, 1.5, -2.5, 2.5, -2.5;
  dut.Reset(q, qd_moving);
  int64_t braked = 0;
  const long hold_allocs = CountAllocs([&] {
    for (int k = 0; k < 1000; ++k) {
      filter.Update(1.0);
      stop.Step(Mode::kSafe, dut.q(), dut.qd());
      dut.Step(stop.tau());
    }
    braked = stop.braking_steps();
    stop.Step(Mode::kRunning, dut.q(), dut.qd());
    for (int k = 0; k < 100; ++k) {
      stop.Step(Mode::kWaiting, dut.q(), dut.qd());
      dut.Step(stop.tau());
    }
    dut.KineticEnergy();
    dut.PotentialEnergy();
  });
  EXPECT_EQ(hold_allocs, 0);
  EXPECT_EQ(stop.phase(), StopPhase::kHolding);  // the path covered braking and holding
  EXPECT_EQ(stop.engagements(), 2);
  EXPECT_GE(braked, 100);  // 1.5 rad/s at 10 rad/s^2: 150 steps of braking were counted
}

}  // namespace
}  // namespace lvi::plant
