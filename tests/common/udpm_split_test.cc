// common/transport/udpm_bus.h, split=1: one port per direction. Run inside a network namespace
// (tests/common/CMakeLists.txt: tools/netns.sh run), so the multicast traffic stays in it.
// Oracle: the channel each datagram was published on, and the ports the header says each kind of
// bus reads (the plant's: the commands' PORT+1 only; the controller's: PORT only; lvi_logger's:
// both), so every bus reads the datagrams of its own channels and, but for the controller's own
// statuses (which stay on PORT), nothing it would drop.
#include <pthread.h>
#include <sched.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <fstream>

#include <cstdint>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/clock/clock.h"
#include "common/transport/udpm_bus.h"

namespace lvi::transport {
namespace {

constexpr const char* kState = "LVI_STATE";
constexpr const char* kCommand = "LVI_COMMAND";
constexpr const char* kStatus = "LVI_STATUS";
constexpr const char* kTarget = "LVI_TARGET";
constexpr int kEach = 5;  // messages published per channel

// A port of its own per test (the namespace is the test binary's, the tests run one by one).
std::string Url(int port, bool split) {
  return "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0" + (split ? "&split=1" : "");
}

// Every message the bus has queued (read until 50 ms pass without one), by channel name.
std::map<std::string, int> Drain(UdpmBus& bus) {
  std::map<std::string, int> got;
  for (;;) {
    Message m;
    const RxResult r = bus.Receive(clock::MonotonicNs() + 50'000'000, nullptr, m);
    if (r == RxResult::kMessage) {
      ++got[m.channel_name];
    } else if (r != RxResult::kBudgetSpent) {
      break;
    }
  }
  return got;
}

// The plant publishes states, the controller commands and statuses, a target tool targets.
void PublishTraffic(UdpmBus& plant, UdpmBus& controller, UdpmBus& target_tool) {
  const uint8_t payload[16] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  for (int i = 0; i < kEach; ++i) {
    ASSERT_EQ(plant.Publish(kState, payload, sizeof payload), 0);
    ASSERT_EQ(controller.Publish(kCommand, payload, sizeof payload), 0);
    ASSERT_EQ(controller.Publish(kStatus, payload, sizeof payload), 0);
    ASSERT_EQ(target_tool.Publish(kTarget, payload, sizeof payload), 0);
  }
}

TEST(UdpmSplit, EachBusReadsOnlyThePortsOfItsChannels) {
  const int port = 7701;
  UdpmBus plant(Url(port, true), {kCommand}, false, 4096, 0, kCommand);
  UdpmBus controller(Url(port, true), {kState, kTarget}, false, 4096, 0, kCommand);
  UdpmBus logger(Url(port, true), {}, true, UdpmBus::kMaxDatagramBytes, 0, kCommand);
  EXPECT_EQ(plant.bound_ports(), std::vector<int>{port + 1});
  EXPECT_EQ(controller.bound_ports(), std::vector<int>{port});
  EXPECT_EQ(logger.bound_ports(), (std::vector<int>{port, port + 1}));
}

TEST(UdpmSplit, NeitherSideIsQueuedItsOwnLoopMessages) {
  const int port = 7711;
  UdpmBus plant(Url(port, true), {kCommand}, false, 4096, 0, kCommand);
  UdpmBus controller(Url(port, true), {kState, kTarget}, false, 4096, 0, kCommand);
  UdpmBus target_tool(Url(port, true), {kStatus}, false, 4096, 0, kCommand);
  UdpmBus logger(Url(port, true), {}, true, UdpmBus::kMaxDatagramBytes, 0, kCommand);
  PublishTraffic(plant, controller, target_tool);

  EXPECT_EQ(Drain(plant), (std::map<std::string, int>{{kCommand, kEach}}));
  EXPECT_EQ(Drain(controller), (std::map<std::string, int>{{kState, kEach}, {kTarget, kEach}}));
  EXPECT_EQ(Drain(logger),
            (std::map<std::string, int>{{kCommand, kEach}, {kState, kEach}, {kStatus, kEach}, {kTarget, kEach}}));
  // Read = delivered: the plant never got its own states back, nor the controller its commands.
  // The one copy left is by design: the statuses stay on PORT (a one-port viewer needs them), so
  // the controller still reads its own statuses back, and only those.
  EXPECT_EQ(plant.counters().datagrams, kEach);
  EXPECT_EQ(plant.counters().other_channel, 0);
  EXPECT_EQ(controller.counters().datagrams, 3 * kEach);
  EXPECT_EQ(controller.counters().other_channel, kEach);
}

TEST(UdpmSplit, AOnePortPeerSeesPortOrPortPlusOneAndOnePortRestoresEverything) {
  const int port = 7721;
  UdpmBus plant(Url(port, true), {kCommand}, false, 4096, 0, kCommand);
  UdpmBus controller(Url(port, true), {kState, kTarget}, false, 4096, 0, kCommand);
  UdpmBus target_tool(Url(port, true), {kStatus}, false, 4096, 0, kCommand);
  // What lcm-spy opens with the base URL (one port, every channel), and with PORT+1.
  UdpmBus spy(Url(port, false), {}, true);
  UdpmBus spy_commands(Url(port + 1, false), {}, true);
  PublishTraffic(plant, controller, target_tool);
  EXPECT_EQ(Drain(spy), (std::map<std::string, int>{{kState, kEach}, {kStatus, kEach}, {kTarget, kEach}}));
  EXPECT_EQ(Drain(spy_commands), (std::map<std::string, int>{{kCommand, kEach}}));

  // split=0 (the default, the way back): one port, and a one-port peer sees every channel.
  const int one = 7731;
  UdpmBus plant1(Url(one, false), {kCommand}, false, 4096, 0, kCommand);
  UdpmBus controller1(Url(one, false), {kState, kTarget}, false, 4096, 0, kCommand);
  UdpmBus tool1(Url(one, false), {kStatus}, false, 4096, 0, kCommand);
  UdpmBus spy1(Url(one, false), {}, true);
  EXPECT_EQ(plant1.bound_ports(), std::vector<int>{one});
  PublishTraffic(plant1, controller1, tool1);
  EXPECT_EQ(Drain(spy1),
            (std::map<std::string, int>{{kCommand, kEach}, {kState, kEach}, {kStatus, kEach}, {kTarget, kEach}}));
  EXPECT_EQ(Drain(plant1), (std::map<std::string, int>{{kCommand, kEach}}));
  // ... and the loop-back copies split=1 removes are there again: every other channel's datagram.
  EXPECT_EQ(plant1.counters().other_channel, 3 * kEach);
}

}  // namespace
// An all-channels bus under split=1 (lvi_logger's) reads two sockets; it must deliver in the
// order the datagrams were sent, across the ports. Oracle: the publish order of one sender (state,
// command, status per tick: the loop's own order). Read in turn, the two queues interleaved
// wrongly (a command before the state it answers: lvi_logger's CSV rows without their state).
TEST(UdpmSplit, AnAllChannelsBusDeliversInSendOrderAcrossThePorts) {
  UdpmBus logger(Url(7713, true), {}, true, UdpmBus::kMaxDatagramBytes, 0, kCommand);
  UdpmBus tx(Url(7713, true), {}, false, UdpmBus::kMaxDatagramBytes, 0, kCommand);
  ASSERT_EQ(logger.bound_ports().size(), 2u);
  std::vector<std::string> sent, got;
  const uint8_t payload[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  for (int tick = 0; tick < 20; ++tick) {
    for (const char* ch : {kState, kCommand, kStatus}) {
      ASSERT_EQ(tx.Publish(ch, payload, sizeof payload), 0);
      sent.emplace_back(ch);
    }
  }
  for (;;) {
    Message m;
    const RxResult r = logger.Receive(clock::MonotonicNs() + 50'000'000, nullptr, m);
    if (r != RxResult::kMessage) break;
    got.emplace_back(m.channel_name);
  }
  EXPECT_EQ(got, sent);
}

// A full receive buffer: what the kernel drops is counted, never lost silently. Oracle: the
// number sent; every datagram is either delivered or in kernel_dropped (the smallest buffer the
// kernel grants, about 4 KB, holds a few 1 KB datagrams of the 200).
TEST(UdpmSplit, DatagramsDroppedOnAFullBufferAreCounted) {
  UdpmBus rx("udpm://239.255.76.67:7714?ttl=0&recv_buf_size=4096", {kState});
  UdpmBus tx("udpm://239.255.76.67:7714?ttl=0", {});
  std::vector<uint8_t> payload(1000, 7);
  constexpr int kSent = 200;
  for (int i = 0; i < kSent; ++i) ASSERT_EQ(tx.Publish(kState, payload.data(), static_cast<int>(payload.size())), 0);
  const std::map<std::string, int> got = Drain(rx);
  const int delivered = got.count(kState) != 0 ? got.at(kState) : 0;
  EXPECT_GT(delivered, 0);
  EXPECT_GT(rx.counters().kernel_dropped, 0);
  EXPECT_EQ(delivered + rx.counters().kernel_dropped, kSent);
}

// The scheduler state of thread tid of this process ('R' running or runnable, 'S' asleep, ...)
// from /proc; '?' when unreadable.
char ThreadState(pid_t tid) {
  std::ifstream f("/proc/self/task/" + std::to_string(tid) + "/stat");
  std::string line;
  std::getline(f, line);
  const size_t paren = line.rfind(')');
  return paren != std::string::npos && paren + 2 < line.size() ? line[paren + 2] : '?';
}

// This thread on CPU cpu at SCHED_FIFO 1; false if not permitted.
bool RealTimeOn(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  sched_param sp{};
  sp.sched_priority = 1;
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0 &&
         pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
}

// UdpmBus::SpinWindow over real multicast. Oracles, read by a sampling thread:
// - the receiver's own CPU time (its thread CPU clock): a thread asleep in ppoll uses almost none,
//   one that spins uses all the CPU it gets. Before and after the window it must use at most a
//   quarter of the phase (a spin on its own CPU uses nearly all of it; before the fix the loop
//   spun from the call on);
// - its scheduler state in /proc ('S' asleep, 'R' running or runnable): asleep at some point
//   before and after the window, never asleep inside it.
// Neither can be fooled by load the other way: a thread that should sleep but waits for its CPU
// shows 'R' but uses no CPU time (CI runs the other netns tests' SCHED_FIFO processes, at higher
// priorities, on the same two CPUs: the first version of this test counted 'R' samples before
// the window and failed there), and a spinning thread preempted for a while is 'R', never 'S'.
// Only samples taken wholly inside a phase, 2 ms clear of its edges, count; the receiver and the
// sampler run at SCHED_FIFO 1 (the netns tests run as root) on CPUs of their own.
// One phase's samples: states, and the first and last (wall time, receiver CPU time) pair.
struct Phase {
  std::map<char, int> state;
  int64_t wall_first = -1, wall_last = -1, cpu_first = 0, cpu_last = 0;
  void Add(char st, int64_t wall, int64_t cpu) {
    ++state[st];
    if (wall_first < 0) wall_first = wall, cpu_first = cpu;
    wall_last = wall, cpu_last = cpu;
  }
  int64_t wall() const { return wall_last - wall_first; }
  int64_t cpu() const { return cpu_last - cpu_first; }
};
struct SpinRun {
  bool fifo = false;  // both threads pinned at SCHED_FIFO
  RxResult r = RxResult::kError;
  Phase before, inside, after;
};

// One run: a window 20..40 ms after t0, Receive until 60 ms, sampled every 0.5 ms.
SpinRun RunSpinWindow(UdpmBus& bus) {
  constexpr int64_t kMs = 1'000'000;
  SpinRun run;
  std::atomic<pid_t> tid{0};
  std::atomic<int64_t> start{0};  // t0, set once both threads run at SCHED_FIFO
  bool fifo = false;
  std::thread receiver([&] {
    fifo = RealTimeOn(0);
    tid.store(static_cast<pid_t>(syscall(SYS_gettid)));
    while (start.load() == 0) std::this_thread::yield();
    const int64_t t = start.load();
    bus.SpinWindow(t + 20 * kMs, t + 40 * kMs);
    Message m;
    clock::SleepUntilNs(t);
    run.r = bus.Receive(t + 60 * kMs, nullptr, m);
  });
  const bool sampler_fifo = RealTimeOn(1);
  while (tid.load() == 0) std::this_thread::yield();
  clockid_t cpu_clock{};
  const bool have_clock = pthread_getcpuclockid(receiver.native_handle(), &cpu_clock) == 0;
  auto cpu_ns = [cpu_clock] {
    timespec ts{};
    clock_gettime(cpu_clock, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  };
  const int64_t t0 = clock::MonotonicNs() + 5 * kMs;
  const int64_t from = t0 + 20 * kMs, until = t0 + 40 * kMs, deadline = t0 + 60 * kMs;
  start.store(t0);
  for (int64_t now = clock::MonotonicNs(); now < deadline; now = clock::MonotonicNs()) {
    const char st = ThreadState(tid.load());
    const int64_t cpu = have_clock ? cpu_ns() : 0;
    const int64_t done = clock::MonotonicNs();
    if (now >= t0 + 2 * kMs && done <= from - 2 * kMs) run.before.Add(st, done, cpu);
    if (now >= from + 2 * kMs && done <= until - 2 * kMs) run.inside.Add(st, done, cpu);
    if (now >= until + 2 * kMs && done <= deadline - 2 * kMs) run.after.Add(st, done, cpu);
    clock::SleepUntilNs(done + kMs / 2);
  }
  receiver.join();
  sched_param normal{};
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  run.fifo = fifo && sampler_fifo && have_clock;
  return run;
}

TEST(UdpmSpinWindow, SpinsOnlyInsideTheWindowAndSleepsAroundIt) {
  constexpr int64_t kMs = 1'000'000;
  UdpmBus bus(Url(7711, true), {kState});
  // Each phase must be sampled over at least 8 of its 16 ms (so that a quarter of an outer one is
  // 2 ms of CPU); a run whose sampler was kept off its CPU longer (another test's SCHED_FIFO
  // process at a higher priority) is run again, up to 10 times, and only a covered run is judged.
  SpinRun run;
  int runs = 0;
  do {
    run = RunSpinWindow(bus);
    ASSERT_TRUE(run.fifo) << "SCHED_FIFO, pinning or the thread CPU clock not permitted (run as root on 2 CPUs, as ctest does)";
  } while (++runs < 10 &&
           (run.before.wall() <= 8 * kMs || run.inside.wall() <= 8 * kMs || run.after.wall() <= 8 * kMs));
  ASSERT_GT(run.before.wall(), 8 * kMs) << "no run of " << runs << " sampled the phase before the window";
  ASSERT_GT(run.inside.wall(), 8 * kMs) << "no run of " << runs << " sampled the window";
  ASSERT_GT(run.after.wall(), 8 * kMs) << "no run of " << runs << " sampled the phase after the window";
  EXPECT_EQ(run.r, RxResult::kNothing);
  EXPECT_GT(run.before.state['S'], 0);
  EXPECT_LE(run.before.cpu(), run.before.wall() / 4) << "spun before the window";
  EXPECT_GT(run.inside.state['R'], 0);
  EXPECT_EQ(run.inside.state['S'], 0) << "slept inside the window";
  EXPECT_GT(run.after.state['S'], 0);
  EXPECT_LE(run.after.cpu(), run.after.wall() / 4) << "spun after the window";
}

// A datagram that comes before the window opens wakes the sleep before it: delivered at once,
// not at the window.
TEST(UdpmSpinWindow, AMessageBeforeTheWindowIsDeliveredWithoutWaitingForIt) {
  UdpmBus rx(Url(7712, true), {kState}), tx(Url(7712, true), {});
  const int64_t t0 = clock::MonotonicNs();
  rx.SpinWindow(t0 + 200'000'000, t0 + 201'000'000);
  std::thread sender([&tx] {
    clock::SleepUntilNs(clock::MonotonicNs() + 5'000'000);
    const uint8_t payload[4] = {1, 2, 3, 4};
    EXPECT_EQ(tx.Publish(kState, payload, sizeof payload), 0);
  });
  Message m;
  const RxResult r = rx.Receive(t0 + 400'000'000, nullptr, m);
  sender.join();
  EXPECT_EQ(r, RxResult::kMessage);
  EXPECT_LT(m.arrival_ns - t0, 150'000'000) << "waited for the window";
}

}  // namespace lvi::transport
