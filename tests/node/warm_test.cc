// lvi_controller --warm (LoopOptions::warm, controller/main/control_loop.h) rebuilds the scheme's
// QP with Controller::SchemeQp on the newest state at each release, before the tick's Step. What
// it relies on: a SchemeQp between two Steps changes no command. The oracle is a controller
// without the warm-up fed the same states: every command must be bit-identical (torques and the
// solution x), over a closed loop on the exact model (tests/control/closed_loop.h), for a
// position task at acceleration and at velocity level, a pose task and a task with the
// obstacle's rows. The loop's wiring (the warm-up runs, allocation-free) is in loop_alloc_test.cc.
#include <cstring>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "tests/control/closed_loop.h"

namespace lvi::control {
namespace {

bool SameBits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
}

// Runs `ticks` ticks of `file` (scheme overridden unless ""), the plain controller closing the
// loop; the warmed one gets SchemeQp(previous state, previous t) before each Step, as the loop
// does at a release. Returns the number of ticks whose commands differ in a bit.
int DifferingTicks(const std::string& file, const std::string& scheme, int ticks, int* warmed_ticks) {
  Scenario sc = LoadScenarioFile(std::string(LVI_SOURCE_DIR) + "/scenarios/" + file);
  if (!scheme.empty()) sc.scheme = scheme;
  Controller plain(sc), warmed(sc);
  testing::ExactPlant plant(plain.model());
  JointState s;
  const int n = static_cast<int>(sc.q0.size());
  s.q = Eigen::Map<const Eigen::VectorXd>(sc.q0.data(), n);
  s.qd = Eigen::VectorXd::Zero(n);
  JointState prev = s;
  const double dt = 1.0 / sc.rate_hz;
  int differ = 0;
  *warmed_ticks = 0;
  for (int k = 0; k < ticks; ++k) {
    const double t = k * dt;
    s.seq = k;
    if (k > 0) {
      warmed.SchemeQp(prev.q, prev.qd, t - dt);
      ++*warmed_ticks;
    }
    const Command& a = plain.Step(s, t);
    const Command& b = warmed.Step(s, t);
    if (!SameBits(a.tau, b.tau) || !SameBits(a.status.x, b.status.x)) ++differ;
    prev = s;
    const Eigen::VectorXd tau = a.tau;
    plant.Step(s.q, s.qd, tau, dt);
  }
  return differ;
}

struct Case {
  const char* file;
  const char* scheme;
};

TEST(Warm, SchemeQpBeforeEachStepLeavesEveryCommandBitIdentical) {
  const Case cases[] = {{"paper.toml", "man"}, {"paper.toml", "mvn"}, {"panda_line.toml", ""},
                        {"puma_obstacle.toml", ""}};
  for (const Case& c : cases) {
    int warmed = 0;
    EXPECT_EQ(DifferingTicks(c.file, c.scheme, 400, &warmed), 0) << c.file << " " << c.scheme;
    EXPECT_EQ(warmed, 399) << c.file;
  }
}

}  // namespace
}  // namespace lvi::control
