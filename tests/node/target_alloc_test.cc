// Issue 22: receiving a target allocates nothing. ControllerNode::OnTargetBytes (the MAC, the
// layout check, the decode into storage reserved at construction, the session check,
// Controller::SubmitTarget), accepted and hostile, then the tick that plans it, with every
// malloc/new of the process counted (tests/common/malloc_counter.cc).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "controller/control/scenario.h"
#include "controller/lcm/controller_node.h"
#include "lvi/channels.h"
#include "lvi/task_target_t.hpp"
#include "tests/common/no_heap.h"

namespace lvi::control {
namespace {

TEST(TargetAlloc, ReceivingAndPlanningATargetAllocatesNothing) {
  const Scenario s = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_targets.toml");
  Controller ctl(s);
  wire::Key key{};
  for (size_t i = 0; i < key.size(); ++i) key[i] = static_cast<uint8_t>(5 * i + 1);
  NodeOptions o;
  o.session_id = 77;
  o.auth = wire::Authenticator(key);
  o.measure_timing = false;
  ControllerNode node(ctl, o);
  // Encoded before the measurement (the sender's side).
  std::vector<std::vector<uint8_t>> msgs;
  for (int k = 0; k < 6; ++k) {
    lvi::task_target_t m{};
    m.seq = k < 5 ? 10 + k : 11;        // the last one a replay of seq 11
    m.session_id = k == 3 ? 78 : 77;    // one stale
    m.frame = k == 4 ? "panda_link5_with_a_long_name_for_the_test" : s.frame;  // one unknown frame
    m.position[0] = 0.35;
    m.position[1] = 0.01 * k;
    m.position[2] = k == 2 ? std::nan("") : 0.45;  // one NaN
    msgs.emplace_back();
    o.auth.EncodeSigned(lvi::kTargetChannel, m, msgs.back());
  }
  lvi::joint_state_t st{};
  st.num_joints = 7;
  st.q = s.q0;
  st.qd.assign(7, 0.0);
  st.tau.assign(7, 0.0);
  st.plant_session_id = 1;
  st.challenge = node.session_id();  // the state answers this controller's challenge
  std::vector<uint8_t> sb;
  const int slen = o.auth.EncodeSigned(lvi::kStateChannel, st, sb);
  ASSERT_EQ(node.OnBytes(sb.data(), slen), StateEvent::kNew);
  node.Tick(0.0, 0, 0, nullptr);  // the first tick may size lazily-sized buffers
  long allocs = 0;
  for (int k = 0; k < 6; ++k) {
    allocs += test::NoHeap([&] {
                node.OnTargetBytes(msgs[static_cast<size_t>(k)].data(), static_cast<int>(msgs[static_cast<size_t>(k)].size()));
                node.Tick(0.001 * (k + 1), 0, 0, nullptr);
              }).allocs;
  }
  EXPECT_EQ(allocs, 0);
  EXPECT_EQ(ctl.counters().targets_accepted, 2);  // seq 10 and 11: else this proves little
  EXPECT_EQ(node.target_counters().stale, 1);
}

}  // namespace
}  // namespace lvi::control
