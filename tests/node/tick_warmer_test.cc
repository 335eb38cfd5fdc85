// TickWarmer (controller/main/tick_warmer.h), the wire half of lvi_controller --warm: it must run
// the tick's own wire code on the tick's own data. The oracles are the node's: the command bytes
// the warm-up signs are the bytes ControllerNode published for that command (same encode, same
// MAC), the state it decodes is the one the node accepted, and a datagram whose MAC fails (the
// Authenticator's verdict) or that was never kept is not warmed. The loop's wiring (it runs,
// allocation-free) is in loop_alloc_test.cc.
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "controller/lcm/controller_node.h"
#include "controller/main/tick_warmer.h"
#include "lvi/channels.h"
#include "lvi/joint_state_t.hpp"

namespace lvi::control {
namespace {

wire::Key TestKey() {
  wire::Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(3 * i + 2);
  return k;
}

struct Capture final : Publisher {
  int Publish(const std::string& channel, const uint8_t* data, int len) override {
    if (channel == lvi::kCommandChannel) command.assign(data, data + len);
    return 0;
  }
  std::vector<uint8_t> command;
};

struct Bed {
  Bed() : sc(LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/paper.toml")), auth(TestKey()), ctl(sc), node(ctl, Opts()),
          warmer(static_cast<int>(sc.q0.size()), auth, lvi::kStateChannel, lvi::kCommandChannel) {}
  NodeOptions Opts() const {
    NodeOptions o;
    o.session_id = 11;
    o.auth = auth;
    return o;
  }
  // A signed state `seq` answering the node's challenge, q = q0 + 0.01 seq.
  std::vector<uint8_t> State(int64_t seq) const {
    lvi::joint_state_t m{};
    const auto n = sc.q0.size();
    m.utime = seq * 1000;
    m.seq = seq;
    m.num_joints = static_cast<int32_t>(n);
    m.q = sc.q0;
    for (double& q : m.q) q += 0.01 * static_cast<double>(seq);
    m.qd.assign(n, 0.0);
    m.tau.assign(n, 0.0);
    m.plant_session_id = 7;
    m.challenge = 11;
    std::vector<uint8_t> buf;
    buf.resize(static_cast<size_t>(auth.EncodeSigned(lvi::kStateChannel, m, buf)));
    return buf;
  }
  Scenario sc;
  wire::Authenticator auth;
  Controller ctl;
  ControllerNode node;
  TickWarmer warmer;
};

TEST(TickWarmer, SignsTheBytesTheNodeSentAndDecodesTheStateItAccepted) {
  Bed b;
  Capture out;
  for (int64_t seq = 0; seq < 3; ++seq) {
    const std::vector<uint8_t> st = b.State(seq);
    ASSERT_EQ(b.node.OnBytes(st.data(), static_cast<int>(st.size())), StateEvent::kNew);
    b.node.Tick(1e-3 * static_cast<double>(seq), 0, 0, &out);
    b.warmer.Remember(st.data(), static_cast<int>(st.size()));
    const lvi::joint_command_t before = b.node.command_msg();
    ASSERT_TRUE(b.warmer.Warm(b.node.command_msg()));
    ASSERT_EQ(b.warmer.command_bytes().size(), out.command.size());
    EXPECT_EQ(std::memcmp(b.warmer.command_bytes().data(), out.command.data(), out.command.size()), 0) << seq;
    EXPECT_EQ(b.warmer.reader().message().seq, b.node.receiver().state().seq);
    EXPECT_EQ(b.warmer.reader().message().q, std::vector<double>(b.node.receiver().state().q.data(),
                                                                 b.node.receiver().state().q.data() + 6));
    EXPECT_EQ(b.node.command_msg().seq, before.seq);  // the node's command is not touched
    EXPECT_EQ(b.node.receiver().counters().accepted, seq + 1);
  }
  EXPECT_EQ(b.warmer.warmed(), 3);
}

TEST(TickWarmer, ABadMacOrNoKeptStateIsNotWarmed) {
  Bed b;
  Capture out;
  std::vector<uint8_t> st = b.State(0);
  ASSERT_EQ(b.node.OnBytes(st.data(), static_cast<int>(st.size())), StateEvent::kNew);
  b.node.Tick(0.0, 0, 0, &out);
  EXPECT_FALSE(b.warmer.Warm(b.node.command_msg()));  // nothing kept yet
  st[40] ^= 1;  // one bit of the body: the Authenticator refuses it
  ASSERT_NE(b.auth.Verify(lvi::kStateChannel, st.data(), static_cast<int>(st.size())), wire::AuthCheck::kOk);
  b.warmer.Remember(st.data(), static_cast<int>(st.size()));
  EXPECT_FALSE(b.warmer.Warm(b.node.command_msg()));
  b.warmer.Remember(st.data(), static_cast<int>(st.size()) - 1);  // not a 6-joint state: not kept
  EXPECT_FALSE(b.warmer.Warm(b.node.command_msg()));
  EXPECT_EQ(b.warmer.warmed(), 0);
  EXPECT_THROW(TickWarmer(0, b.auth, lvi::kStateChannel, lvi::kCommandChannel), std::invalid_argument);
}

}  // namespace
}  // namespace lvi::control
