// The simulator's per-tick loop allocates nothing: the number of heap allocations of a whole
// RunSim (construction, loop, summary) is the same for 1 s and for 3 s of simulated time, so the
// 2000 extra ticks (state fill, StateDecoder, Controller::Step, ToLcm, CommandFilter, BulletPlant,
// RunMetrics) made no allocation. Counted at the malloc level (tests/common/malloc_counter.cc:
// malloc, calloc, realloc, the aligned allocators and operator new of the whole process, so
// Eigen's and Bullet's allocations too), not only operator new.
#include <cstdio>

#include <gtest/gtest.h>

#include "controller/control/scenario.h"
#include "tests/common/malloc_counter.h"
#include "sim/sim_runner.h"

namespace lvi::tools {
namespace {

long AllocationsOf(const control::Scenario& sc, const std::string& scheme, double stop_time) {
  SimSettings s;
  s.scheme = scheme;
  s.stop_time = stop_time;
  s.measure_timing = false;
  test::ArmAllocCounter(true);
  const SimResult r = RunSim(sc, s);
  test::ArmAllocCounter(false);
  EXPECT_EQ(r.ticks, static_cast<int64_t>(stop_time * 1000.0 + 0.5));
  return test::AllocCount();
}

class SimAllocTest : public ::testing::TestWithParam<const char*> {};

TEST_P(SimAllocTest, PerTickLoopIsHeapFree) {
  const control::Scenario sc = control::LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/paper.toml");
  AllocationsOf(sc, GetParam(), 0.1);  // warm any lazily built static state
  const long one = AllocationsOf(sc, GetParam(), 1.0);
  const long three = AllocationsOf(sc, GetParam(), 3.0);
  std::printf("[ alloc ] %s: %ld allocations for 1 s, %ld for 3 s\n", GetParam(), one, three);
  ASSERT_TRUE(test::MallocIsInterposed());
  EXPECT_GT(one, 0);  // the counter counts
  EXPECT_EQ(three, one) << (three - one) << " allocations in 2000 extra ticks";
}

INSTANTIATE_TEST_SUITE_P(Schemes, SimAllocTest, ::testing::Values("mtn", "iwt", "man", "mke", "mvn"));

}  // namespace
}  // namespace lvi::tools
