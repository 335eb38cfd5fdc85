// Controller::Step allocates nothing after construction: malloc, calloc, realloc, free, the
// aligned allocators and every operator new of this process are counted
// (tests/common/malloc_counter.cc) while Step runs, inside the controller, QP and model
// libraries as they ship: Eigen, the C++ library and glibc all allocate through them.
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "qp/schemes.h"
#include "tests/common/no_heap.h"
#include "tests/control/closed_loop.h"

namespace lvi::control {
namespace {

void* volatile g_sink = nullptr;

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
    long allocs = 0, frees = 0;
    for (int k = 1; k < 400; ++k) {
      const double t = 0.001 * k;
      if (k == 200) dut.InjectSolverFailureForTest(2);  // the fallback path too
      const Command* c = nullptr;
      const test::HeapUse h = test::NoHeap([&] { c = &dut.Step(k == 300 ? bad : st, t); });
      allocs += h.allocs;
      frees += h.frees;
      if (k != 300) plant.Step(st.q, st.qd, c->tau, 0.001);
    }
    EXPECT_EQ(allocs, 0) << GetParam() << " " << file << ": heap allocations in 399 ticks";
    EXPECT_EQ(frees, 0) << GetParam() << " " << file << ": frees in 399 ticks";
  }
}

// The Panda's pose task (scenarios/panda_line.toml: m = 6, n = 7, orientation rows, the closed-form
// dJ_pose/dt at velocity level) allocates nothing per tick either.
TEST_P(NoAlloc, PoseTaskStepAllocatesNothing) {
  Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_line.toml");
  s.scheme = GetParam();
  Controller dut(s);
  testing::ExactPlant plant(dut.model());
  JointState st;
  st.q = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), 7);
  st.qd = Eigen::VectorXd::Zero(7);
  dut.Step(st, 0.0);
  long allocs = 0, frees = 0;
  for (int k = 1; k < 400; ++k) {
    const Command* c = nullptr;
    const test::HeapUse h = test::NoHeap([&] { c = &dut.Step(st, 0.001 * k); });
    allocs += h.allocs;
    frees += h.frees;
    plant.Step(st.q, st.qd, c->tau, 0.001);
  }
  EXPECT_EQ(allocs, 0) << GetParam();
  EXPECT_EQ(frees, 0) << GetParam();
}

// Issue 22: waypoint and circle ticks, and streamed targets (SubmitTarget, accepted and rejected,
// the replan on the next Step, a replan in mid-move, a Reset in mid-move) allocate nothing.
TEST_P(NoAlloc, PathAndTargetTicksAllocateNothing) {
  for (const char* file : {"puma_waypoints.toml", "panda_circle.toml", "panda_targets.toml"}) {
    Scenario s = LoadScenarioFile(std::string(LVI_SOURCE_DIR "/scenarios/") + file);
    s.scheme = GetParam();
    Controller dut(s);
    const int n = dut.num_joints();
    testing::ExactPlant plant(dut.model());
    JointState st;
    st.q = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), n);
    st.qd = Eigen::VectorXd::Zero(n);
    dut.Step(st, 0.0);
    long allocs = 0, frees = 0;
    Target g;
    g.position = Eigen::Vector3d(0.35, 0.05, 0.45);
    Target hostile = g;
    hostile.position.x() = NAN;
    for (int k = 1; k < 1200; ++k) {
      const Command* c = nullptr;
      const test::HeapUse h = test::NoHeap([&] {
        if (k == 100 || k == 600) {  // a target at rest and one in mid-move
          g.seq = k;
          g.position.y() += 0.05;
          // A rotation for the pose task (panda_targets; the position tasks reject it).
          g.has_rotation = true;
          g.rotation = Eigen::Vector3d(0.0, 0.0, 0.002 * k);
          dut.SubmitTarget(g, s.frame.c_str());
          g.has_rotation = false;
          dut.SubmitTarget(g, s.frame.c_str());  // a replay
          dut.SubmitTarget(hostile, s.frame.c_str());
          dut.SubmitTarget(g, "no_such_frame");
        }
        if (k == 900) dut.Reset();  // a re-handshake in mid-move: the target in flight dropped
        c = &dut.Step(st, 0.001 * k);
      });
      allocs += h.allocs;
      frees += h.frees;
      plant.Step(st.q, st.qd, c->tau, 0.001);
    }
    EXPECT_EQ(allocs, 0) << GetParam() << " " << file;
    EXPECT_EQ(frees, 0) << GetParam() << " " << file;
    if (s.path == Scenario::Path::kTargets) {
      EXPECT_EQ(dut.counters().targets_accepted, 2) << "else this proves nothing";
      EXPECT_EQ(dut.counters().targets_received, 8);
      EXPECT_EQ(dut.counters().targets_given_up, 1) << "the drop at the Reset";
    }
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
  long allocs = 0;
  for (int k = 0; k < end; ++k) {
    const Command* c = nullptr;
    if (k >= start) {
      allocs += test::NoHeap([&] { c = &dut.Step(st, 0.001 * k); }).allocs;
    } else {
      c = &dut.Step(st, 0.001 * k);
    }
    plant.Step(st.q, st.qd, c->tau, 0.001);
  }
  EXPECT_EQ(allocs, 0) << GetParam();
  if (qp::IsConventional(qp::ParseScheme(GetParam()))) return;  // no QP, nothing to relax
  EXPECT_GT(dut.counters().relaxed_ticks, 100) << GetParam();  // else this proves nothing
}

