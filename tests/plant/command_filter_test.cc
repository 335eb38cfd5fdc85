// Every rejection rule, the watchdog's switch to safe mode and back, and the hold law.
#include "plant/command_filter.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "model/arm_model.h"

namespace lvi::plant {
namespace {

class CommandFilterTest : public ::testing::Test {
 protected:
  CommandFilterTest() : dut_(6), tau_(6, 1.0) {}

  wire::JointCommandView Cmd(int64_t seq, int64_t session = 42) {
    wire::JointCommandView v;
    v.seq = seq;
    v.state_seq = seq;
    v.session_id = session;
    v.num_joints = static_cast<int32_t>(tau_.size());
    v.tau_nm = tau_.data();
    return v;
  }

  CommandFilter dut_;
  std::vector<double> tau_;
};

TEST_F(CommandFilterTest, StartsWaitingWithZeroTorque) {
  EXPECT_EQ(dut_.mode(), Mode::kWaiting);
  EXPECT_EQ(dut_.last_seq(), -1);
  EXPECT_EQ(dut_.active_session(), 0);
  EXPECT_EQ(dut_.tau().norm(), 0.0);
  EXPECT_EQ(dut_.Update(10.0), Mode::kWaiting);  // the watchdog needs a session to fire
}

TEST_F(CommandFilterTest, AcceptsAValidCommand) {
  EXPECT_EQ(dut_.Offer(Cmd(0), 0.0), RejectReason::kNone);
  EXPECT_EQ(dut_.mode(), Mode::kRunning);
  EXPECT_EQ(dut_.active_session(), 42);
  EXPECT_EQ(dut_.last_seq(), 0);
  EXPECT_EQ(dut_.tau()[3], 1.0);
  EXPECT_EQ(dut_.counters().accepted, 1);
  EXPECT_EQ(dut_.counters().sessions, 1);
}

TEST_F(CommandFilterTest, RejectsWrongJointCount) {
  wire::JointCommandView c = Cmd(0);
  c.num_joints = 7;
  EXPECT_EQ(dut_.Offer(c, 0.0), RejectReason::kJointCount);
  c = Cmd(0);
  c.tau_nm = nullptr;  // a reader's kJointCount view: the count only, no array
  EXPECT_EQ(dut_.Offer(c, 0.0), RejectReason::kJointCount);
  EXPECT_EQ(dut_.counters().by_reason[static_cast<size_t>(RejectReason::kJointCount)], 2);
  EXPECT_EQ(dut_.mode(), Mode::kWaiting);
}

TEST_F(CommandFilterTest, RejectsNanAndInfAndKeepsLastGood) {
  ASSERT_EQ(dut_.Offer(Cmd(0), 0.0), RejectReason::kNone);
  tau_[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(dut_.Offer(Cmd(1), 0.001), RejectReason::kNonFinite);
  tau_[2] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(dut_.Offer(Cmd(2), 0.002), RejectReason::kNonFinite);
  EXPECT_EQ(dut_.tau()[2], 1.0);  // the last good command stays in force
  EXPECT_EQ(dut_.last_seq(), 0);
  EXPECT_EQ(dut_.counters().rejected, 2);
  EXPECT_EQ(dut_.counters().by_reason[static_cast<size_t>(RejectReason::kNonFinite)], 2);
}

TEST_F(CommandFilterTest, RejectsStaleAndDuplicateSequenceNumbers) {
  ASSERT_EQ(dut_.Offer(Cmd(5), 0.0), RejectReason::kNone);
  EXPECT_EQ(dut_.Offer(Cmd(5), 0.001), RejectReason::kDuplicateSeq);
  EXPECT_EQ(dut_.Offer(Cmd(3), 0.001), RejectReason::kStaleSeq);
  EXPECT_EQ(dut_.Offer(Cmd(7), 0.001), RejectReason::kNone);  // gaps are fine (lost packets)
  EXPECT_EQ(dut_.counters().by_reason[static_cast<size_t>(RejectReason::kDuplicateSeq)], 1);
  EXPECT_EQ(dut_.counters().by_reason[static_cast<size_t>(RejectReason::kStaleSeq)], 1);
  EXPECT_EQ(dut_.last_seq(), 7);
}

TEST_F(CommandFilterTest, RejectsOtherSessionWhileActiveOneIsAlive) {
  ASSERT_EQ(dut_.Offer(Cmd(0, 42), 0.0), RejectReason::kNone);
  EXPECT_EQ(dut_.Offer(Cmd(100, 77), 0.001), RejectReason::kWrongSession);
  EXPECT_EQ(dut_.Offer(Cmd(1, 0), 0.001), RejectReason::kWrongSession);  // 0 is never valid
  EXPECT_EQ(dut_.active_session(), 42);
  EXPECT_EQ(dut_.counters().by_reason[static_cast<size_t>(RejectReason::kWrongSession)], 2);
  EXPECT_EQ(dut_.Offer(Cmd(1, 42), 0.002), RejectReason::kNone);
}

TEST_F(CommandFilterTest, WatchdogFiresAfterTimeoutAndNewSessionTakesOver) {
  ASSERT_EQ(dut_.Offer(Cmd(0, 42), 0.0), RejectReason::kNone);
  EXPECT_EQ(dut_.Update(0.019), Mode::kRunning);
  EXPECT_EQ(dut_.Update(0.0201), Mode::kSafe);
  EXPECT_EQ(dut_.counters().watchdog_trips, 1);
  EXPECT_EQ(dut_.Update(1.0), Mode::kSafe);
  EXPECT_EQ(dut_.counters().watchdog_trips, 1);
  // A new controller session takes over; its seq starts anywhere.
  EXPECT_EQ(dut_.Offer(Cmd(0, 99), 1.0), RejectReason::kNone);
  EXPECT_EQ(dut_.mode(), Mode::kRunning);
  EXPECT_EQ(dut_.active_session(), 99);
  EXPECT_EQ(dut_.counters().sessions, 2);
  // The old session is now the wrong one.
  EXPECT_EQ(dut_.Offer(Cmd(10, 42), 1.001), RejectReason::kWrongSession);
}

TEST_F(CommandFilterTest, SameSessionRecoversFromSafeWithNewerSeq) {
  ASSERT_EQ(dut_.Offer(Cmd(0), 0.0), RejectReason::kNone);
  ASSERT_EQ(dut_.Update(0.5), Mode::kSafe);
  EXPECT_EQ(dut_.Offer(Cmd(0), 0.5), RejectReason::kDuplicateSeq);
  EXPECT_EQ(dut_.mode(), Mode::kSafe);
  EXPECT_EQ(dut_.Offer(Cmd(1), 0.5), RejectReason::kNone);
  EXPECT_EQ(dut_.mode(), Mode::kRunning);
}

TEST_F(CommandFilterTest, ConfigurableTimeout) {
  FilterSettings s;
  s.watchdog_timeout = 0.1;
  CommandFilter dut(6, s);
  ASSERT_EQ(dut.Offer(Cmd(0), 0.0), RejectReason::kNone);
  EXPECT_EQ(dut.Update(0.05), Mode::kRunning);
  EXPECT_EQ(dut.Update(0.11), Mode::kSafe);
  s.watchdog_timeout = 0.0;
  EXPECT_THROW(CommandFilter(6, s), std::invalid_argument);
  EXPECT_THROW(CommandFilter(0), std::invalid_argument);
}

// Hellos (docs/SECURITY.md, "Sessions and freshness"): the challenge states echo.
class HelloTest : public CommandFilterTest {
 protected:
  wire::JointCommandView Hello(int64_t session) {
    wire::JointCommandView v = Cmd(-1, session);
    v.state_seq = -1;
    v.flags = wire::kCommandFlagHello;
    for (double& t : tau_) t = 0.0;
    return v;
  }
};

TEST_F(HelloTest, SetsTheChallengeAndNothingElse) {
  EXPECT_EQ(dut_.challenge(), 0);
  EXPECT_EQ(dut_.Offer(Hello(77), 0.0), RejectReason::kNone);
  EXPECT_EQ(dut_.challenge(), 77);
  EXPECT_EQ(dut_.mode(), Mode::kWaiting);      // no torque in force, no watchdog
  EXPECT_EQ(dut_.active_session(), 0);
  EXPECT_EQ(dut_.last_seq(), -1);
  EXPECT_EQ(dut_.counters().accepted, 0);
  EXPECT_EQ(dut_.counters().hellos, 1);
  tau_.assign(6, 1.0);
  EXPECT_EQ(dut_.Offer(Cmd(0, 77), 0.0), RejectReason::kNone);  // its first command: takeover
  EXPECT_EQ(dut_.challenge(), 77);
  EXPECT_EQ(dut_.active_session(), 77);
}

TEST_F(HelloTest, ALiveSessionKeepsTheChallenge) {
  EXPECT_EQ(dut_.Offer(Cmd(0, 42), 0.0), RejectReason::kNone);
  EXPECT_EQ(dut_.challenge(), 42);  // a takeover makes the session the challenge
  EXPECT_EQ(dut_.Offer(Hello(99), 0.001), RejectReason::kWrongSession);
  EXPECT_EQ(dut_.challenge(), 42);
  EXPECT_EQ(dut_.Offer(Hello(42), 0.002), RejectReason::kNone);  // its own: no change
  EXPECT_EQ(dut_.challenge(), 42);
  EXPECT_EQ(dut_.last_seq(), 0);
  EXPECT_EQ(dut_.mode(), Mode::kRunning);
  EXPECT_EQ(dut_.last_accept_time(), 0.0);  // a hello does not feed the watchdog
}

TEST_F(HelloTest, AfterTheWatchdogANewControllerMayAnnounceAndTakeOver) {
  EXPECT_EQ(dut_.Offer(Cmd(0, 42), 0.0), RejectReason::kNone);
  EXPECT_EQ(dut_.Update(1.0), Mode::kSafe);
  EXPECT_EQ(dut_.Offer(Hello(99), 1.0), RejectReason::kNone);
  EXPECT_EQ(dut_.challenge(), 99);
  tau_.assign(6, 1.0);
  EXPECT_EQ(dut_.Offer(Cmd(0, 99), 1.001), RejectReason::kNone);
  EXPECT_EQ(dut_.active_session(), 99);
  // The replaced session is retired: its recorded hello cannot take the challenge back, not
  // even after the new session's watchdog fired.
  EXPECT_EQ(dut_.Update(2.0), Mode::kSafe);
  EXPECT_EQ(dut_.Offer(Hello(42), 2.0), RejectReason::kRetiredSession);
  EXPECT_EQ(dut_.challenge(), 99);
}

TEST_F(HelloTest, ZeroSessionOrAnotherPlantRunIsRefused) {
  CommandFilter f(6, FilterSettings{0.02, 5});
  wire::JointCommandView h = Hello(77);
  h.plant_session_id = 6;
  EXPECT_EQ(f.Offer(h, 0.0), RejectReason::kWrongPlant);
  h.plant_session_id = 0;  // a controller that has seen no state yet
  EXPECT_EQ(f.Offer(h, 0.0), RejectReason::kNone);
  EXPECT_EQ(f.Offer(Hello(0), 0.0), RejectReason::kWrongSession);
  EXPECT_EQ(f.challenge(), 77);
}

}  // namespace
}  // namespace lvi::plant
