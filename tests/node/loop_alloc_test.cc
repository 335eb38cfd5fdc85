// The control loop's per-tick path allocates nothing, in both modes: RunControlLoop (the real
// loop: ControllerNode with a key -- MAC check, layout check, decode, StateDecoder, Controller::Step,
// ToLcm, encode and sign, publish command then status --, the statistics, the real-time grid)
// on a fake plant transport that builds each state in fixed buffers on the loop's own thread.
// After a warm-up of kWarmup ticks the transport arms the malloc-level counter for kTicks ticks
// (tests/common/malloc_counter.cc: malloc, calloc, realloc, free, the aligned allocators and
// operator new of the whole process, so Eigen's heap calls inside the libraries too).
// (LCM's memq provider mallocs a copy of every message, so the proof cannot run over memq://;
// the transport is the one part of the loop not covered here.)
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "common/clock/clock.h"
#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "controller/main/control_loop.h"
#include "controller/main/tick_warmer.h"
#include "lvi/channels.h"
#include "lvi/joint_state_t.hpp"
#include "tests/common/malloc_counter.h"

namespace lvi::control {
namespace {

constexpr int64_t kWarmup = 50;
constexpr int64_t kTicks = 400;

wire::Key TestKey() {
  wire::Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(5 * i + 1);
  return k;
}

// A plant that does not move: state k (q0, utime k/rate) is ready when the command answering
// k - 1 went out (lockstep) or at start + k periods (real time).
class FakePlant final : public NodeTransport {
 public:
  FakePlant(const Scenario& sc, bool realtime)
      : auth_(TestKey()), realtime_(realtime), period_ns_(static_cast<int64_t>(1e9 / sc.rate_hz)) {
    const auto n = sc.q0.size();
    msg_.num_joints = static_cast<int32_t>(n);
    msg_.q = sc.q0;
    msg_.qd.assign(n, 0.0);
    msg_.tau.assign(n, 0.0);
    msg_.plant_session_id = 3;
    msg_.challenge = LoopOptions{}.session_id;  // as if it had heard the loop's hello (docs/SECURITY.md)
    buf_.resize(static_cast<size_t>(msg_.getEncodedSize()));
  }
  int Publish(const std::string& channel, const uint8_t*, int) override {
    if (channel == lvi::kCommandChannel) ++answered_;
    return 0;
  }
  RxResult Receive(int64_t until_ns, StateSink& sink) override {
    if (t0_ == 0) t0_ = lvi::clock::MonotonicNs();
    if (realtime_) {
      const int64_t due = t0_ + seq_ * period_ns_;
      if (lvi::clock::MonotonicNs() < due) {
        lvi::clock::SleepUntilNs(std::min(due, until_ns));
        if (lvi::clock::MonotonicNs() < due) return RxResult::kNothing;
      }
    } else if (answered_ < seq_) {
      return RxResult::kNothing;  // lockstep: waits for the answer (never reached: the loop answers at once)
    }
    if (seq_ == kWarmup) Arm(true);
    if (seq_ == kWarmup + kTicks) Arm(false);
    msg_.seq = seq_;
    msg_.utime = seq_ * period_ns_ / 1000;
    msg_.publish_wall_utime = lvi::clock::WallUs();
    msg_.publish_mono_ns = lvi::clock::MonotonicNs();
    const int len = auth_.EncodeSigned(lvi::kStateChannel, msg_, buf_);
    ++seq_;
    // A kernel receive stamp as udpm gives, every other state "woken": the loop's split of
    // state_transit (LoopTimer::OnStateRead, states_woken) runs inside the armed window too.
    const int64_t kernel_ns = lvi::clock::MonotonicNs();
    sink.OnStateBytes(buf_.data(), len, lvi::clock::MonotonicNs(), {kernel_ns, seq_ % 2 == 0});
    return RxResult::kMessage;
  }
  bool armed_window_done() const { return seq_ > kWarmup + kTicks; }