// Issue 14: ticks with torque rows (scenarios/puma_torque.toml: MTN's joint 2 at its 45 N m
// limit) and with an obstacle row (scenarios/puma_obstacle.toml) allocate nothing, the whole run
// long, while the rows are active (checked, else this proves nothing).
TEST_P(NoAlloc, TorqueAndObstacleRowTicksAllocateNothing) {
  for (const char* file : {"puma_torque.toml", "puma_obstacle.toml"}) {
    Scenario s = LoadScenarioFile(std::string(LVI_SOURCE_DIR "/scenarios/") + file);
    s.scheme = GetParam();
    Controller dut(s);
    testing::ExactPlant plant(dut.model());
    JointState st;
    st.q = Eigen::Map<const Eigen::VectorXd>(s.q0.data(), 6);
    st.qd = Eigen::VectorXd::Zero(6);
    dut.Step(st, 0.0);
    long allocs = 0;
    const int steps = static_cast<int>(s.total_time() * s.rate_hz);
    for (int k = 1; k < steps; ++k) {
      const Command* c = nullptr;
      allocs += test::NoHeap([&] { c = &dut.Step(st, 0.001 * k); }).allocs;
      plant.Step(st.q, st.qd, c->tau, 0.001);
    }
    EXPECT_EQ(allocs, 0) << GetParam() << " " << file;
    // The rows were active (else a zero proves nothing): MTN at its joint-2 torque limit on
    // puma_torque; MAN and MVN within 5 mm of the obstacle's margin on puma_obstacle.
    const std::string scheme = GetParam();
    if (s.torque_rows && scheme == "mtn") {
      EXPECT_GE(dut.counters().max_tau_ratio, 1.0 - 1e-6) << file;
    }
    if (s.obstacle.enabled && (scheme == "man" || scheme == "mvn")) {
      EXPECT_LT(dut.counters().min_clearance, s.obstacle.radius + s.obstacle.margin + 0.005)
          << scheme << " " << file;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllSchemes, NoAlloc,
                         ::testing::Values("mtn", "iwt", "man", "mke", "mvn", "conventional_mtn",
                                           "pinv_man", "pinv_mvn"));

// The detectors work in this binary (so a zero above means something): glibc's own
// allocations, a plain malloc and an operator new reach the counter...
TEST(NoAllocSelfCheck, CounterSeesMallocAndNew) {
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

// ...and the counter sees the libraries' own heap calls, not only this file's: the Controller
// constructor (the model is moved in, so nothing allocates at this call site) sizes its Eigen
// workspaces inside lvi_control and lvi_qp.
TEST(NoAllocSelfCheck, CounterSeesTheLibrariesAllocations) {
  const Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/paper.toml");
  const model::Model m = model::LoadUrdfFile(LVI_DEFAULT_URDF);
  model::Model moved = m;
  const test::HeapUse h = test::NoHeap([&] { Controller dut(std::move(moved), s); });
  EXPECT_GT(h.allocs, 0);
}

}  // namespace
}  // namespace lvi::control
