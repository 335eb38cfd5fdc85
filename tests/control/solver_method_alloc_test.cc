// Controller::Step allocates nothing after construction with the paper's solvers too
// ([solver] method = "projection" and "network"): every malloc-family call and operator new of
// this process is counted around each Step (tests/common/malloc_counter.cc; Eigen allocates
// through malloc), fallback path included.
#include <string>
#include <ostream>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "tests/common/alloc_counter.h"
#include "tests/control/closed_loop.h"

namespace lvi::control {
namespace {

struct MethodRun {
  const char* scheme;
  qp::Method method;
};
void PrintTo(const MethodRun& r, std::ostream* os) {
  *os << r.scheme << "/" << (r.method == qp::Method::kProjection ? "projection" : "network");
}
std::string RunName(const ::testing::TestParamInfo<MethodRun>& info) {
  return std::string(info.param.scheme) +
         (info.param.method == qp::Method::kProjection ? "_projection" : "_network");
}

class MethodNoAlloc : public ::testing::TestWithParam<MethodRun> {};

TEST_P(MethodNoAlloc, StepAllocatesNothing) {
  for (const char* file : {"paper.toml", "tool.toml"}) {
    Scenario s = LoadScenarioFile(std::string(LVI_SOURCE_DIR "/scenarios/") + file);
    s.scheme = GetParam().scheme;
    s.solver.method = GetParam().method;
    s.solver.inaccurate_tolerance = 1e-3;
    Controller dut(s);
    testing::ExactPlant plant(dut.model());
    JointState st;
    st.q = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), 6);
    st.qd = Eigen::VectorXd::Zero(6);
    JointState bad = st;
    bad.q[0] = NAN;
    dut.Step(st, 0.0);
    long news = 0;
    for (int k = 1; k < 300; ++k) {
      const double t = 0.001 * k;
      if (k == 150) dut.InjectSolverFailureForTest(2);
      test::ArmAllocCounter(true);
      const Command& c = dut.Step(k == 250 ? bad : st, t);
      test::ArmAllocCounter(false);
      news += test::AllocCount();
      if (k != 250) plant.Step(st.q, st.qd, c.tau, 0.001);
    }
    EXPECT_EQ(news, 0) << GetParam().scheme << " " << file;
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, MethodNoAlloc,
                         ::testing::Values(MethodRun{"mtn", qp::Method::kProjection},
                                           MethodRun{"mtn", qp::Method::kNetwork},
                                           MethodRun{"iwt", qp::Method::kProjection},
                                           MethodRun{"iwt", qp::Method::kNetwork},
                                           MethodRun{"man", qp::Method::kProjection},
                                           MethodRun{"man", qp::Method::kNetwork},
                                           MethodRun{"mke", qp::Method::kProjection},
                                           MethodRun{"mke", qp::Method::kNetwork},
                                           MethodRun{"mvn", qp::Method::kProjection},
                                           MethodRun{"mvn", qp::Method::kNetwork}),
                         RunName);

}  // namespace
}  // namespace lvi::control
