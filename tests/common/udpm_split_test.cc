// common/transport/udpm_bus.h, split=1: one port per direction. Run inside a network namespace
// (tests/common/CMakeLists.txt: tools/netns.sh run), so the multicast traffic stays in it.
// Oracle: the channel each datagram was published on, and the ports the header says each kind of
// bus reads (the plant's: the commands' PORT+1 only; the controller's: PORT only; lvi_logger's:
// both), so every bus reads the datagrams of its own channels and, but for the controller's own
// statuses (which stay on PORT), nothing it would drop.
#include <pthread.h>
#include <sched.h>
#include <sys/syscall.h>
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

// UdpmBus::SpinWindow over real multicast. Oracle: the receiving thread's state in /proc, read by
// another thread: asleep ('S', in ppoll) before the window and after it, running or runnable
// ('R', polling) inside it; independent of how much CPU the machine's load leaves it. (Before the
// fix the loop spun from the call on.) Only samples taken wholly inside a phase, 2 ms clear of
// its edges, count; the receiver and the sampler run at SCHED_FIFO 1 (the netns tests run as
// root) on CPUs of their own, so that the machine's load can neither leave the receiver runnable
// but waiting for its CPU ('R') when it should be asleep nor keep the sampler from sampling.
TEST(UdpmSpinWindow, SpinsOnlyInsideTheWindowAndSleepsAroundIt) {
  UdpmBus bus(Url(7711, true), {kState});
  constexpr int64_t kMs = 1'000'000;
  std::atomic<pid_t> tid{0};
  std::atomic<int64_t> start{0};  // t0, set once both threads run at SCHED_FIFO
  RxResult r = RxResult::kError;
  bool fifo = false;
  std::thread receiver([&] {
    fifo = RealTimeOn(0);
    tid.store(static_cast<pid_t>(syscall(SYS_gettid)));
    while (start.load() == 0) std::this_thread::yield();
    const int64_t t = start.load();
    bus.SpinWindow(t + 20 * kMs, t + 40 * kMs);
    Message m;
    clock::SleepUntilNs(t);
    r = bus.Receive(t + 60 * kMs, nullptr, m);
  });
  const bool sampler_fifo = RealTimeOn(1);
  while (tid.load() == 0) std::this_thread::yield();
  const int64_t t0 = clock::MonotonicNs() + 5 * kMs;
  const int64_t from = t0 + 20 * kMs, until = t0 + 40 * kMs, deadline = t0 + 60 * kMs;
  start.store(t0);
  std::map<char, int> before, inside, after;
  for (int64_t now = clock::MonotonicNs(); now < deadline; now = clock::MonotonicNs()) {
    const char st = ThreadState(tid.load());
    const int64_t done = clock::MonotonicNs();
    if (now >= t0 + 2 * kMs && done <= from - 2 * kMs) ++before[st];
    if (now >= from + 2 * kMs && done <= until - 2 * kMs) ++inside[st];
    if (now >= until + 2 * kMs && done <= deadline - 2 * kMs) ++after[st];
    clock::SleepUntilNs(done + kMs / 2);
  }
  receiver.join();
  sched_param normal{};
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  ASSERT_TRUE(fifo && sampler_fifo) << "SCHED_FIFO or pinning not permitted (run as root on 2 CPUs, as ctest does)";
  EXPECT_EQ(r, RxResult::kNothing);
  EXPECT_GT(before['S'], 0);
  EXPECT_EQ(before['R'], 0) << "spun before the window";
  EXPECT_GT(inside['R'], 0);
  EXPECT_EQ(inside['S'], 0) << "slept inside the window";
  EXPECT_GT(after['S'], 0);
  EXPECT_EQ(after['R'], 0) << "spun after the window";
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
