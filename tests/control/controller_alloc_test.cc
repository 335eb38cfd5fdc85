// Step allocates nothing after construction: every operator new in this binary is counted,
// and Eigen's own guard (EIGEN_RUNTIME_NO_MALLOC) is armed around the calls made here.
#define EIGEN_RUNTIME_NO_MALLOC
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "controller/qp/schemes.h"
#include "tests/common/alloc_counter.h"  // the binary's operator new, counted while armed
#include "tests/control/closed_loop.h"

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
      test::ArmAllocCounter(true);
      Eigen::internal::set_is_malloc_allowed(false);
      const Command& c = dut.Step(k == 300 ? bad : st, t);
      Eigen::internal::set_is_malloc_allowed(true);
      test::ArmAllocCounter(false);
      news += test::AllocCount();
      if (k != 300) plant.Step(st.q, st.qd, c.tau, 0.001);
    }
    EXPECT_EQ(news, 0) << GetParam() << " " << file;
  }
}

// Ticks that relax the task (scenarios/reach.toml: the line leaves the workspace at ~1.55 s)
// allocate nothing either: the three solver instances and both stage problems are sized once.
TEST_P(NoAlloc, RelaxedTicksAllocateNothing) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/reach.toml");
  s.scheme = GetParam();
  Controller dut(s);
  testing::ExactPlant plant(dut.model());
  JointState st;
  st.q = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), 6);
  st.qd = Eigen::VectorXd::Zero(6);
  const int start = 1400, end = 2400;  // 1.4 s .. 2.4 s: the switch to relaxed and after
  long news = 0;
  for (int k = 0; k < end; ++k) {
    const bool armed = k >= start;
    if (armed) {
      test::ArmAllocCounter(true);
      Eigen::internal::set_is_malloc_allowed(false);
    }
    const Command& c = dut.Step(st, 0.001 * k);
    if (armed) {
      Eigen::internal::set_is_malloc_allowed(true);
      test::ArmAllocCounter(false);
      news += test::AllocCount();
    }
    plant.Step(st.q, st.qd, c.tau, 0.001);
  }
  EXPECT_EQ(news, 0) << GetParam();
  if (qp::IsConventional(qp::ParseScheme(GetParam()))) return;  // no QP, nothing to relax
  EXPECT_GT(dut.counters().relaxed_ticks, 100) << GetParam();  // else this proves nothing
}

INSTANTIATE_TEST_SUITE_P(AllSchemes, NoAlloc,
                         ::testing::Values("mtn", "iwt", "man", "mke", "mvn", "conventional_mtn",
                                           "pinv_man", "pinv_mvn"));

// The counter works (so a zero above means something).
TEST(NoAllocSelfCheck, CounterSeesAllocations) {
  test::ArmAllocCounter(true);
  auto* v = new std::string(100, 'x');
  test::ArmAllocCounter(false);
  delete v;
  EXPECT_GE(test::AllocCount(), 1);
}

}  // namespace
}  // namespace lvi::control
