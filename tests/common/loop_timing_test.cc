// The loop's hop breakdown (common/transport/loop_timing.h): hops are the differences of
// neighbouring stamps and add up to the round; missing or disordered stamps are never recorded;
// the two sides are paired by command seq; the clock-free figure survives a clock offset.
// Stamps are hand-chosen here, so every expected value is computed independently of the code.
#include "common/transport/loop_timing.h"

#include <array>
#include <cstdint>
#include <numeric>

#include <gtest/gtest.h>

namespace lvi::transport {
namespace {

// A chain starting at t0 ns with the given hop lengths (ns) and the command's send after sign.
ChainStamps Chain(int64_t t0, const std::array<int64_t, kHopCount>& hop_ns, int64_t send_ns) {
  std::array<int64_t, kHopCount + 1> t{};
  t[0] = t0;
  for (size_t i = 0; i < hop_ns.size(); ++i) t[i + 1] = t[i] + hop_ns[i];
  ChainStamps s;
  s.state_step_done = t[0];
  s.state_publish = t[1];
  s.arrival = t[2];
  s.decoded = t[3];
  s.tick_start = t[4];
  s.step_done = t[5];
  s.command_signed = t[6];
  s.command_receive = t[7];
  s.command_apply = t[8];
  s.command_sent = s.command_signed + send_ns;
  return s;
}

constexpr std::array<int64_t, kHopCount> kHops = {2000, 30000, 4000, 1000, 6000, 3000, 25000, 400000};

TEST(LoopTiming, HopsAreTheNeighbourDifferencesAndAddUpToTheRound) {
  const ChainStamps s = Chain(1000000000, kHops, 7000);
  std::array<double, kHopCount> us{};
  ASSERT_EQ(HopsOf(s, us), ChainCheck::kOk);
  for (int i = 0; i < kHopCount; ++i) EXPECT_DOUBLE_EQ(us[static_cast<size_t>(i)], 1e-3 * kHops[static_cast<size_t>(i)]) << i;
  const double sum = std::accumulate(us.begin(), us.end(), 0.0);
  EXPECT_DOUBLE_EQ(sum, 1e-3 * static_cast<double>(s.command_apply - s.state_step_done));
}

TEST(LoopTiming, AMissingOrDisorderedStampIsNotAChain) {
  std::array<double, kHopCount> us{};
  us.fill(-1.0);
  ChainStamps s = Chain(1000, kHops, 7000);
  s.decoded = 0;
  EXPECT_EQ(HopsOf(s, us), ChainCheck::kIncomplete);
  s = Chain(1000, kHops, 7000);
  s.command_sent = 0;
  EXPECT_EQ(HopsOf(s, us), ChainCheck::kIncomplete);
  s = Chain(1000, kHops, 7000);
  s.tick_start = s.decoded - 1;  // the tick "began" before its state was decoded
  EXPECT_EQ(HopsOf(s, us), ChainCheck::kOutOfOrder);
  s = Chain(1000, kHops, 7000);
  s.command_sent = s.command_signed - 1;
  EXPECT_EQ(HopsOf(s, us), ChainCheck::kOutOfOrder);
  for (const double v : us) EXPECT_EQ(v, -1.0);  // left unchanged
}

// The controller's tick for command 5, then the plant's echo in a later state: one chain with
// the hand-chosen hops; the same echo again (the plant repeats it until a newer command is
// applied) is not a second chain; an echo of an unknown seq matches nothing.
TEST(LoopTiming, TimerPairsTheTwoSidesBySeqOnce) {
  LoopTimer timer;
  const ChainStamps s = Chain(5000000, kHops, 7000);
  timer.OnTick(5, s);
  timer.OnPlantEcho(6, s.state_publish + 1000000, 0, 5, s.command_receive, s.command_apply);
  timer.OnPlantEcho(7, s.state_publish + 2000000, 0, 5, s.command_receive, s.command_apply);
  timer.OnPlantEcho(8, s.state_publish + 3000000, 0, 99, s.command_receive, s.command_apply);
  const LoopTimingSummary sum = timer.Summarize();
  EXPECT_EQ(sum.chains, 1);
  EXPECT_EQ(sum.incomplete, 0);
  EXPECT_EQ(sum.out_of_order, 0);
  for (int i = 0; i < kHopCount; ++i) {
    EXPECT_EQ(sum.hops[static_cast<size_t>(i)].count, 1);
    EXPECT_DOUBLE_EQ(sum.hops[static_cast<size_t>(i)].max, 1e-3 * kHops[static_cast<size_t>(i)]) << ToString(static_cast<Hop>(i));
  }
  EXPECT_DOUBLE_EQ(sum.command_send.max, 7.0);
  EXPECT_DOUBLE_EQ(sum.tick_work.max, 1e-3 * (kHops[2] + kHops[3] + kHops[4] + kHops[5]));
  EXPECT_DOUBLE_EQ(sum.latency.max, 1e-3 * (kHops[1] + kHops[2] + kHops[3] + kHops[4] + kHops[5] + 7000));
  EXPECT_DOUBLE_EQ(sum.round.max, 1e-3 * std::accumulate(kHops.begin(), kHops.end(), int64_t{0}));
  EXPECT_DOUBLE_EQ(sum.transit_both_ways.max, 1e-3 * (kHops[1] + kHops[6]));
}

// The logger's view: the plant's echo of command 9 may come before the controller's status of
// it; the chain is the same.
TEST(LoopTiming, TimerPairsAnEchoThatCameBeforeItsTick) {
  LoopTimer timer;
  const ChainStamps s = Chain(5000000, kHops, 7000);
  timer.OnPlantEcho(10, s.state_publish + 1000000, 0, 9, s.command_receive, s.command_apply);
  EXPECT_EQ(timer.Summarize().chains, 0);
  timer.OnTick(9, s);
  const LoopTimingSummary sum = timer.Summarize();
  EXPECT_EQ(sum.chains, 1);
  EXPECT_DOUBLE_EQ(sum.round.max, 1e-3 * std::accumulate(kHops.begin(), kHops.end(), int64_t{0}));
  EXPECT_DOUBLE_EQ(sum.hops[static_cast<size_t>(Hop::kPlantHold)].max, 1e-3 * kHops[7]);
}

// An echo that reports the command received but not yet applied (apply 0) is not a chain; a
// command never applied is counted incomplete when its ring slot is reused.
TEST(LoopTiming, UnappliedCommandsAreCountedIncomplete) {
  LoopTimer timer;
  const ChainStamps s = Chain(5000000, kHops, 7000);
  timer.OnTick(3, s);
  timer.OnPlantEcho(4, 1, 0, 3, s.command_receive, 0);
  EXPECT_EQ(timer.Summarize().chains, 0);
  timer.OnTick(3 + LoopTimer::kRing, s);  // the same slot, command 3 never applied
  EXPECT_EQ(timer.Summarize().incomplete, 1);
  EXPECT_EQ(timer.Summarize().chains, 0);
}

// The plant's state send: publish of state k to the prev_sent stamp state k+1 carries; only
// between consecutive states of one plant run.
TEST(LoopTiming, StateSendPairsConsecutiveStates) {
  LoopTimer timer;
  timer.OnPlantEcho(10, 1000000, 0, -1, 0, 0);
  timer.OnPlantEcho(11, 2000000, 1000000 + 9000, -1, 0, 0);  // state 10's send took 9 us
  timer.OnPlantEcho(13, 4000000, 3000000 + 5000, -1, 0, 0);  // 12 lost: not a pair
  timer.NewPlantRun();
  timer.OnPlantEcho(0, 100, 4000000 + 1000, -1, 0, 0);  // another run: not a pair
  const LoopTimingSummary sum = timer.Summarize();
  EXPECT_EQ(sum.state_send.count, 1);
  EXPECT_DOUBLE_EQ(sum.state_send.max, 9.0);
}

// Two hosts: the plant's clock 1000 s ahead of the controller's. The chain is out of order (and
// not recorded), but both network legs together are still exact: each side's own difference.
TEST(LoopTiming, StateReadSplitsTheTransitAtTheKernelStamp) {
  LoopTimer timer;
  // Three reads: queue 12 / 14 / 16 us, pickup 1 / 30 / 2 us (hand-chosen; the split of each
  // read adds up to its transit, read - publish).
  const int64_t publish[3] = {1000000, 2000000, 3000000};
  const int64_t queue[3] = {12000, 14000, 16000}, pickup[3] = {1000, 30000, 2000};
  for (int i = 0; i < 3; ++i) {
    timer.OnStateRead(publish[i], publish[i] + queue[i], publish[i] + queue[i] + pickup[i], i == 1);  // the 30 us one woken
  }
  const LoopTimingSummary s = timer.Summarize();
  EXPECT_EQ(s.state_queue.count, 3);
  EXPECT_EQ(s.state_pickup.count, 3);
  EXPECT_EQ(s.state_reads_unsplit, 0);
  EXPECT_NEAR(s.state_queue.mean, 14.0, 1e-9);  // (12 + 14 + 16) / 3
  EXPECT_NEAR(s.state_pickup.mean, 11.0, 1e-9);  // (1 + 30 + 2) / 3
  EXPECT_NEAR(s.state_pickup.max, 30.0, 1e-9);
  EXPECT_NEAR(s.state_queue.max, 16.0, 1e-9);
  EXPECT_EQ(s.state_pickup_woken.count, 1);  // only the woken read
  EXPECT_NEAR(s.state_pickup_woken.max, 30.0, 1e-9);
}

TEST(LoopTiming, StateReadWithoutAConsistentKernelStampIsNotSplit) {
  LoopTimer timer;
  timer.OnStateRead(1000, 0, 5000, false);     // no kernel stamp (memq, LCM library)
  timer.OnStateRead(0, 2000, 5000, false);     // no publish stamp
  timer.OnStateRead(3000, 2000, 5000, false);  // queued before it was published
  timer.OnStateRead(1000, 6000, 5000, false);  // read before it was queued
  const LoopTimingSummary s = timer.Summarize();
  EXPECT_EQ(s.state_reads_unsplit, 4);
  EXPECT_EQ(s.state_queue.count, 0);
  EXPECT_EQ(s.state_pickup.count, 0);
  timer.OnStateRead(1000, 1000, 1000, false);  // all equal: a zero split is a valid one
  EXPECT_EQ(timer.Summarize().state_pickup.count, 1);
}

TEST(LoopTiming, TransitBothWaysIsFreeOfTheClockOffset) {
  LoopTimer timer;
  ChainStamps s = Chain(5000000, kHops, 7000);
  const int64_t offset = int64_t{1000} * 1000000000;
  s.state_step_done += offset;
  s.state_publish += offset;
  s.command_receive += offset;
  s.command_apply += offset;
  timer.OnTick(1, s);
  timer.OnPlantEcho(2, s.state_publish + 1000000, 0, 1, s.command_receive, s.command_apply);
  const LoopTimingSummary sum = timer.Summarize();
  EXPECT_EQ(sum.chains, 0);
  EXPECT_EQ(sum.out_of_order, 1);
  EXPECT_EQ(sum.transit_both_ways.count, 1);
  EXPECT_DOUBLE_EQ(sum.transit_both_ways.max, 1e-3 * (kHops[1] + kHops[6]));
}

}  // namespace
}  // namespace lvi::transport
