// Step allocates nothing after construction: every operator new in this binary is counted,
// and Eigen's own guard (EIGEN_RUNTIME_NO_MALLOC) is armed around the calls made here.
#define EIGEN_RUNTIME_NO_MALLOC
// The replacement operators below pair malloc/free; GCC cannot see through that once inlined.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#include <atomic>
#include <cstdlib>
#include <new>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "tests/control/closed_loop.h"

namespace {
std::atomic<long> g_news{0};
std::atomic<bool> g_counting{false};
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace lvi::control {
namespace {

class NoAlloc : public ::testing::TestWithParam<const char*> {};

// paper.toml (wrist_center, cascaded bounds) and tool.toml (tool0, self-motion damping).
TEST_P(NoAlloc, StepAllocatesNothing) {
  for (const char* file : {"paper.toml", "tool.toml"}) {
    Scenario s = LoadScenarioFile(std::string(LVI_SOURCE_DIR "/scenarios/") + file);
    s.scheme = GetParam();
    Controller dut(s);
    testing::ExactPlant plant(dut.model());
    JointState st;
    st.q = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), 6);
    st.qd = Eigen::VectorXd::Zero(6);
    JointState bad = st;
    bad.q[0] = NAN;
    dut.Step(st, 0.0);  // the first call may size lazily-sized buffers inside the solver
    long news = 0;
    for (int k = 1; k < 400; ++k) {
      const double t = 0.001 * k;
      if (k == 200) dut.InjectSolverFailureForTest(2);  // the fallback path too
      g_news = 0;
      g_counting = true;
      Eigen::internal::set_is_malloc_allowed(false);
      const Command& c = dut.Step(k == 300 ? bad : st, t);
      Eigen::internal::set_is_malloc_allowed(true);
      g_counting = false;
      news += g_news.load();
      if (k != 300) plant.Step(st.q, st.qd, c.tau, 0.001);
    }
    EXPECT_EQ(news, 0) << GetParam() << " " << file;
  }
}

INSTANTIATE_TEST_SUITE_P(AllSchemes, NoAlloc,
                         ::testing::Values("mtn", "iwt", "man", "mke", "mvn", "conventional_mtn",
                                           "pinv_man", "pinv_mvn"));

// The counter works (so a zero above means something).
TEST(NoAllocSelfCheck, CounterSeesAllocations) {
  g_news = 0;
  g_counting = true;
  auto* v = new std::string(100, 'x');
  g_counting = false;
  delete v;
  EXPECT_GE(g_news.load(), 1);
}

}  // namespace
}  // namespace lvi::control
