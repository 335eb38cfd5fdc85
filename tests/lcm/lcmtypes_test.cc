// Round-trip encode/decode of every LCM type, plus rejection of truncated buffers and
// wrong fingerprints (the checks every adapter relies on).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_check.h"

namespace {

template <typename T>
std::vector<uint8_t> Encode(const T& msg) {
  std::vector<uint8_t> buf(static_cast<size_t>(msg.getEncodedSize()));
  EXPECT_EQ(msg.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return buf;
}

template <typename T>
T Decode(const std::vector<uint8_t>& buf) {
  T out;
  EXPECT_EQ(out.decode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return out;
}

lvi::joint_state_t MakeState() {
  lvi::joint_state_t s{};
  s.utime = 123456789;
  s.seq = 42;
  s.publish_wall_utime = 1765000000000000;
  s.num_joints = 6;
  for (int i = 0; i < 6; ++i) {
    s.q.push_back(0.1 * i - 0.3);
    s.qd.push_back(-0.05 * i);
    s.tau.push_back(10.0 * i + 0.25);
  }
  s.mode = lvi::joint_state_t::MODE_SAFE;
  s.flags = lvi::joint_state_t::FLAG_TORQUE_SATURATED | lvi::joint_state_t::FLAG_REPUBLISHED;
  s.last_command_seq = 41;
  s.active_session_id = 0x1234567890abcdefLL;
  s.rejected_commands = 3;
  return s;
}

TEST(LcmTypes, JointStateRoundTrip) {
  const auto s = MakeState();
  const auto r = Decode<lvi::joint_state_t>(Encode(s));
  EXPECT_EQ(r.utime, s.utime);
  EXPECT_EQ(r.seq, s.seq);
  EXPECT_EQ(r.publish_wall_utime, s.publish_wall_utime);
  EXPECT_EQ(r.num_joints, 6);
  EXPECT_EQ(r.q, s.q);
  EXPECT_EQ(r.qd, s.qd);
  EXPECT_EQ(r.tau, s.tau);
  EXPECT_EQ(r.mode, s.mode);
  EXPECT_EQ(r.flags, s.flags);
  EXPECT_EQ(r.last_command_seq, s.last_command_seq);
  EXPECT_EQ(r.active_session_id, s.active_session_id);
  EXPECT_EQ(r.rejected_commands, s.rejected_commands);
}

TEST(LcmTypes, JointCommandRoundTrip) {
  lvi::joint_command_t c{};
  c.utime = 5000;
  c.seq = 5;
  c.state_seq = 4;
  c.session_id = -77;
  c.publish_wall_utime = 99;
  c.num_joints = 3;
  c.tau = {1.5, -2.5, 1e300};
  const auto r = Decode<lvi::joint_command_t>(Encode(c));
  EXPECT_EQ(r.utime, c.utime);
  EXPECT_EQ(r.seq, c.seq);
  EXPECT_EQ(r.state_seq, c.state_seq);
  EXPECT_EQ(r.session_id, c.session_id);
  EXPECT_EQ(r.publish_wall_utime, c.publish_wall_utime);
  EXPECT_EQ(r.num_joints, 3);
  EXPECT_EQ(r.tau, c.tau);
}

TEST(LcmTypes, ControlStatusRoundTrip) {
  lvi::control_status_t st{};
  st.utime = 1;
  st.command_seq = 2;
  st.state_seq = 3;
  st.session_id = 4;
  st.scheme = "mtn";
  st.solver_status = "solved";
  st.iterations = 7;
  st.kkt_residual = 1e-12;
  st.solve_us = 0.8;
  st.tick_us = 4.5;
  st.fallback = 1;
  for (int i = 0; i < 3; ++i) {
    st.ee_position[i] = 0.1 * i;
    st.ee_reference[i] = 0.2 * i;
  }
  st.ee_error = 3e-5;
  st.deadline_misses = 9;
  st.rejected_states = 10;
  st.num_joints = 2;
  st.x = {0.5, -0.5};
  st.qdd = {0.25, -0.25};
  const auto r = Decode<lvi::control_status_t>(Encode(st));
  EXPECT_EQ(r.scheme, "mtn");
  EXPECT_EQ(r.solver_status, "solved");
  EXPECT_EQ(r.iterations, 7);
  EXPECT_EQ(r.kkt_residual, st.kkt_residual);
  EXPECT_EQ(r.solve_us, st.solve_us);
  EXPECT_EQ(r.tick_us, st.tick_us);
  EXPECT_EQ(r.fallback, 1);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(r.ee_position[i], st.ee_position[i]);
    EXPECT_EQ(r.ee_reference[i], st.ee_reference[i]);
  }
  EXPECT_EQ(r.ee_error, st.ee_error);
  EXPECT_EQ(r.deadline_misses, 9);
  EXPECT_EQ(r.rejected_states, 10);
  EXPECT_EQ(r.x, st.x);
  EXPECT_EQ(r.qdd, st.qdd);
}

TEST(LcmTypes, TruncatedBufferIsRejected) {
  const auto buf = Encode(MakeState());
  lvi::joint_state_t r{};
  for (size_t len : {size_t{0}, size_t{4}, size_t{8}, buf.size() / 2, buf.size() - 1}) {
    EXPECT_LT(r.decode(buf.data(), 0, static_cast<int>(len)), 0) << "length " << len;
  }
}

TEST(LcmTypes, WrongFingerprintIsRejected) {
  lvi::joint_command_t c{};
  c.num_joints = 1;
  c.tau = {1.0};
  const auto buf = Encode(c);
  lvi::joint_state_t wrong{};
  EXPECT_LT(wrong.decode(buf.data(), 0, static_cast<int>(buf.size())), 0);
}

// lvi/wire_check.h's offsets and sizes against the generated encoders, and a lying count.
TEST(LcmTypes, WireLayoutMatchesTheEncoders) {
  auto s = MakeState();
  auto sbuf = Encode(s);
  EXPECT_EQ(lvi::ReadInt32BigEndian(sbuf.data() + lvi::kJointStateNumJointsOffset), 6);
  EXPECT_EQ(s.getEncodedSize(), lvi::kJointStateFixedBytes + 6 * lvi::kJointStateBytesPerJoint);
  EXPECT_TRUE(lvi::JointStateLayoutOk(sbuf.data(), static_cast<int>(sbuf.size())));
  EXPECT_FALSE(lvi::JointStateLayoutOk(sbuf.data(), static_cast<int>(sbuf.size()) - 1));
  for (uint8_t b : {uint8_t{0xFF}, uint8_t{0x7F}}) {  // -1 and ~2^31 joints
    auto lie = sbuf;
    uint8_t* bytes = lie.data();
    ASSERT_NE(bytes, nullptr);
    bytes[lvi::kJointStateNumJointsOffset] = b;
    EXPECT_FALSE(lvi::JointStateLayoutOk(lie.data(), static_cast<int>(lie.size())));
  }
  lvi::joint_command_t c{};
  c.num_joints = 5;
  c.tau.assign(5, 0.5);
  auto cbuf = Encode(c);
  EXPECT_EQ(lvi::ReadInt32BigEndian(cbuf.data() + lvi::kJointCommandNumJointsOffset), 5);
  EXPECT_EQ(c.getEncodedSize(), lvi::kJointCommandFixedBytes + 5 * lvi::kJointCommandBytesPerJoint);
  EXPECT_TRUE(lvi::JointCommandLayoutOk(cbuf.data(), static_cast<int>(cbuf.size())));
}

TEST(LcmTypes, ChannelNames) {
  EXPECT_STREQ(lvi::kStateChannel, "LVI_STATE");
  EXPECT_STREQ(lvi::kCommandChannel, "LVI_COMMAND");
  EXPECT_STREQ(lvi::kStatusChannel, "LVI_CONTROL_STATUS");
}

}  // namespace
