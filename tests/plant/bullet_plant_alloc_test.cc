// Proves that BulletPlant::Step() allocates nothing after construction: this binary counts
// malloc and friends (which Eigen, Bullet's btAlignedAlloc and operator new all end in;
// tests/common/malloc_counter.cc), in the plant and model libraries as they ship.
#include <cstdlib>

#include <gtest/gtest.h>

#include "model/arm_model.h"
#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/safe_stop.h"
#include "tests/common/no_heap.h"

namespace {
void* volatile g_sink = nullptr;
}  // namespace

namespace lvi::plant {
namespace {

template <class F>
long CountAllocs(F&& f) {
  const test::HeapUse h = test::NoHeap(f);
  EXPECT_EQ(h.frees, h.allocs) << "frees while armed";
  return h.allocs;
}

TEST(BulletPlantAllocTest, CounterSeesAllocations) {
  // The counter must be able to fail.
  ASSERT_TRUE(test::MallocIsInterposed());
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

// The counter sees the plant library's own heap calls: the constructor sizes its Eigen members
// and Bullet's world in bullet_plant.cc (the model is loaded before the counter is armed).
TEST(BulletPlantAlloc, CounterSeesThePlantLibrarysAllocations) {
  const model::Model m = model::LoadUrdfFile(LVI_DEFAULT_URDF);
  const test::HeapUse h = test::NoHeap([&] { BulletPlant dut(m, PlantSettings{}); });
  EXPECT_GT(h.allocs, 0);
  EXPECT_EQ(h.frees, h.allocs);  // the plant is destroyed inside: everything it took is given back
}

}  // namespace
}  // namespace lvi::plant
