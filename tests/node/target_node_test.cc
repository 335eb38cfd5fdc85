// Issue 22: task_target_t through ControllerNode::OnTargetBytes (MAC first, layout, session id,
// then Controller::SubmitTarget). Hostile targets are counted and change nothing else: the
// commands of a node that received them are bit-identical to those of a node that did not.
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "controller/control/scenario.h"
#include "controller/lcm/controller_node.h"
#include "lvi/channels.h"
#include "lvi/task_target_t.hpp"
#include "lvi/wire_check.h"
#include "lvi/wire_view.h"
#include "tests/control/closed_loop.h"

namespace lvi::control {
namespace {

wire::Key TestKey(uint8_t salt = 3) {
  wire::Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(7 * i + salt);
  return k;
}

constexpr int64_t kSession = 4242;

lvi::task_target_t Msg(int64_t seq, double x, int64_t session = kSession) {
  lvi::task_target_t m{};
  m.seq = seq;
  m.session_id = session;
  m.frame = "panda_hand_tcp";
  m.position[0] = x;
  m.position[1] = 0.05;
  m.position[2] = 0.45;
  return m;
}

std::vector<uint8_t> Bytes(const wire::Authenticator& auth, const lvi::task_target_t& m) {
  std::vector<uint8_t> buf;
  const int len = auth.EncodeSigned(lvi::kTargetChannel, m, buf);
  buf.resize(static_cast<size_t>(len));
  return buf;
}

struct Bed {
  Bed() : sc(LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/panda_targets.toml")), ctl(sc), node(ctl, Opts()) {}
  static NodeOptions Opts() {
    NodeOptions o;
    o.session_id = kSession;
    o.auth = wire::Authenticator(TestKey());
    o.measure_timing = false;
    return o;
  }
  TargetEvent Send(const std::vector<uint8_t>& b) { return node.OnTargetBytes(b.data(), static_cast<int>(b.size())); }
  Scenario sc;
  Controller ctl;
  ControllerNode node;
};

TEST(TargetNode, LayoutCheckMatchesTheEncodedSize) {
  for (const char* frame : {"", "f", "panda_hand_tcp"}) {
    lvi::task_target_t m = Msg(1, 0.4);
    m.frame = frame;
    const auto b = Bytes(wire::Authenticator(TestKey()), m);
    EXPECT_TRUE(TaskTargetLayoutOk(b.data(), static_cast<int>(b.size()), wire::kMaxNameBytes)) << frame;
    EXPECT_FALSE(TaskTargetLayoutOk(b.data(), static_cast<int>(b.size()) - 1, wire::kMaxNameBytes));
    EXPECT_FALSE(TaskTargetLayoutOk(b.data(), static_cast<int>(b.size()) + 1, wire::kMaxNameBytes));
  }
}

TEST(TargetNode, HostileTargetsAreCountedAndChangeNothing) {
  Bed hostile, clean;
  const wire::Authenticator auth(TestKey());
  const auto good = Bytes(auth, Msg(10, 0.40));
  EXPECT_EQ(hostile.Send(good), TargetEvent::kAccepted);
  EXPECT_EQ(clean.Send(good), TargetEvent::kAccepted);

  // Each kind of hostile target, received by `hostile` only.
  EXPECT_EQ(hostile.Send(Bytes(wire::Authenticator(), Msg(11, 0.5))), TargetEvent::kUnauthenticated);  // no MAC
  EXPECT_EQ(hostile.Send(Bytes(wire::Authenticator(TestKey(9)), Msg(12, 0.5))), TargetEvent::kUnauthenticated);
  EXPECT_EQ(hostile.Send(good), TargetEvent::kRejected);                              // a replay
  EXPECT_EQ(hostile.Send(Bytes(auth, Msg(9, 0.5))), TargetEvent::kRejected);          // out of order
  EXPECT_EQ(hostile.Send(Bytes(auth, Msg(13, 0.5, kSession + 1))), TargetEvent::kStale);  // old session
  EXPECT_EQ(hostile.Send(Bytes(auth, Msg(14, std::nan("")))), TargetEvent::kRejected);    // NaN
  lvi::task_target_t unknown = Msg(15, 0.5);
  unknown.frame = "panda_link4";
  EXPECT_EQ(hostile.Send(Bytes(auth, unknown)), TargetEvent::kRejected);
  auto truncated = Bytes(auth, Msg(16, 0.5));
  truncated.resize(truncated.size() - 40);
  EXPECT_EQ(hostile.Send(truncated), TargetEvent::kUnauthenticated);  // the MAC no longer verifies
  // A correctly signed buffer whose string length lies: the layout check, after the MAC.
  auto lying = Bytes(auth, Msg(17, 0.5));
  lying[kTargetStringOffset + 3] = 60;  // frame length 60 (the buffer holds 15)
  ASSERT_TRUE(auth.Sign(lvi::kTargetChannel, lying.data(), static_cast<int>(lying.size())));
  EXPECT_EQ(hostile.Send(lying), TargetEvent::kMalformed);

  const NodeTargetCounters& nc = hostile.node.target_counters();
  EXPECT_EQ(nc.unauthenticated, 3);
  EXPECT_EQ(nc.stale, 1);
  EXPECT_EQ(nc.malformed, 1);
  const ControllerCounters& cc = hostile.ctl.counters();
  const auto n = [&](TargetReject why) { return cc.targets_rejected[static_cast<size_t>(why)]; };
  EXPECT_EQ(n(TargetReject::kOutOfOrder), 2);
  EXPECT_EQ(n(TargetReject::kNonFinite), 1);
  EXPECT_EQ(n(TargetReject::kUnknownFrame), 1);
  EXPECT_EQ(cc.targets_accepted, 1);

  // Both nodes answer the same states: bit-identical commands.
  const model::Model& m = hostile.ctl.model();
  testing::ExactPlant plant(m);
  JointState st;
  st.q = Eigen::Map<const Eigen::VectorXd>(hostile.sc.q0.data(), m.nq);
  st.qd = Eigen::VectorXd::Zero(m.nq);
  for (int k = 0; k < 1500; ++k) {
    const Command& a = hostile.ctl.Step(st, 0.001 * k);
    const Command& b = clean.ctl.Step(st, 0.001 * k);
    ASSERT_EQ(std::memcmp(a.tau.data(), b.tau.data(), sizeof(double) * static_cast<size_t>(m.nq)), 0) << k;
    ASSERT_EQ(a.status.target_seq, 10);
    plant.Step(st.q, st.qd, a.tau, 0.001);
  }
  EXPECT_EQ(hostile.ctl.counters().targets_reached, 1);  // and the good one was acted on
}

TEST(TargetNode, TheStatusCarriesTheTarget) {
  Bed b;
  const wire::Authenticator auth(TestKey());
  ASSERT_EQ(b.Send(Bytes(auth, Msg(21, 0.35))), TargetEvent::kAccepted);
  lvi::joint_state_t s{};
  s.num_joints = 7;
  s.q = b.sc.q0;
  s.qd.assign(7, 0.0);
  s.tau.assign(7, 0.0);
  s.plant_session_id = 1;
  s.challenge = b.node.session_id();  // the state answers this controller's challenge
  std::vector<uint8_t> buf;
  const int len = auth.EncodeSigned(lvi::kStateChannel, s, buf);
  ASSERT_EQ(b.node.OnBytes(buf.data(), len), StateEvent::kNew);
  b.node.Tick(0.0, 0, 0, nullptr);
  const lvi::control_status_t& st = b.node.status_msg();
  EXPECT_EQ(st.target_seq, 21);
  EXPECT_EQ(st.target_state, static_cast<int8_t>(TargetState::kMoving));
  // The TCP starts at (0.30689, 0, 0.48688): 0.05 + 0.05 + 0.037 away.
  EXPECT_NEAR(st.target_distance, std::sqrt(0.04311 * 0.04311 + 0.05 * 0.05 + 0.03688 * 0.03688), 1e-4);
  // And it survives the wire: encode, then the layout check of a status.
  std::vector<uint8_t> sb;
  const int slen = auth.EncodeSigned(lvi::kStatusChannel, st, sb);
  wire::StatusReader reader(7);
  ASSERT_EQ(reader.Read(auth, lvi::kStatusChannel, sb.data(), slen), wire::ViewCheck::kOk);
  EXPECT_EQ(reader.view().target_seq, 21);
  EXPECT_EQ(reader.view().target_state, 1);
}

}  // namespace
}  // namespace lvi::control
