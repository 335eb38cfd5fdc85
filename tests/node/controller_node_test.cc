// ControllerNode (controller/lcm/controller_node.h) on its own: bytes in, command then status out.
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "controller/control/scenario.h"
#include "controller/lcm/controller_node.h"
#include "lvi/channels.h"
#include "lvi/wire_view.h"
#include "metrics/run_metrics.h"
#include "model/arm_model.h"
#include "sim/sim_runner.h"

namespace lvi::control {
namespace {

wire::Key TestKey() {
  wire::Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(7 * i + 3);
  return k;
}

struct Capture final : Publisher {
  int Publish(const std::string& channel, const uint8_t* data, int len) override {
    channels.push_back(channel);
    bytes.emplace_back(data, data + len);
    return 0;
  }
  std::vector<std::string> channels;
  std::vector<std::vector<uint8_t>> bytes;
};

lvi::joint_state_t StateMsg(const Scenario& sc, int64_t seq, int32_t flags) {
  lvi::joint_state_t m{};
  const int n = static_cast<int>(sc.q0.size());
  m.utime = seq * 1000;
  m.seq = seq;
  m.num_joints = n;
  m.q = sc.q0;
  m.qd.assign(static_cast<size_t>(n), 0.0);
  m.tau.assign(static_cast<size_t>(n), 0.0);
  m.flags = flags;
  m.plant_session_id = 7;
  m.challenge = 11;  // NodeBed's session id: the plant heard its hello
  return m;
}

std::vector<uint8_t> Signed(const wire::Authenticator& auth, const lvi::joint_state_t& m) {
  std::vector<uint8_t> buf;
  const int len = auth.EncodeSigned(lvi::kStateChannel, m, buf);
  buf.resize(static_cast<size_t>(len));
  return buf;
}

lvi::joint_command_t DecodeCommand(const std::vector<uint8_t>& b) {
  lvi::joint_command_t c{};
  EXPECT_EQ(c.decode(b.data(), 0, static_cast<int>(b.size())), static_cast<int>(b.size()));
  return c;
}

struct NodeBed {
  NodeBed() : sc(LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/paper.toml")), ctl(sc), node(ctl, Opts()) {}
  NodeOptions Opts() {
    NodeOptions o;
    o.session_id = 11;  // channels: the lvi/channels.h defaults
    o.auth = wire::Authenticator(TestKey());
    return o;
  }
  Scenario sc;
  Controller ctl;
  ControllerNode node;
};

// The command is published before the status, signed, and verifies with the key.
TEST(ControllerNode, TickPublishesTheCommandFirstThenTheStatus) {
  NodeBed b;
  const wire::Authenticator auth(TestKey());
  const auto bytes = Signed(auth, StateMsg(b.sc, 0, 0));
  ASSERT_EQ(b.node.OnBytes(bytes.data(), static_cast<int>(bytes.size())), StateEvent::kNew);
  Capture cap;
  b.node.Tick(0.0, 0, 0, &cap);
  ASSERT_EQ(cap.channels.size(), 2u);
  EXPECT_EQ(cap.channels[0], lvi::kCommandChannel);
  EXPECT_EQ(cap.channels[1], lvi::kStatusChannel);
  EXPECT_EQ(auth.Verify(lvi::kCommandChannel, cap.bytes[0].data(), static_cast<int>(cap.bytes[0].size())),
            wire::AuthCheck::kOk);
  EXPECT_EQ(DecodeCommand(cap.bytes[0]).state_seq, 0);
}

// Bytes that fail the MAC or the layout check are dropped and counted before any field is read.
TEST(ControllerNode, DropsBadMacAndBadLayoutBeforeDecoding) {
  NodeBed b;
  const wire::Authenticator other(wire::Key{});
  auto forged = Signed(other, StateMsg(b.sc, 0, 0));
  EXPECT_EQ(b.node.OnBytes(forged.data(), static_cast<int>(forged.size())), StateEvent::kDropped);
  EXPECT_EQ(b.node.receiver().unauthenticated(wire::AuthCheck::kBadMac), 1);
  lvi::joint_state_t huge = StateMsg(b.sc, 0, 0);
  auto bytes = Signed(wire::Authenticator(TestKey()), huge);
  // num_joints at byte 32 set to 2^31 - 1, then re-signed: a genuine MAC over a lying layout.
  const uint8_t big[4] = {0x7f, 0xff, 0xff, 0xff};
  std::memcpy(bytes.data() + 32, big, 4);
  ASSERT_TRUE(wire::Authenticator(TestKey()).Sign(lvi::kStateChannel, bytes.data(), static_cast<int>(bytes.size())));
  EXPECT_EQ(b.node.OnBytes(bytes.data(), static_cast<int>(bytes.size())), StateEvent::kDropped);
  EXPECT_EQ(b.node.receiver().malformed(), 1);
  EXPECT_EQ(b.node.receiver().counters().accepted, 0);
}

// The reasons through the checked reader are StateDecoder's, as before the reader: a signed,
// consistent state for another joint count is a `size` rejection (not malformed), a NaN in q a
// `non_finite` one, and a NaN only in the reported applied tau is accepted (not a control
// input; the reader itself says kNonFinite for it).
TEST(ControllerNode, ReaderVerdictsKeepTheDecoderReasons) {
  NodeBed b;
  const wire::Authenticator auth(TestKey());
  lvi::joint_state_t seven = StateMsg(b.sc, 0, 0);
  seven.num_joints = 7;
  seven.q.push_back(0.0);
  seven.qd.push_back(0.0);
  seven.tau.push_back(0.0);
  const auto s7 = Signed(auth, seven);
  EXPECT_EQ(b.node.OnBytes(s7.data(), static_cast<int>(s7.size())), StateEvent::kRejected);
  EXPECT_EQ(b.node.receiver().counters().size, 1);
  EXPECT_EQ(b.node.receiver().malformed(), 0);
  lvi::joint_state_t nan_q = StateMsg(b.sc, 0, 0);
  nan_q.q[2] = std::numeric_limits<double>::quiet_NaN();
  const auto sq = Signed(auth, nan_q);
  EXPECT_EQ(b.node.OnBytes(sq.data(), static_cast<int>(sq.size())), StateEvent::kRejected);
  EXPECT_EQ(b.node.receiver().counters().non_finite, 1);
  lvi::joint_state_t nan_tau = StateMsg(b.sc, 0, 0);
  nan_tau.tau[1] = std::numeric_limits<double>::quiet_NaN();
  const auto st = Signed(auth, nan_tau);
  EXPECT_EQ(b.node.OnBytes(st.data(), static_cast<int>(st.size())), StateEvent::kNew);
  EXPECT_EQ(b.node.receiver().counters().accepted, 1);
  EXPECT_EQ(b.node.receiver().counters().rejected, 2);
  EXPECT_EQ(b.node.receiver().verified(), 3);
  EXPECT_STREQ(ToString(StateEvent::kRejected), "rejected");
}

// A re-published state gets the last command again with the SAME seq and state_seq and the same
// torques; RunMetrics (the logger's core) therefore counts one tick, not two (the
// fault_twohost_same flake: 10502 vs 10501 ticks after a host stall).
TEST(ControllerNode, ResendKeepsTheSeqSoTheLoggerCountsOneTick) {
  NodeBed b;
  const wire::Authenticator auth(TestKey());
  Capture cap;
  const auto s0 = Signed(auth, StateMsg(b.sc, 0, 0));
  ASSERT_EQ(b.node.OnBytes(s0.data(), static_cast<int>(s0.size())), StateEvent::kNew);
  b.node.Tick(0.0, 0, 0, &cap);
  const auto rep = Signed(auth, StateMsg(b.sc, 0, lvi::joint_state_t::FLAG_REPUBLISHED));
  ASSERT_EQ(b.node.OnBytes(rep.data(), static_cast<int>(rep.size())), StateEvent::kRepublished);
  ASSERT_TRUE(b.node.Resend(&cap));
  ASSERT_EQ(cap.bytes.size(), 4u);
  const lvi::joint_command_t first = DecodeCommand(cap.bytes[0]);
  const lvi::joint_command_t again = DecodeCommand(cap.bytes[2]);
  EXPECT_EQ(again.seq, first.seq);
  EXPECT_EQ(again.state_seq, first.state_seq);
  EXPECT_EQ(again.tau, first.tau);
  EXPECT_EQ(b.node.counters().resent, 1);

  tools::MetricsSettings ms;
  ms.rate_hz = 1000.0;
  tools::RunMetrics metrics(tools::LimitsOf(model::LoadUrdfFile(b.sc.urdf)), ms);
  metrics.OnState(wire::ViewOf(StateMsg(b.sc, 0, 0)), 0);
  metrics.OnCommand(wire::ViewOf(first), 0);
  metrics.OnCommand(wire::ViewOf(again), 0);
  EXPECT_EQ(metrics.ticks(), 1);
}

}  // namespace
}  // namespace lvi::control
