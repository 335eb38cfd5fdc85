// lvi/wire_view.h: the one checked conversion of raw bytes into a view, in its order (MAC,
// layout, joint count, decode, fields), with no allocation per message.
#include "lvi/wire_view.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/wire_check.h"
#include "tests/common/malloc_counter.h"

namespace lvi::wire {
namespace {

Key TestKey() {
  Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(3 * i + 1);
  return k;
}

constexpr int kN = 6;
const std::string kCh = "CH";

joint_state_t State(int n = kN) {
  joint_state_t m{};
  m.utime = 1000;
  m.seq = 7;
  m.publish_wall_utime = 99;
  m.num_joints = n;
  for (int i = 0; i < n; ++i) {
    m.q.push_back(0.1 * i);
    m.qd.push_back(-0.2 * i);
    m.tau.push_back(1.5 * i);
  }
  m.mode = joint_state_t::MODE_RUNNING;
  m.flags = joint_state_t::FLAG_AT_POSITION_LIMIT;
  m.last_command_seq = 6;
  m.active_session_id = 11;
  m.rejected_commands = 2;
  m.plant_session_id = 13;
  m.unauthenticated_commands = 3;
  return m;
}

joint_command_t Command(int n = kN) {
  joint_command_t m{};
  m.utime = 5;
  m.seq = 8;
  m.state_seq = 7;
  m.session_id = 11;
  m.publish_wall_utime = 100;
  m.plant_session_id = 13;
  m.num_joints = n;
  for (int i = 0; i < n; ++i) m.tau.push_back(-3.0 + i);
  return m;
}

control_status_t Status(int n = kN, const std::string& solver = "solved") {
  control_status_t m{};
  m.utime = 5;
  m.command_seq = 8;
  m.state_seq = 7;
  m.session_id = 11;
  m.scheme = "mvn";
  m.solver_status = solver;
  m.iterations = 4;
  m.kkt_residual = std::numeric_limits<double>::infinity();
  m.solve_us = 1.5;
  m.tick_us = 9.0;
  m.fallback = 1;
  m.ee_error = 0.01;
  m.num_joints = n;
  m.x.assign(static_cast<size_t>(n), 0.5);
  m.qdd.assign(static_cast<size_t>(n), 0.25);
  return m;
}

template <class Msg>
std::vector<uint8_t> Signed(const Authenticator& auth, const Msg& m) {
  std::vector<uint8_t> buf;
  EXPECT_GT(auth.EncodeSigned(kCh, m, buf), 0);
  return buf;
}

int Len(const std::vector<uint8_t>& b) { return static_cast<int>(b.size()); }

TEST(WireView, StateRoundTripsEveryField) {
  const Authenticator auth(TestKey());
  StateReader r(kN);
  const joint_state_t m = State();
  const auto b = Signed(auth, m);
  ASSERT_EQ(r.Read(auth, kCh, b.data(), Len(b)), ViewCheck::kOk);
  const JointStateView& v = r.view();
  EXPECT_EQ(v.utime_us, m.utime);
  EXPECT_EQ(v.seq, m.seq);
  EXPECT_EQ(v.publish_wall_utime_us, m.publish_wall_utime);
  EXPECT_EQ(v.num_joints, kN);
  for (int i = 0; i < kN; ++i) {
    EXPECT_EQ(v.q_rad[i], m.q[static_cast<size_t>(i)]);
    EXPECT_EQ(v.qd_rad_s[i], m.qd[static_cast<size_t>(i)]);
    EXPECT_EQ(v.tau_nm[i], m.tau[static_cast<size_t>(i)]);
  }
  EXPECT_EQ(v.mode, m.mode);
  EXPECT_EQ(v.flags, m.flags);
  EXPECT_EQ(v.last_command_seq, m.last_command_seq);
  EXPECT_EQ(v.active_session_id, m.active_session_id);
  EXPECT_EQ(v.rejected_commands, m.rejected_commands);
  EXPECT_EQ(v.plant_session_id, m.plant_session_id);
  EXPECT_EQ(v.unauthenticated_commands, m.unauthenticated_commands);
}

TEST(WireView, CommandAndStatusRoundTrip) {
  const Authenticator auth(TestKey());
  CommandReader c(kN);
  const auto cb = Signed(auth, Command());
  ASSERT_EQ(c.Read(auth, kCh, cb.data(), Len(cb)), ViewCheck::kOk);
  EXPECT_EQ(c.view().seq, 8);
  EXPECT_EQ(c.view().plant_session_id, 13);
  EXPECT_EQ(c.view().tau_nm[5], 2.0);
  StatusReader s(kN);
  const auto sb = Signed(auth, Status());
  ASSERT_EQ(s.Read(auth, kCh, sb.data(), Len(sb)), ViewCheck::kOk);
  EXPECT_EQ(s.view().scheme, "mvn");
  EXPECT_EQ(s.view().solver_status, "solved");
  EXPECT_TRUE(std::isinf(s.view().kkt_residual));  // +inf is a legitimate residual
  EXPECT_TRUE(s.view().fallback);
  EXPECT_EQ(s.view().qdd_rad_s2[kN - 1], 0.25);
}

// Each step rejects with its own reason, and the MAC comes first: a forged message with a
// lying length field is a MAC failure, not a layout one.
TEST(WireView, ReasonsInOrder) {
  const Authenticator auth(TestKey());
  const Authenticator other(Key{});
  StateReader r(kN);
  auto b = Signed(auth, State());
  EXPECT_EQ(r.Read(auth, kCh, b.data(), 10), ViewCheck::kTooShort);
  EXPECT_EQ(r.Read(auth, kCh, b.data(), Len(b) - 1), ViewCheck::kBadMac);
  EXPECT_EQ(r.Read(auth, "OTHER", b.data(), Len(b)), ViewCheck::kBadMac);
  const auto unsigned_b = Signed(Authenticator(), State());
  EXPECT_EQ(r.Read(auth, kCh, unsigned_b.data(), Len(unsigned_b)), ViewCheck::kUnsigned);

  // Insecure receiver: the later checks still run.
  const Authenticator insecure;
  auto lying = b;
  lying[kJointStateNumJointsOffset] = 0xff;  // num_joints < 0
  EXPECT_EQ(r.Read(insecure, kCh, lying.data(), Len(lying)), ViewCheck::kLayout);
  EXPECT_EQ(r.Read(auth, kCh, lying.data(), Len(lying)), ViewCheck::kBadMac);
  const auto five = Signed(auth, State(5));
  EXPECT_EQ(r.Read(auth, kCh, five.data(), Len(five)), ViewCheck::kJointCount);
  EXPECT_EQ(r.view().num_joints, 5);
  EXPECT_EQ(r.view().q_rad, nullptr);
  auto fp = b;
  fp[0] ^= 1;  // fingerprint
  EXPECT_EQ(r.Read(insecure, kCh, fp.data(), Len(fp)), ViewCheck::kDecode);
  joint_state_t nan = State();
  nan.tau[2] = std::nan("");
  const auto nb = Signed(auth, nan);
  EXPECT_EQ(r.Read(auth, kCh, nb.data(), Len(nb)), ViewCheck::kNonFinite);

  CommandReader c(kN);
  joint_command_t inf = Command();
  inf.tau[0] = std::numeric_limits<double>::infinity();
  const auto ib = Signed(auth, inf);
  EXPECT_EQ(c.Read(auth, kCh, ib.data(), Len(ib)), ViewCheck::kNonFinite);

  StatusReader s(kN);
  const auto bad_name = Signed(auth, Status(kN, std::string("so\x01ved")));
  EXPECT_EQ(s.Read(auth, kCh, bad_name.data(), Len(bad_name)), ViewCheck::kBadName);
  const auto long_name = Signed(auth, Status(kN, std::string(kMaxNameBytes + 1, 'a')));
  EXPECT_EQ(s.Read(auth, kCh, long_name.data(), Len(long_name)), ViewCheck::kLayout);
  const auto max_name = Signed(auth, Status(kN, std::string(kMaxNameBytes, 'a')));
  EXPECT_EQ(s.Read(auth, kCh, max_name.data(), Len(max_name)), ViewCheck::kOk);
  control_status_t st = Status();
  st.tick_us = std::nan("");
  const auto nt = Signed(auth, st);
  EXPECT_EQ(s.Read(auth, kCh, nt.data(), Len(nt)), ViewCheck::kNonFinite);
  for (int i = 0; i < static_cast<int>(ViewCheck::kCount); ++i) {
    EXPECT_STRNE(ToString(static_cast<ViewCheck>(i)), "unknown");
  }
}

// After construction no Read allocates, whatever the message: good, too long a name, another
// joint count (which would grow lcm-gen's arrays), a lying length.
TEST(WireView, ReadNeverAllocates) {
  ASSERT_TRUE(lvi::test::MallocIsInterposed());
  const Authenticator auth(TestKey());
  StateReader r(kN);
  CommandReader c(kN);
  StatusReader s(kN);
  const auto sb = Signed(auth, State());
  const auto s9 = Signed(auth, State(9));
  const auto cb = Signed(auth, Command());
  const auto c40 = Signed(auth, Command(40));
  const auto tb = Signed(auth, Status(kN, std::string(kMaxNameBytes, 'x')));
  const auto tb2 = Signed(auth, Status(kN, "ok"));
  const auto t9 = Signed(auth, Status(9));
  lvi::test::ArmAllocCounter(true);
  for (int k = 0; k < 100; ++k) {
    EXPECT_EQ(r.Read(auth, kCh, sb.data(), Len(sb)), ViewCheck::kOk);
    EXPECT_EQ(r.Read(auth, kCh, s9.data(), Len(s9)), ViewCheck::kJointCount);
    EXPECT_EQ(c.Read(auth, kCh, cb.data(), Len(cb)), ViewCheck::kOk);
    EXPECT_EQ(c.Read(auth, kCh, c40.data(), Len(c40)), ViewCheck::kJointCount);
    EXPECT_EQ(s.Read(auth, kCh, tb.data(), Len(tb)), ViewCheck::kOk);
    EXPECT_EQ(s.Read(auth, kCh, tb2.data(), Len(tb2)), ViewCheck::kOk);
    EXPECT_EQ(s.Read(auth, kCh, t9.data(), Len(t9)), ViewCheck::kJointCount);
  }
  lvi::test::ArmAllocCounter(false);
  EXPECT_EQ(lvi::test::AllocCount(), 0);
}

// A length longer than any lvi message is refused before any byte is read or hashed: the buffer
// here is 64 bytes and the claimed lengths up to 256 MB (LCM's largest reassembled message), so
// a reader that touched the claimed bytes would read far outside it (ASan, or a fault). The
// longest real message of each type (kMaxWireJoints joints) is still read to its MAC.
// An arm whose messages could not pass that bound is refused when the readers are made (at
// start-up: plant, controller, logger), with a line that says why; 64 joints still fit.
TEST(WireView, AnArmTooWideForTheBoundIsRefusedAtStartUp) {
  EXPECT_NO_THROW(StateReader{kMaxWireJoints});
  EXPECT_NO_THROW(CommandReader{kMaxWireJoints});
  EXPECT_NO_THROW(StatusReader{kMaxWireJoints});
  for (int n : {kMaxWireJoints + 1, 1000}) {
    try {
      StateReader r(n);
      ADD_FAILURE() << n << " joints accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("at most 64 joints"), std::string::npos) << e.what();
    }
    EXPECT_THROW(CommandReader{n}, std::invalid_argument);
    EXPECT_THROW(StatusReader{n}, std::invalid_argument);
  }
}

TEST(WireView, LongerThanAnyMessageIsRefusedUnread) {
  const Authenticator auth(TestKey());
  std::vector<uint8_t> small(64, 0x11);
  StateReader r(kN);
  CommandReader c(kN);
  StatusReader s(kN);
  for (const int len : {kMaxSignedBytes + 1, 65000, 200 * 1000 * 1000, 1 << 28}) {
    EXPECT_EQ(r.Read(auth, kCh, small.data(), len), ViewCheck::kTooLong) << len;
    EXPECT_EQ(c.Read(auth, kCh, small.data(), len), ViewCheck::kTooLong) << len;
    EXPECT_EQ(s.Read(auth, kCh, small.data(), len), ViewCheck::kTooLong) << len;
    EXPECT_EQ(s.Read(Authenticator(), kCh, small.data(), len), ViewCheck::kTooLong) << len;
    EXPECT_TRUE(IsAuthFailure(ViewCheck::kTooLong));
  }
  const auto widest = Signed(auth, State(kMaxWireJoints));
  ASSERT_LE(static_cast<int>(widest.size()), kMaxSignedBytes);
  EXPECT_EQ(r.Read(auth, kCh, widest.data(), static_cast<int>(widest.size())), ViewCheck::kJointCount);
  const auto widest_status = Signed(auth, Status(kMaxWireJoints, std::string(kMaxNameBytes, 'a')));
  ASSERT_LE(static_cast<int>(widest_status.size()), kMaxSignedBytes);
  EXPECT_EQ(s.Read(auth, kCh, widest_status.data(), static_cast<int>(widest_status.size())),
            ViewCheck::kJointCount);
}

}  // namespace
}  // namespace lvi::wire