 private:
  static void Arm(bool on) { test::ArmAllocCounter(on); }
  wire::Authenticator auth_;
  bool realtime_;
  int64_t period_ns_;
  lvi::joint_state_t msg_{};
  std::vector<uint8_t> buf_;
  int64_t seq_ = 0, answered_ = 0, t0_ = 0;
};

void ExpectHeapFreeTicks(LoopMode mode, bool warm = false) {
  Scenario sc = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/paper.toml");
  sc.rate_hz = 2000.0;
  sc.hold = 0.0;
  sc.duration = static_cast<double>(kWarmup + kTicks + 20) / sc.rate_hz;
  Controller ctl(sc);
  FakePlant plant(sc, mode == LoopMode::kRealtime);
  LoopOptions o;
  o.mode = mode;
  o.rate_hz = sc.rate_hz;
  o.quiet = true;
  o.warm = warm;
  o.auth = wire::Authenticator(TestKey());
  std::atomic<bool> stop{false};
  o.stop = &stop;
  const LoopSummary s = RunControlLoop(ctl, plant, o);
  ASSERT_EQ(s.exit, LoopExit::kCompleted);
  ASSERT_TRUE(plant.armed_window_done());
  ASSERT_TRUE(test::MallocIsInterposed());
  std::printf("[ alloc ] %s: %ld allocations, %ld frees in %lld ticks after %lld warm-up ticks\n",
              mode == LoopMode::kRealtime ? "realtime" : "lockstep", test::AllocCount(), test::FreeCount(),
              static_cast<long long>(kTicks), static_cast<long long>(kWarmup));
  std::printf("[ alloc ] ticks %lld, deadline misses %lld, stale %lld\n", static_cast<long long>(s.ticks),
              static_cast<long long>(s.deadline_misses), static_cast<long long>(s.stale_ticks));
  EXPECT_GE(s.ticks, kTicks / 4);  // the window held ticks (misses on a loaded machine skip some)
  EXPECT_GE(s.hops.state_pickup.count, s.ticks / 2);  // the state_transit split ran per state
  EXPECT_GT(s.hops.state_pickup_woken.count, 0);
  EXPECT_EQ(test::AllocCount(), 0);
  EXPECT_EQ(test::FreeCount(), 0);
  // --warm: a SchemeQp at each release that no state beat (one release per tick at most; the
  // first tick answers at once). How many fall inside the armed window depends on the machine's
  // load (a late loop finds the state pending); WarmUpSchemeQpAndStepAreHeapFree below counts
  // the warm-up's own calls without the timing.
  if (warm) {
    std::printf("[ alloc ] warm-ups %lld\n", static_cast<long long>(s.warm_ups));
    EXPECT_GT(s.warm_ups, 0);
    EXPECT_LT(s.warm_ups, s.ticks);
    // The wire half (TickWarmer: the last state's MAC check and decode, the last command's encode
    // and signature) ran at those releases too, and passed.
    EXPECT_TRUE(s.warm_wire);
    EXPECT_GT(s.warm_wire_ups, 0);
    EXPECT_LE(s.warm_wire_ups, s.warm_ups);
  } else {
    EXPECT_EQ(s.warm_ups, 0);
    EXPECT_EQ(s.warm_wire_ups, 0);
  }
}

TEST(LoopAlloc, LockstepTicksAreHeapFree) { ExpectHeapFreeTicks(LoopMode::kLockstep); }
TEST(LoopAlloc, RealtimeTicksAreHeapFree) { ExpectHeapFreeTicks(LoopMode::kRealtime); }
// The same with --warm: the SchemeQp at each release is inside the counted window.
TEST(LoopAlloc, RealtimeWarmTicksAreHeapFree) { ExpectHeapFreeTicks(LoopMode::kRealtime, true); }

// The wire half's own calls (TickWarmer::Remember and Warm on a signed 6-joint state and a
// command the node sent), counted at malloc without the loop's timing.
TEST(LoopAlloc, TickWarmerRememberAndWarmAreHeapFree) {
  const Scenario sc = LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/paper.toml");
  const wire::Authenticator auth(TestKey());
  lvi::joint_state_t m{};
  const auto n = sc.q0.size();
  m.num_joints = static_cast<int32_t>(n);
  m.q = sc.q0;
  m.qd.assign(n, 0.0);
  m.tau.assign(n, 0.0);
  std::vector<uint8_t> st;
  const int len = auth.EncodeSigned(lvi::kStateChannel, m, st);
  lvi::joint_command_t cmd{};
  cmd.num_joints = static_cast<int32_t>(n);
  cmd.tau.assign(n, 0.5);
  TickWarmer w(static_cast<int>(n), auth, lvi::kStateChannel, lvi::kCommandChannel);
  w.Remember(st.data(), len);
  ASSERT_TRUE(w.Warm(cmd));  // any first-call set-up (sodium's) outside the window
  test::ArmAllocCounter(true);
  int ok = 0;
  for (int k = 0; k < 100; ++k) {
    w.Remember(st.data(), len);
    ok += w.Warm(cmd) ? 1 : 0;
  }
  test::ArmAllocCounter(false);
  ASSERT_TRUE(test::MallocIsInterposed());
  EXPECT_EQ(ok, 100);
  EXPECT_EQ(test::AllocCount(), 0);
  EXPECT_EQ(test::FreeCount(), 0);
}

// The warm-up's own calls (control_loop.cc, WarmUp: SchemeQp on the newest accepted state, then
// the tick's Step), counted at malloc without the loop's timing: a position task (the paper's)
// and a pose task (the Panda's, whose QP is built through the 3-row scratch and FillTaskRows).
TEST(LoopAlloc, WarmUpSchemeQpAndStepAreHeapFree) {
  for (const char* file : {"/scenarios/paper.toml", "/scenarios/panda_line.toml"}) {
    const Scenario sc = LoadScenarioFile(std::string(LVI_SOURCE_DIR) + file);
    Controller ctl(sc);
    JointState st;
    const int n = static_cast<int>(sc.q0.size());
    st.q = Eigen::Map<const Eigen::VectorXd>(sc.q0.data(), n);
    st.qd = Eigen::VectorXd::Constant(n, 0.01);
    const double dt = 1.0 / sc.rate_hz;
    for (int k = 0; k < 5; ++k) ctl.Step(st, k * dt);  // the first Steps initialise
    test::ArmAllocCounter(true);
    for (int k = 5; k < 105; ++k) {
      ctl.SchemeQp(st.q, st.qd, (k - 1) * dt);
      ctl.Step(st, k * dt);
    }
    test::ArmAllocCounter(false);
    ASSERT_TRUE(test::MallocIsInterposed());
    EXPECT_EQ(test::AllocCount(), 0) << file;
    EXPECT_EQ(test::FreeCount(), 0) << file;
  }
}

}  // namespace
}  // namespace lvi::control
