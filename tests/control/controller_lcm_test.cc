// The controller's LCM adapter: state checks (size, finite, order), republished states,
// command/status translation and an encode/decode round trip.
#include "controller/lcm/controller_lcm.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace lvi::control {
namespace {

lvi::joint_state_t MakeState(int64_t seq, int n = 6) {
  lvi::joint_state_t m{};
  m.utime = 1000 * seq;
  m.seq = seq;
  m.publish_wall_utime = 42;
  m.num_joints = n;
  m.q.assign(static_cast<size_t>(n), 0.1);
  m.qd.assign(static_cast<size_t>(n), -0.2);
  m.tau.assign(static_cast<size_t>(n), 0.0);
  m.mode = lvi::joint_state_t::MODE_RUNNING;
  m.flags = 0;
  m.last_command_seq = seq - 1;
  m.active_session_id = 7;
  m.rejected_commands = 0;
  m.plant_session_id = 11;
  return m;
}

class StateDecoderTest : public ::testing::Test {
 protected:
  StateDecoder dut_{6};
  JointState out_;
  StateMeta meta_;
};

TEST_F(StateDecoderTest, AcceptsAGoodState) {
  lvi::joint_state_t m = MakeState(3);
  m.q[2] = 1.5;
  ASSERT_EQ(dut_.Decode(m, out_, meta_), StateCheck::kAccepted);
  EXPECT_EQ(out_.seq, 3);
  EXPECT_DOUBLE_EQ(out_.t, 0.003);
  EXPECT_EQ(out_.q.size(), 6);
  EXPECT_EQ(out_.q[2], 1.5);
  EXPECT_EQ(out_.qd[0], -0.2);
  EXPECT_EQ(meta_.utime, 3000);
  EXPECT_EQ(meta_.publish_wall_utime, 42);
  EXPECT_EQ(meta_.active_session_id, 7);
  EXPECT_EQ(dut_.last_seq(), 3);
  EXPECT_EQ(dut_.counters().accepted, 1);
}

// Freshness by challenge (docs/SECURITY.md): a decoder with a challenge accepts only states that
// echo it, whatever their seq and plant run; nothing else about the decoder changes.
TEST(StateDecoderChallenge, AcceptsOnlyStatesThatEchoItsChallenge) {
  StateDecoder dut(6, 0x1234);
  JointState out;
  StateMeta meta;
  lvi::joint_state_t m = MakeState(300);
  m.challenge = 0x999;  // a recording: answered another controller
  EXPECT_EQ(dut.Decode(m, out, meta), StateCheck::kWrongChallenge);
  m.challenge = 0;      // the plant has not heard any hello yet
  EXPECT_EQ(dut.Decode(m, out, meta), StateCheck::kWrongChallenge);
  EXPECT_EQ(dut.counters().wrong_challenge, 2);
  EXPECT_EQ(dut.counters().rejected, 2);
  EXPECT_EQ(dut.last_seq(), -1);          // nothing accepted, no plant run locked
  EXPECT_EQ(dut.plant_session(), 0);
  m = MakeState(5);                       // an older seq, but answering this challenge
  m.challenge = 0x1234;
  ASSERT_EQ(dut.Decode(m, out, meta), StateCheck::kAccepted);
  EXPECT_EQ(out.seq, 5);
  EXPECT_EQ(meta.challenge, 0x1234);
  m = MakeState(6);
  m.challenge = 0x999;
  EXPECT_EQ(dut.Decode(m, out, meta), StateCheck::kWrongChallenge);
  EXPECT_EQ(out.seq, 5);                  // left unchanged
}

TEST_F(StateDecoderTest, RejectsWrongSizes) {
  lvi::joint_state_t m = MakeState(0, 7);
  EXPECT_EQ(dut_.Decode(m, out_, meta_), StateCheck::kSize);
  m = MakeState(0);
  m.qd.pop_back();
  EXPECT_EQ(dut_.Decode(m, out_, meta_), StateCheck::kSize);
  m = MakeState(0);
  m.tau.push_back(1.0);
  EXPECT_EQ(dut_.Decode(m, out_, meta_), StateCheck::kSize);
  m = MakeState(0);
  m.num_joints = 5;
  EXPECT_EQ(dut_.Decode(m, out_, meta_), StateCheck::kSize);
  EXPECT_EQ(dut_.counters().size, 4);
  EXPECT_EQ(dut_.counters().rejected, 4);
  EXPECT_EQ(out_.q.size(), 0);  // untouched
}

TEST_F(StateDecoderTest, RejectsNonFinite) {
  for (double bad : {NAN, INFINITY, -INFINITY}) {
    lvi::joint_state_t m = MakeState(1);
    m.q[4] = bad;
    EXPECT_EQ(dut_.Decode(m, out_, meta_), StateCheck::kNonFinite);
    m = MakeState(1);
    m.qd[0] = bad;
    EXPECT_EQ(dut_.Decode(m, out_, meta_), StateCheck::kNonFinite);
  }
  EXPECT_EQ(dut_.counters().non_finite, 6);
  EXPECT_EQ(dut_.last_seq(), -1);
  // A NaN in the reported (applied) torque is not a control input: accepted.
  lvi::joint_state_t m = MakeState(1);
  m.tau[0] = NAN;
  EXPECT_EQ(dut_.Decode(m, out_, meta_), StateCheck::kAccepted);
}

TEST_F(StateDecoderTest, RejectsDuplicatesAndOutOfOrder) {
  ASSERT_EQ(dut_.Decode(MakeState(5), out_, meta_), StateCheck::kAccepted);
  EXPECT_EQ(dut_.Decode(MakeState(5), out_, meta_), StateCheck::kDuplicate);
  EXPECT_EQ(dut_.Decode(MakeState(4), out_, meta_), StateCheck::kOutOfOrder);
  EXPECT_EQ(dut_.Decode(MakeState(-1), out_, meta_), StateCheck::kOutOfOrder);
  EXPECT_EQ(out_.seq, 5);
  EXPECT_EQ(dut_.Decode(MakeState(9), out_, meta_), StateCheck::kAccepted);  // gaps are fine
  EXPECT_EQ(out_.seq, 9);
  const StateDecoderCounters& c = dut_.counters();
  EXPECT_EQ(c.duplicate, 1);
  EXPECT_EQ(c.out_of_order, 2);
  EXPECT_EQ(c.rejected, 3);
  EXPECT_EQ(c.accepted, 2);
  dut_.Reset();
  EXPECT_EQ(dut_.Decode(MakeState(0), out_, meta_), StateCheck::kAccepted);
}

TEST_F(StateDecoderTest, RepublishedStateIsNotADuplicate) {
  ASSERT_EQ(dut_.Decode(MakeState(2), out_, meta_), StateCheck::kAccepted);
  lvi::joint_state_t m = MakeState(2);
  m.flags = lvi::joint_state_t::FLAG_REPUBLISHED;
  EXPECT_EQ(dut_.Decode(m, out_, meta_), StateCheck::kRepublished);
  EXPECT_EQ(dut_.counters().republished, 1);
  EXPECT_EQ(dut_.counters().rejected, 0);
}

// Random states that reach the decoder: well-formed encodings (the real fingerprint and layout,
// so lcm-gen's decode succeeds) with random joint counts, NaN/Inf and huge values, seq moves
// (back, equal, forward, negative) and plant run ids. Each verdict is compared with an
// independent statement of the rules written here (controller_lcm.h's list), message by message.
// (It replaced a test of raw random bytes that never passed LCM's fingerprint check, so its
// "0 accepted" could not fail.) Mutations that turn it red (tried): the plant-run comparison
// removed from StateDecoder::Decode (message 19: out_of_order instead of wrong_plant), the qd
// finiteness check removed (message 151: accepted instead of non_finite).
TEST_F(StateDecoderTest, RandomWellFormedStatesGetTheDocumentedVerdict) {
  std::uint64_t seed = 99;
  auto next = [&seed]() {
    seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
    return seed >> 33;
  };
  auto value = [&]() {
    const auto r = next() % 100;
    if (r < 4) return std::numeric_limits<double>::quiet_NaN();
    if (r < 7) return (r % 2 ? 1.0 : -1.0) * std::numeric_limits<double>::infinity();
    if (r < 9) return 1e300;
    return (static_cast<double>(next() % 20001) - 10000.0) * 1e-3;
  };
  int64_t last = -1, plant = 0;
  int counts[8] = {};
  for (int k = 0; k < 4000; ++k) {
    lvi::joint_state_t m = MakeState(0);
    const int n = next() % 10 == 0 ? 5 + static_cast<int>(next() % 3) : 6;  // mostly 6
    m.num_joints = n;
    m.q.resize(static_cast<size_t>(n));
    m.qd.resize(static_cast<size_t>(n));
    m.tau.resize(static_cast<size_t>(n));
    bool finite = true;
    for (int i = 0; i < n; ++i) {
      const bool rare = next() % 20 == 0;
      m.q[static_cast<size_t>(i)] = rare ? value() : 0.01 * i;
      m.qd[static_cast<size_t>(i)] = next() % 20 == 0 ? value() : -0.02 * i;
      finite = finite && std::isfinite(m.q[static_cast<size_t>(i)]) &&
               std::isfinite(m.qd[static_cast<size_t>(i)]);
    }
    const int64_t step = static_cast<int64_t>(next() % 7) - 2;  // -2 .. 4
    m.seq = next() % 50 == 0 ? -1 - static_cast<int64_t>(next() % 5) : std::max<int64_t>(0, last) + step;
    m.plant_session_id = next() % 25 == 0 ? static_cast<int64_t>(next() % 3) : 11;  // 0, 1, 2 rarely
    m.flags = next() % 10 == 0 ? lvi::joint_state_t::FLAG_REPUBLISHED : 0;
    m.utime = 1000 * std::max<int64_t>(0, m.seq);
    // Through the bytes, as the receive thread sees it.
    std::vector<uint8_t> buf(static_cast<size_t>(m.getEncodedSize()));
    ASSERT_EQ(m.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
    lvi::joint_state_t d{};
    ASSERT_EQ(d.decode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
    // The rules, in order.
    StateCheck want;
    if (n != 6) {
      want = StateCheck::kSize;
    } else if (!finite) {
      want = StateCheck::kNonFinite;
    } else if (m.plant_session_id == 0 || (plant != 0 && m.plant_session_id != plant)) {
      want = StateCheck::kWrongPlant;
    } else if (m.seq < 0 || (last >= 0 && m.seq < last)) {
      want = StateCheck::kOutOfOrder;
    } else if (last >= 0 && m.seq == last) {
      want = (m.flags & lvi::joint_state_t::FLAG_REPUBLISHED) ? StateCheck::kRepublished
                                                             : StateCheck::kDuplicate;
    } else {
      want = StateCheck::kAccepted;
    }
    const StateCheck got = dut_.Decode(d, out_, meta_);
    ASSERT_EQ(got, want) << "message " << k << ": got " << ToString(got) << ", want " << ToString(want);
    ++counts[static_cast<int>(got)];
    if (got == StateCheck::kAccepted) {
      last = m.seq;
      plant = m.plant_session_id;
      ASSERT_EQ(out_.q.size(), 6);
      ASSERT_TRUE(out_.q.allFinite() && out_.qd.allFinite());
    }
  }
  // Every verdict was reached, so the comparison above covered each rule.
  for (StateCheck c : {StateCheck::kAccepted, StateCheck::kRepublished, StateCheck::kSize,
                       StateCheck::kNonFinite, StateCheck::kDuplicate, StateCheck::kOutOfOrder,
                       StateCheck::kWrongPlant}) {
    EXPECT_GT(counts[static_cast<int>(c)], 0) << ToString(c);
  }
  const auto& c = dut_.counters();
  EXPECT_EQ(c.rejected, c.size + c.non_finite + c.duplicate + c.out_of_order + c.wrong_plant);
}

TEST(CommandLcm, ToLcmAndBack) {
  Command c;
  c.t = 1.5;
  c.state_seq = 11;
  c.tau = Eigen::VectorXd::LinSpaced(6, -3.0, 3.0);
  c.status.scheme = "conventional_mtn";
  c.status.solver_used = true;
  c.status.solver_status_name = "solved";
  c.status.iterations = 17;
  c.status.kkt_residual = 1e-10;
  c.status.fallback = true;
  c.status.ee_position = Eigen::Vector3d(1, 2, 3);
  c.status.ee_reference = Eigen::Vector3d(1, 2, 4);
  c.status.ee_error = 1.0;
  c.status.x = Eigen::VectorXd::Constant(6, 0.5);
  c.status.qdd = Eigen::VectorXd::Constant(6, 0.25);
  CommandEnvelope env;
  env.utime = 1500000;
  env.seq = 3;
  env.session_id = 0x1234;
  env.publish_wall_utime = 99;
  env.tick_us = 12.5;
  env.deadline_misses = 2;
  env.rejected_states = 4;

  lvi::joint_command_t cm{};
  ToLcm(c, env, cm);
  EXPECT_EQ(cm.utime, 1500000);
  EXPECT_EQ(cm.seq, 3);
  EXPECT_EQ(cm.state_seq, 11);
  EXPECT_EQ(cm.session_id, 0x1234);
  EXPECT_EQ(cm.num_joints, 6);
  EXPECT_EQ(cm.tau[0], -3.0);
  // Round trip through the wire format.
  std::vector<uint8_t> buf(static_cast<size_t>(cm.getEncodedSize()));
  ASSERT_EQ(cm.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  lvi::joint_command_t back{};
  ASSERT_GE(back.decode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  Eigen::VectorXd tau;
  ASSERT_TRUE(FromLcm(back, 6, tau));
  EXPECT_EQ(tau, c.tau);
  EXPECT_FALSE(FromLcm(back, 7, tau));
  back.tau[2] = NAN;
  EXPECT_FALSE(FromLcm(back, 6, tau));

  lvi::control_status_t sm{};
  ToLcm(c, env, sm);
  EXPECT_EQ(sm.scheme, "conventional_mtn");
  EXPECT_EQ(sm.solver_status, "solved");
  EXPECT_EQ(sm.command_seq, 3);
  EXPECT_EQ(sm.state_seq, 11);
  EXPECT_EQ(sm.iterations, 17);
  EXPECT_EQ(sm.fallback, 1);
  EXPECT_EQ(sm.tick_us, 12.5);
  EXPECT_EQ(sm.deadline_misses, 2);
  EXPECT_EQ(sm.rejected_states, 4);
  EXPECT_EQ(sm.ee_reference[2], 4.0);
  EXPECT_EQ(sm.ee_error, 1.0);
  EXPECT_EQ(sm.num_joints, 6);
  EXPECT_EQ(sm.x[5], 0.5);
  EXPECT_EQ(sm.qdd[0], 0.25);
  c.status.solver_used = false;
  ToLcm(c, env, sm);
  EXPECT_EQ(sm.solver_status, "none");
}

TEST(CommandLcm, NeverSendsNaN) {
  Command c;
  c.tau = Eigen::VectorXd::Zero(6);
  c.tau[1] = NAN;
  c.status.x = Eigen::VectorXd::Zero(6);
  c.status.qdd = Eigen::VectorXd::Zero(6);
  lvi::joint_command_t cm{};
  ToLcm(c, CommandEnvelope(), cm);
  EXPECT_EQ(cm.tau[1], 0.0);
}

}  // namespace
}  // namespace lvi::control
