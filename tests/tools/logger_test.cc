// Logger over in-process LCM (memq://): every message reaches the event log, good ones
// reach the metrics, bad ones (truncated, wrong fingerprint, wrong size, NaN, lying length
// fields) are counted as rejected per channel and never crash it; the event log reads back
// with lcm::LogFile; the CSV has one row per command.
#include <gtest/gtest.h>

#include "lvi/wire_auth.h"
#include "lvi/wire_check.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/task_target_t.hpp"
#include "metrics/logger.h"
#include "metrics/model_limits.h"
#include "metrics/run_metrics.h"

namespace lvi::tools {
namespace {

namespace fs = std::filesystem;

Limits SixJointLimits() {
  Limits l;
  l.q_min.assign(6, -3.0);
  l.q_max.assign(6, 3.0);
  l.qd_max.assign(6, 2.0);
  l.qdd_max.assign(6, 20.0);
  l.tau_max.assign(6, 100.0);
  return l;
}

template <typename T>
std::vector<uint8_t> Encode(const T& msg) {
  std::vector<uint8_t> buf(static_cast<size_t>(msg.getEncodedSize()));
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

lvi::joint_state_t MakeState(int64_t seq, int n = 6) {
  lvi::joint_state_t s{};
  s.utime = 1000 * seq;
  s.seq = seq;
  s.publish_wall_utime = 1700000000000000 + 1000 * seq;
  s.num_joints = n;
  s.q.assign(static_cast<size_t>(n), 0.1);
  s.qd.assign(static_cast<size_t>(n), 0.0);
  s.tau.assign(static_cast<size_t>(n), 1.0);
  s.mode = lvi::joint_state_t::MODE_RUNNING;
  s.flags = 0;
  s.last_command_seq = seq - 1;
  s.active_session_id = 99;  // MakeCommand's session is in force
  s.rejected_commands = 0;
  return s;
}

lvi::joint_command_t MakeCommand(int64_t seq) {
  lvi::joint_command_t c{};
  c.utime = 1000 * seq;
  c.seq = seq;
  c.state_seq = seq;
  c.session_id = 99;
  c.publish_wall_utime = 1700000000000000 + 1000 * seq + 200;
  c.num_joints = 6;
  c.tau.assign(6, 2.0);
  return c;
}

lvi::control_status_t MakeStatus(int64_t seq) {
  lvi::control_status_t s{};
  s.utime = 1000 * seq;
  s.command_seq = seq;
  s.state_seq = seq;
  s.session_id = 99;
  s.scheme = "mtn";
  s.solver_status = "solved";
  s.iterations = 30;
  s.kkt_residual = 1e-10;
  s.solve_us = 80.0;
  s.tick_us = 150.0;
  s.ee_error = 2e-5;
  s.num_joints = 6;
  s.x.assign(6, 0.0);
  s.qdd.assign(6, 0.0);
  return s;
}

class LoggerTest : public ::testing::Test {
 protected:
  LoggerTest() : lcm_("memq://"), metrics_(SixJointLimits()) {
    dir_ = fs::temp_directory_path() /
           ("lvi_logger_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    settings_.event_log_path = (dir_ / "events.lcmlog").string();
    settings_.csv_path = (dir_ / "ticks.csv").string();
  }
  ~LoggerTest() override { fs::remove_all(dir_); }

  void Publish(const std::string& channel, const std::vector<uint8_t>& bytes) {
    ASSERT_EQ(lcm_.publish(channel, bytes.data(), static_cast<unsigned>(bytes.size())), 0);
    published_.push_back({channel, bytes});
  }
  void Drain() {
    while (lcm_.handleTimeout(0) > 0) {
    }
  }
  // Events in the event log (-1 if it cannot be read).
  long EventsInLog() const {
    lcm::LogFile log(settings_.event_log_path, "r");
    if (!log.good()) return -1;
    long events = 0;
    while (log.readNextEvent() != nullptr) ++events;
    return events;
  }

  struct Sent {
    std::string channel;
    std::vector<uint8_t> bytes;
  };
  lcm::LCM lcm_;
  RunMetrics metrics_;
  LoggerSettings settings_;
  fs::path dir_;
  std::vector<Sent> published_;
};

TEST_F(LoggerTest, GoodTrafficReachesMetricsLogAndCsv) {
  ASSERT_TRUE(lcm_.good());
  {
    Logger dut(lcm_, metrics_, settings_);
    for (int k = 0; k < 20; ++k) {
      Publish(kStateChannel, Encode(MakeState(k)));
      Publish(kCommandChannel, Encode(MakeCommand(k)));
      Publish(kStatusChannel, Encode(MakeStatus(k)));
    }
    Publish("SOME_OTHER_CHANNEL", {1, 2, 3});
    Drain();
    dut.Finish();
    EXPECT_EQ(dut.messages_received(), 61);
    EXPECT_EQ(dut.handler_errors(), 0);
    EXPECT_EQ(dut.event_log_errors(), 0);
    EXPECT_EQ(dut.channels().at(kStateChannel).received, 20);
    EXPECT_EQ(dut.channels().at("SOME_OTHER_CHANNEL").received, 1);
  }
  EXPECT_EQ(metrics_.ticks(), 20);
  EXPECT_EQ(metrics_.states_received(), 20);
  EXPECT_EQ(metrics_.statuses_received(), 20);
  EXPECT_EQ(metrics_.messages_lost(), 0);
  const auto j = metrics_.Summary({});
  EXPECT_DOUBLE_EQ(j["timing_us"]["latency"]["p50"].get<double>(), 200.0);
  EXPECT_DOUBLE_EQ(j["timing_us"]["period"]["max"].get<double>(), 1000.0);
  EXPECT_DOUBLE_EQ(j["ee_error_max_m"].get<double>(), 2e-5);

  // Event log round trip: every published message, in order, byte for byte.
  lcm::LogFile log(settings_.event_log_path, "r");
  ASSERT_TRUE(log.good());
  size_t i = 0;
  for (const lcm::LogEvent* e = log.readNextEvent(); e != nullptr; e = log.readNextEvent(), ++i) {
    ASSERT_LT(i, published_.size());
    EXPECT_EQ(e->channel, published_[i].channel);
    ASSERT_EQ(static_cast<size_t>(e->datalen), published_[i].bytes.size());
    EXPECT_EQ(0, std::memcmp(e->data, published_[i].bytes.data(), published_[i].bytes.size()));
    EXPECT_GT(e->timestamp, 0);
  }
  EXPECT_EQ(i, published_.size());

  // CSV: header + one row per command.
  std::ifstream csv(settings_.csv_path);
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 1 + 20);
}

// Forged traffic on many channel names: the per-channel map stops at 64 names, the rest is
// counted under "(other)"; every message is still logged.
TEST_F(LoggerTest, ChannelCountersAreBounded) {
  ASSERT_TRUE(lcm_.good());
  Logger dut(lcm_, metrics_, settings_);
  constexpr int kNames = 500;
  for (int k = 0; k < kNames; ++k) Publish("FORGED_" + std::to_string(k), {1, 2, 3});
  Drain();
  dut.Finish();
  EXPECT_EQ(dut.messages_received(), kNames);
  EXPECT_LE(dut.channels().size(), 64u);
  int64_t total = 0;
  for (const auto& [name, c] : dut.channels()) total += c.received;
  EXPECT_EQ(total, kNames);
  ASSERT_EQ(dut.channels().count("(other)"), 1u);
  EXPECT_GT(dut.channels().at("(other)").received, kNames - 64);
  EXPECT_EQ(dut.channels().at("FORGED_0").received, 1);  // the first names keep their own entry
}

TEST_F(LoggerTest, BadMessagesAreRejectedPerChannelAndStillLogged) {
  Logger dut(lcm_, metrics_, settings_);
  Publish(kStateChannel, Encode(MakeState(0)));

  auto truncated = Encode(MakeState(1));
  truncated.resize(truncated.size() - 5);
  Publish(kStateChannel, truncated);                          // size
  Publish(kStateChannel, Encode(MakeState(2, 7)));            // 7 joints: size
  auto nan_state = MakeState(3);
  nan_state.qd[2] = std::numeric_limits<double>::quiet_NaN();
  Publish(kStateChannel, Encode(nan_state));                  // non-finite
  Publish(kStateChannel, Encode(MakeCommand(0)));             // wrong type on the channel

  auto wrong_fp = Encode(MakeCommand(0));
  wrong_fp[0] ^= 0xFF;                                        // fingerprint
  Publish(kCommandChannel, wrong_fp);
  auto inf_cmd = MakeCommand(1);
  inf_cmd.tau[0] = std::numeric_limits<double>::infinity();
  Publish(kCommandChannel, Encode(inf_cmd));

  auto st = Encode(MakeStatus(0));
  auto st_trunc = st;
  st_trunc.resize(st.size() / 2);
  Publish(kStatusChannel, st_trunc);
  // A status whose scheme length field is 0 (lcm-gen would read "len - 1" bytes) ...
  auto st_zero = st;
  st_zero[40] = st_zero[41] = st_zero[42] = st_zero[43] = 0;
  Publish(kStatusChannel, st_zero);
  // ... and one that claims 2^31-1 joints at the end.
  auto st_huge = st;
  const size_t nj = st_huge.size() - lvi::kMacFieldBytes - 16 * 6 - 4;
  st_huge[nj] = 0x7F;
  st_huge[nj + 1] = st_huge[nj + 2] = st_huge[nj + 3] = 0xFF;
  Publish(kStatusChannel, st_huge);
  Publish(kStatusChannel, {});                                // empty

  Drain();
  dut.Finish();
  EXPECT_EQ(dut.handler_errors(), 0);
  EXPECT_EQ(dut.channels().at(kStateChannel).received, 5);
  EXPECT_EQ(dut.channels().at(kStateChannel).rejected, 4);
  EXPECT_EQ(dut.channels().at(kCommandChannel).rejected, 2);
  EXPECT_EQ(dut.channels().at(kStatusChannel).rejected, 4);
  EXPECT_EQ(metrics_.rejected(Channel::kState), 4);
  EXPECT_EQ(metrics_.rejected(Channel::kCommand), 2);
  EXPECT_EQ(metrics_.rejected(Channel::kStatus), 4);
  EXPECT_EQ(metrics_.states_received(), 1);
  EXPECT_EQ(metrics_.ticks(), 0);
  EXPECT_TRUE(metrics_.diverged());  // the NaN state
  const auto j = metrics_.Summary({});
  EXPECT_EQ(j["rejected"]["state"]["non_finite"], 1);
  EXPECT_EQ(j["rejected"]["state"]["size"], 3);
  EXPECT_EQ(j["rejected"]["command"]["decode"], 1);
  EXPECT_EQ(j["rejected"]["command"]["non_finite"], 1);
  EXPECT_EQ(j["rejected"]["status"]["decode"], 4);

  // Still, every message is in the event log.
  dut.Flush();
  EXPECT_EQ(EventsInLog(), static_cast<long>(published_.size()));
}

// A message of exactly the right size whose num_joints field lies: lcm-gen's decoder would
// resize its arrays to that count before reading them (-1 throws, 2^31-1 allocates 16 GB).
// The logger checks the field itself and counts these as size rejections. (Values that
// cannot exhaust memory even if the check regresses: -1 and 1000.)
TEST_F(LoggerTest, LyingJointCountIsRejectedBeforeDecode) {
  Logger dut(lcm_, metrics_, settings_);
  auto set_count = [](std::vector<uint8_t> b, size_t offset, int32_t n) {
    const auto u = static_cast<uint32_t>(n);
    b[offset] = static_cast<uint8_t>(u >> 24);
    b[offset + 1] = static_cast<uint8_t>(u >> 16);
    b[offset + 2] = static_cast<uint8_t>(u >> 8);
    b[offset + 3] = static_cast<uint8_t>(u);
    return b;
  };
  const auto state = Encode(MakeState(0));
  const auto command = Encode(MakeCommand(0));
  for (int32_t lie : {-1, 1000}) {
    Publish(kStateChannel, set_count(state, lvi::kJointStateNumJointsOffset, lie));
    Publish(kCommandChannel, set_count(command, lvi::kJointCommandNumJointsOffset, lie));
  }
  Drain();
  dut.Finish();
  EXPECT_EQ(dut.handler_errors(), 0);
  const auto j = metrics_.Summary({});
  EXPECT_EQ(j["rejected"]["state"]["size"], 2);
  EXPECT_EQ(j["rejected"]["command"]["size"], 2);
  EXPECT_EQ(metrics_.states_received(), 0);
}

// A second controller (an impostor) on the command channel while the plant applies session 99:
// the plant rejects its commands by session, so its over-limit torques are not torque
// violations of the run. They are logged and counted as foreign-session commands; the genuine
// session's ticks, sequence and timing are untouched.
lvi::joint_state_t RunningState(int64_t seq, int64_t active_session, int32_t mode) {
  lvi::joint_state_t s = MakeState(seq);
  s.active_session_id = active_session;
  s.mode = mode;
  return s;
}

lvi::joint_command_t CommandOf(int64_t session, int64_t seq, double tau) {
  lvi::joint_command_t c = MakeCommand(seq);
  c.session_id = session;
  c.tau.assign(6, tau);
  return c;
}

constexpr int64_t kGenuine = 99;
constexpr int64_t kImpostor = 0x5eedbad;

TEST_F(LoggerTest, ImpostorCommandsAreForeignNotTorqueViolations) {
  constexpr int kTicks = 30, kImpostorCommands = 25;
  {
    Logger dut(lcm_, metrics_, settings_);
    for (int k = 0; k < kTicks; ++k) {
      Publish(kStateChannel, Encode(RunningState(k, kGenuine, lvi::joint_state_t::MODE_RUNNING)));
      Publish(kCommandChannel, Encode(CommandOf(kGenuine, k, 2.0)));
      Publish(kStatusChannel, Encode(MakeStatus(k)));
      if (k >= 3 && k < 3 + kImpostorCommands) {
        Publish(kCommandChannel, Encode(CommandOf(kImpostor, k - 3, 150.0)));  // > tau_max 100
        auto st = MakeStatus(k - 3);
        st.session_id = kImpostor;
        Publish(kStatusChannel, Encode(st));
      }
    }
    Drain();
    dut.Finish();
    EXPECT_EQ(dut.handler_errors(), 0);
    EXPECT_EQ(dut.foreign_session_commands(), kImpostorCommands);
    EXPECT_EQ(dut.foreign_session_statuses(), kImpostorCommands);
    EXPECT_EQ(dut.channels().at(kCommandChannel).received, kTicks + kImpostorCommands);
    EXPECT_EQ(dut.channels().at(kCommandChannel).rejected, 0);
  }
  EXPECT_EQ(metrics_.torque().ticks, 0);
  EXPECT_EQ(metrics_.ticks(), kTicks);
  EXPECT_EQ(metrics_.messages_lost(), 0);
  EXPECT_EQ(metrics_.statuses_lost(), 0);
  EXPECT_FALSE(metrics_.diverged());
  EXPECT_DOUBLE_EQ(metrics_.max_abs_torque()[0], 2.0);
  const auto j = metrics_.Summary({});
  EXPECT_EQ(j["messages"]["command_sessions"], 1);
  EXPECT_EQ(j["limit_violations"]["torque"], 0);
  // The impostor's commands are still in the event log, every one.
  EXPECT_EQ(EventsInLog(), static_cast<long>(published_.size()));
}

// The same over-limit commands when the plant holds in safe mode (watchdog fired, a new session
// may take over): they are the commands the plant will apply, so they count.
TEST_F(LoggerTest, NewSessionInSafeModeIsTheAppliedOne) {
  Logger dut(lcm_, metrics_, settings_);
  for (int k = 0; k < 5; ++k) {
    Publish(kStateChannel, Encode(RunningState(k, kGenuine, lvi::joint_state_t::MODE_RUNNING)));
    Publish(kCommandChannel, Encode(CommandOf(kGenuine, k, 2.0)));
  }
  // The genuine controller dies; the plant's watchdog fires; a new session (77) takes over.
  Publish(kStateChannel, Encode(RunningState(5, kGenuine, lvi::joint_state_t::MODE_SAFE)));
  Publish(kCommandChannel, Encode(CommandOf(77, 0, 150.0)));
  for (int k = 6; k < 10; ++k) {
    Publish(kStateChannel, Encode(RunningState(k, 77, lvi::joint_state_t::MODE_RUNNING)));
    Publish(kCommandChannel, Encode(CommandOf(77, k - 5, 150.0)));
    // A late command of the old session is foreign now.
    Publish(kCommandChannel, Encode(CommandOf(kGenuine, k, 2.0)));
  }
  Drain();
  dut.Finish();
  EXPECT_EQ(dut.foreign_session_commands(), 4);
  EXPECT_EQ(metrics_.ticks(), 10);
  EXPECT_EQ(metrics_.torque().ticks, 5);  // session 77's five commands
  EXPECT_EQ(metrics_.Summary({})["messages"]["command_sessions"], 2);
}

// Before any state, and with states that name no active session (0), nothing is foreign.
TEST_F(LoggerTest, NoActiveSessionKnownNothingIsForeign) {
  Logger dut(lcm_, metrics_, settings_);
  Publish(kCommandChannel, Encode(CommandOf(kImpostor, 0, 150.0)));
  Publish(kStateChannel, Encode(RunningState(0, 0, lvi::joint_state_t::MODE_RUNNING)));
  Publish(kCommandChannel, Encode(CommandOf(kImpostor, 1, 150.0)));
  Drain();
  dut.Finish();
  EXPECT_EQ(dut.foreign_session_commands(), 0);
  EXPECT_EQ(metrics_.torque().ticks, 2);
}

TEST_F(LoggerTest, UnwritableOutputThrowsWithThePath) {
  settings_.event_log_path = "/nonexistent-dir/x.lcmlog";
  try {
    Logger dut(lcm_, metrics_, settings_);
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.lcmlog"), std::string::npos);
  }
}

}  // namespace
}  // namespace lvi::tools

namespace lvi::tools {
namespace {

wire::Key LoggerKey() {
  wire::Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(200 - i);
  return k;
}

template <typename T>
std::vector<uint8_t> Signed(const wire::Authenticator& auth, const std::string& ch, const T& msg) {
  std::vector<uint8_t> buf;
  EXPECT_GT(auth.EncodeSigned(ch, msg, buf), 0);
  return buf;
}

// With a key, the logger's metrics see only authenticated messages: a keyless sender's states,
// commands and statuses (well formed, unsigned or with a wrong MAC), including seq values built
// to overflow the loss counters, are logged and counted apart, and the genuine run's ticks,
// loss and sessions are those of a run without them.
TEST_F(LoggerTest, WithAKeyOnlyAuthenticatedMessagesReachTheMetrics) {
  const wire::Authenticator auth(LoggerKey());
  const wire::Authenticator other(wire::Key{1, 2, 3});  // another key
  settings_.auth = auth;
  Logger dut(lcm_, metrics_, settings_);
  for (int64_t k = 0; k < 20; ++k) {
    Publish(kStateChannel, Signed(auth, kStateChannel, MakeState(k)));
    Publish(kCommandChannel, Signed(auth, kCommandChannel, MakeCommand(k)));
    Publish(kStatusChannel, Signed(auth, kStatusChannel, MakeStatus(k)));
    // Hostile, between the genuine messages: an unsigned state far ahead, a command with the
    // other key and seq near INT64_MAX, a status copied with its seq changed (MAC kept).
    Publish(kStateChannel, Encode(MakeState(k + (int64_t{1} << 62))));
    Publish(kCommandChannel, Signed(other, kCommandChannel, MakeCommand(INT64_MAX - k)));
    auto st = Signed(auth, kStatusChannel, MakeStatus(k));
    st[8 + 8] ^= 0x40;  // command_seq, after the fingerprint and utime
    Publish(kStatusChannel, st);
    // A genuine state signed for another channel (moved between channels).
    Publish(kStateChannel, Signed(auth, kCommandChannel, MakeState(k)));
  }
  Drain();
  dut.Finish();
  EXPECT_EQ(dut.handler_errors(), 0);
  EXPECT_EQ(metrics_.ticks(), 20);
  EXPECT_EQ(metrics_.messages_lost(), 0);
  EXPECT_EQ(metrics_.states_received(), 20);
  const auto j = metrics_.Summary({});
  EXPECT_EQ(j["messages"]["command_sessions"], 1);
  EXPECT_EQ(j["messages"]["statuses_lost"], 0);
  EXPECT_EQ(dut.auth().unsigned_mac, 20);
  EXPECT_EQ(dut.auth().bad_mac, 60);
  EXPECT_EQ(dut.channels().at(kStateChannel).unauthenticated, 40);
  EXPECT_EQ(dut.channels().at(kCommandChannel).unauthenticated, 20);
  EXPECT_EQ(dut.channels().at(kStatusChannel).unauthenticated, 20);
  // Everything is still in the event log.
  dut.Flush();
  EXPECT_EQ(EventsInLog(), static_cast<long>(published_.size()));
}

// Targets on LVI_TARGET: verified first, then checked as the controller checks them (session,
// numbers, seq), the session from the statuses. Expected counts are those of the messages
// sent, by construction.
TEST_F(LoggerTest, TargetsAreVerifiedAndCountedByReason) {
  const wire::Authenticator auth(LoggerKey());
  const wire::Authenticator other(wire::Key{1, 2, 3});
  settings_.auth = auth;
  Logger dut(lcm_, metrics_, settings_);
  const auto target = [](int64_t seq, int64_t session) {
    lvi::task_target_t m{};
    m.seq = seq;
    m.session_id = session;
    m.frame = "tcp";
    m.position[0] = 0.4;
    return m;
  };
  const auto status = [](int64_t seq, int64_t target_seq, int8_t state) {
    lvi::control_status_t s = MakeStatus(seq);
    s.target_seq = target_seq;
    s.target_state = state;
    return s;
  };
  Publish(kStatusChannel, Signed(auth, kStatusChannel, status(1, -1, 0)));
  Publish(kTargetChannel, Signed(auth, kTargetChannel, target(10, 99)));          // accepted
  Publish(kTargetChannel, Signed(auth, kTargetChannel, target(10, 99)));          // replay
  Publish(kTargetChannel, Signed(auth, kTargetChannel, target(9, 99)));           // older
  Publish(kTargetChannel, Signed(auth, kTargetChannel, target(11, 98)));          // stale session
  Publish(kTargetChannel, Encode(target(12, 99)));                                // no MAC
  Publish(kTargetChannel, Signed(other, kTargetChannel, target(13, 99)));         // another key
  lvi::task_target_t nan = target(14, 99);
  nan.position[1] = std::numeric_limits<double>::quiet_NaN();
  Publish(kTargetChannel, Signed(auth, kTargetChannel, nan));
  lvi::task_target_t neg = target(15, 99);
  neg.max_speed = -1.0;
  Publish(kTargetChannel, Signed(auth, kTargetChannel, neg));
  auto cut = Signed(auth, kTargetChannel, target(16, 99));
  cut.resize(cut.size() / 2);                                                     // truncated
  Publish(kTargetChannel, cut);
  Publish(kStatusChannel, Signed(auth, kStatusChannel, status(2, 10, 1)));
  Publish(kStatusChannel, Signed(auth, kStatusChannel, status(3, 10, 2)));       // reached
  Publish(kStatusChannel, Signed(auth, kStatusChannel, status(4, 10, 2)));       // still reached
  lvi::task_target_t rot = target(20, 99);
  rot.has_rotation = 1;
  rot.rotation[2] = 0.3;
  Publish(kTargetChannel, Signed(auth, kTargetChannel, rot));                     // accepted
  Publish(kStatusChannel, Signed(auth, kStatusChannel, status(5, 20, 3)));       // given up
  // A new controller session: its seqs start over (seq 5 < 20 is accepted), the old one's are stale.
  lvi::control_status_t other_session = status(6, -1, 0);
  other_session.session_id = 100;
  Publish(kStatusChannel, Signed(auth, kStatusChannel, other_session));
  Publish(kTargetChannel, Signed(auth, kTargetChannel, target(5, 100)));          // accepted
  Publish(kTargetChannel, Signed(auth, kTargetChannel, target(30, 99)));          // stale session
  Drain();
  dut.Finish();
  const TargetTally& t = dut.targets();
  EXPECT_EQ(dut.handler_errors(), 0);
  // No MAC, another key, truncated (the MAC covers the whole message, read from its end).
  EXPECT_EQ(t.unauthenticated, 3);
  EXPECT_EQ(dut.channels().at(kTargetChannel).unauthenticated, 3);
  EXPECT_EQ(t.malformed, 0);
  EXPECT_EQ(t.received, 9);
  EXPECT_EQ(t.accepted, 3);
  EXPECT_EQ(t.with_rotation, 1);
  EXPECT_EQ(t.out_of_order, 2);
  EXPECT_EQ(t.stale_session, 2);
  EXPECT_EQ(t.non_finite, 1);
  EXPECT_EQ(t.bad_limit, 1);
}

// Without a key (--insecure) hostile seq values reach the metrics, but no counter wraps: a jump
// from seq 0 to INT64_MAX and back counts as a saturated loss, never a negative one.
TEST_F(LoggerTest, LossCountersSaturateInsteadOfOverflowing) {
  Logger dut(lcm_, metrics_, settings_);
  Publish(kStateChannel, Encode(MakeState(0)));
  Publish(kCommandChannel, Encode(MakeCommand(0)));
  Publish(kStateChannel, Encode(MakeState(INT64_MAX)));
  Publish(kCommandChannel, Encode(MakeCommand(INT64_MAX)));
  Publish(kStatusChannel, Encode(MakeStatus(0)));
  Publish(kStatusChannel, Encode(MakeStatus(INT64_MAX)));
  Drain();
  EXPECT_EQ(metrics_.states_lost(), INT64_MAX - 1);
  // A plant restart (a new run id; no wall clock) and a second jump: the sum of the two gaps
  // saturates.
  for (int64_t seq : {int64_t{0}, INT64_MAX}) {
    lvi::joint_state_t s = MakeState(seq);
    s.plant_session_id = 2;
    s.publish_wall_utime = 0;
    Publish(kStateChannel, Encode(s));
  }
  Drain();
  dut.Finish();
  EXPECT_EQ(metrics_.states_lost(), INT64_MAX);
  EXPECT_EQ(metrics_.commands_lost(), INT64_MAX - 1);
  EXPECT_EQ(metrics_.statuses_lost(), INT64_MAX - 1);
  EXPECT_EQ(metrics_.messages_lost(), INT64_MAX);  // saturated, not wrapped to a negative count
  EXPECT_GE(metrics_.messages_lost(), 0);
}

// The CSV names each joint's unit: the UR5 on a rail (models/ur5/ur5_rail.urdf, one joint of type
// "prismatic" in the file) gets metres for that joint and radians for the six revolute ones.
TEST(LoggerCsvUnits, ThePrismaticRailJointsColumnsAreInMetres) {
  const std::string urdf = std::string(LVI_SOURCE_DIR) + "/models/ur5/ur5_rail.urdf";
  std::ifstream in(urdf);
  std::ostringstream file;
  file << in.rdbuf();
  const std::string text = file.str();
  int prismatic_in_file = 0;
  for (std::size_t p = text.find("type=\"prismatic\""); p != std::string::npos;
       p = text.find("type=\"prismatic\"", p + 1)) {
    ++prismatic_in_file;
  }
  ASSERT_EQ(prismatic_in_file, 1);
  const model::Model m = model::LoadUrdfFile(urdf);
  ASSERT_EQ(m.nq, 7);
  RunMetrics metrics(LimitsOf(m));
  const fs::path dir = fs::temp_directory_path() / ("lvi_logger_units_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  LoggerSettings settings;
  settings.csv_path = (dir / "ticks.csv").string();
  lcm::LCM lcm("memq://");
  { Logger dut(lcm, metrics, settings); }
  std::ifstream csv(settings.csv_path);
  std::string header;
  std::getline(csv, header);
  fs::remove_all(dir);
  auto has = [&header](const std::string& col) {
    return (header + ",").find("," + col + ",") != std::string::npos;
  };
  int metres = 0;
  for (int i = 0; i < m.nq; ++i) {
    const std::string k = std::to_string(i);
    const bool p = m.joint_type[static_cast<std::size_t>(i)] == model::JointType::kPrismatic;
    metres += p;
    EXPECT_EQ(has("q" + k + "_m") && has("qd" + k + "_m_s") && has("qdd" + k + "_m_s2") &&
                  has("tau_cmd" + k + "_n"),
              p)
        << "joint " << i << ": " << header;
    EXPECT_EQ(has("q" + k + "_rad") && has("qd" + k + "_rad_s") && has("qdd" + k + "_rad_s2") &&
                  has("tau_cmd" + k + "_nm"),
              !p)
        << "joint " << i << ": " << header;
  }
  EXPECT_EQ(metres, prismatic_in_file);
}

}  // namespace
}  // namespace lvi::tools
