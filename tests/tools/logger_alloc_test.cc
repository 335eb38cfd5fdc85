// Issue 15: the logger's per-message path (Logger::Handle: event log, checked reader, run
// metrics, CSV row) allocates nothing once warmed up. malloc, calloc, realloc and free are
// interposed (tests/common/malloc_counter.cc, which also replaces operator new/delete), so a
// std::string, a map node or a vector growth anywhere on the path counts, in our code, the C++
// library, LCM's event-log writer or glibc's stdio. No Eigen on this path (metrics/ uses plain
// arrays), so there is no Eigen guard to arm.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/task_target_t.hpp"
#include "lvi/wire_auth.h"
#include "lvi/wire_check.h"
#include "metrics/logger.h"
#include "metrics/run_metrics.h"
#include "tests/common/malloc_counter.h"

namespace lvi::tools {
namespace {

namespace fs = std::filesystem;
constexpr int kN = 6;

Limits SixJointLimits() {
  Limits l;
  l.q_min.assign(kN, -3.0);
  l.q_max.assign(kN, 3.0);
  l.qd_max.assign(kN, 2.0);
  l.qdd_max.assign(kN, 20.0);
  l.tau_max.assign(kN, 100.0);
  return l;
}

wire::Key TestKey() {
  wire::Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(7 * i + 5);
  return k;
}

struct Message {
  std::string channel;
  std::vector<uint8_t> bytes;
};

// Tick k of a well-behaved run (state, command, status), signed; every 10th tick the status
// carries another solver_status name and every 7th state is past a position limit (the violation
// paths), so that the metrics' less common branches run too.
void AppendTick(const wire::Authenticator& auth, int64_t k, std::vector<Message>& out) {
  lvi::joint_state_t s{};
  s.utime = 1000 * k;
  s.seq = k;
  s.publish_wall_utime = 1700000000000000 + 1000 * k;
  s.num_joints = kN;
  s.q.assign(kN, 0.1 + 1e-4 * static_cast<double>(k));
  if (k % 7 == 0) s.q[2] = 3.5;  // past q_max
  s.qd.assign(kN, 0.01);
  s.tau.assign(kN, 1.0);
  s.mode = lvi::joint_state_t::MODE_RUNNING;
  s.last_command_seq = k - 1;
  s.active_session_id = 77;
  s.plant_session_id = 5;
  lvi::joint_command_t c{};
  c.utime = 1000 * k;
  c.seq = k;
  c.state_seq = k;
  c.session_id = 77;
  c.publish_wall_utime = s.publish_wall_utime + 150;
  c.plant_session_id = 5;
  c.num_joints = kN;
  c.tau.assign(kN, 2.0);
  lvi::control_status_t st{};
  st.utime = c.utime;
  st.command_seq = k;
  st.state_seq = k;
  st.session_id = 77;
  st.scheme = "mvn";
  st.solver_status = k % 10 == 0 ? "max_iterations_of_the_solver" : "solved";  // > 15 chars: heap-held
  st.iterations = 5;
  st.kkt_residual = 1e-10;
  st.solve_us = 3.0;
  st.tick_us = 20.0;
  st.ee_error = 1e-4;
  st.num_joints = kN;
  st.x.assign(kN, 0.0);
  st.qdd.assign(kN, 0.0);
  auto add = [&](const std::string& channel, const auto& msg) {
    std::vector<uint8_t> b;
    b.resize(static_cast<size_t>(auth.EncodeSigned(channel, msg, b)));
    out.push_back({channel, b});
  };
  add(lvi::kStateChannel, s);
  add(lvi::kCommandChannel, c);
  add(lvi::kStatusChannel, st);
  if (k % 50 == 0) {  // a streamed target now and then (LVI_TARGET), a long frame name
    lvi::task_target_t g{};
    g.seq = k;
    g.session_id = st.session_id;
    g.frame = "a_frame_name_longer_than_the_short_string_buffer";
    g.position[0] = 0.4;
    g.has_rotation = 1;
    g.rotation[2] = 0.1;
    add(lvi::kTargetChannel, g);
  }
}

class LoggerAllocTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("lvi_logger_alloc_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(LoggerAllocTest, PerMessagePathAllocatesNothingAfterWarmUp) {
  ASSERT_TRUE(lvi::test::MallocIsInterposed());
  const wire::Authenticator auth(TestKey());
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  RunMetrics metrics(SixJointLimits(), MetricsSettings{1000.0});
  LoggerSettings ls;
  ls.auth = auth;
  ls.event_log_path = (dir_ / "events.lcmlog").string();
  ls.csv_path = (dir_ / "ticks.csv").string();
  Logger logger(lcm, metrics, ls);

  std::vector<Message> warm, run;
  for (int64_t k = 0; k < 20; ++k) AppendTick(auth, k, warm);
  for (int64_t k = 20; k < 2020; ++k) AppendTick(auth, k, run);
  // Bad messages too: a forged one (MAC), one with a lying length (layout), one with a NaN.
  std::vector<uint8_t> forged = run[0].bytes;
  forged[20] ^= 1;
  std::vector<uint8_t> lying = run[1].bytes;  // a command claiming 7 joints, signed
  lying[lvi::kJointCommandNumJointsOffset + 3] = kN + 1;
  auth.Sign(lvi::kCommandChannel, lying.data(), static_cast<int>(lying.size()));
  const std::string other_channel = "SOME_OTHER_CHANNEL";
  for (const Message& m : warm) {
    logger.Handle(m.channel, m.bytes.data(), static_cast<int>(m.bytes.size()), 1);
  }
  logger.Handle(other_channel, forged.data(), static_cast<int>(forged.size()), 1);

  lvi::test::ArmAllocCounter(true);
  int64_t t = 2;
  for (const Message& m : run) {
    logger.Handle(m.channel, m.bytes.data(), static_cast<int>(m.bytes.size()), ++t);
    if (t % 500 == 0) {
      logger.Handle(lvi::kStateChannel, forged.data(), static_cast<int>(forged.size()), t);
      logger.Handle(lvi::kCommandChannel, lying.data(), static_cast<int>(lying.size()), t);
      logger.Handle(other_channel, forged.data(), static_cast<int>(forged.size()), t);
    }
  }
  lvi::test::ArmAllocCounter(false);
  const long allocs = lvi::test::AllocCount();
  EXPECT_EQ(allocs, 0) << allocs << " allocations for " << run.size() << " messages";

  // The path did its work: every tick reached the metrics, the bad ones were counted.
  logger.Finish();
  EXPECT_EQ(metrics.ticks(), 2020);
  EXPECT_EQ(metrics.states_received(), 2020);
  EXPECT_GT(metrics.position().ticks, 0);
  EXPECT_EQ(logger.auth().bad_mac, 12);  // the forged state (the other channel is not verified)
  EXPECT_EQ(metrics.rejected(Channel::kCommand), 12);  // t = 500, 1000, ..., 6000
  EXPECT_EQ(logger.handler_errors(), 0);
}

}  // namespace
}  // namespace lvi::tools
