#pragma once
// Where the loop's time goes: the hops of one state -> command -> applied round, from the
// CLOCK_MONOTONIC stamps the messages carry (joint_state_t and control_status_t, "Loop timing
// stamps"; docs/CONTROLLER.md, "Where the loop's time goes"). Pure: no clock, no transport, no
// LCM type. Used by lvi_controller's summary (controller/main/control_loop.cc) and lvi_logger's
// (metrics/run_metrics.cc), which feed it the same stamps from their two sides of the bus.
//
// The chain, stamps in order (P: the plant's host clock, C: the controller's):
//   P step_done -> P publish -> C arrival -> C decoded -> C tick_start -> C step_done
//   -> C signed -> P receive -> P apply
// and its eight hops, each the difference of two neighbouring stamps:
//   state_fill      plant step done -> state handed to encode/sign/send
//   state_transit   -> the controller read it (plant sign + sendmsg + kernel + controller wake)
//   verify_decode   -> MAC, layout, decode and checks passed
//   release_wait    -> the tick began (real time: a state that came early waits for its release)
//   step            -> Controller::Step returned
//   sign            -> the command encoded and signed
//   command_transit -> the command queued on the plant's socket (controller sendmsg + kernel)
//   plant_hold      -> the plant step that applied it began (the plant reads its socket at its
//                      steps: up to a period)
// The send calls are reported beside the chain, not in it (a receiver on another core may read a
// datagram before the sender's sendmsg has returned, so "sent" is not ordered before "receive"):
//   command_send    C signed -> C sent (the controller's sendmsg of the command)
//   state_send      P publish -> P prev_sent of the next state (the plant's sign + sendmsg)
// and, for the reader that has the kernel's receive stamp of each state (lvi_controller on udpm;
// OnStateRead), state_transit split in two at that stamp:
//   state_queue     P publish -> the kernel queued the state on the controller's socket (the
//                   plant's sign + sendmsg up to the controller's socket: on one host the receive
//                   path runs inside the sender's sendmsg)
//   state_pickup    -> the controller read it (~1 us when it was polling for it, --spin-us; the
//                   wake-up of its thread when it slept in ppoll)
//   state_pickup_woken  the same for the reads whose reader slept and was woken by the state
//                   (the rest were read by polling, or were queued before the read began)
// and three sums: tick_work (arrival -> signed: the tick's own work, the send excluded), latency
// (P publish -> C sent: state handed over -> command handed to the kernel) and round
// (step_done -> apply: the eight hops, exactly their sum).
//
// Two hosts: every stamp is on its own host's clock, so state_transit, command_transit and the
// sums that contain them (latency, round) mix two clocks and mean nothing; the clock-free
// figure is transit_both_ways = (P receive - P publish) - (C signed - C arrival): both network
// legs together (sends included), each side's difference on its own clock. It is reported in
// both modes.
//
// Bad input: a chain with a stamp of 0 (not taken) is not recorded (counted in `incomplete`); one
// with a stamp earlier than the one before it (two hosts' clocks, or a stamping bug) records only
// transit_both_ways and is counted in `out_of_order`. Nothing allocates after
// construction (the histograms and the ring are sized there).
#include <array>
#include <cstdint>
#include <vector>

#include "common/stats/histogram.h"

namespace lvi::transport {

// The stamps of one chain and the command's send, CLOCK_MONOTONIC ns (0 = not taken).
struct ChainStamps {
  int64_t state_step_done = 0, state_publish = 0;                    // plant
  int64_t arrival = 0, decoded = 0, tick_start = 0, step_done = 0;   // controller
  int64_t command_signed = 0, command_sent = 0;                      // controller
  int64_t command_receive = 0, command_apply = 0;                    // plant
};

enum class Hop : int {
  kStateFill, kStateTransit, kVerifyDecode, kReleaseWait, kStep, kSign, kCommandTransit,
  kPlantHold, kCount
};
inline constexpr int kHopCount = static_cast<int>(Hop::kCount);
// The summary keys: "state_fill", "state_transit", ..., "plant_hold".
const char* ToString(Hop h);

enum class ChainCheck { kOk, kIncomplete, kOutOfOrder };

// The eight hops of `s` in microseconds. kIncomplete (a chain stamp or command_sent is 0) or
// kOutOfOrder (a chain stamp earlier than the previous one, or command_sent before
// command_signed) leave `us` unchanged.
ChainCheck HopsOf(const ChainStamps& s, std::array<double, kHopCount>& us) noexcept;

// Percentiles of one figure, us (all 0 when count == 0; see common/stats/histogram.h).
struct HopPercentiles {
  int64_t count = 0;
  double p50 = 0.0, p99 = 0.0, max = 0.0, mean = 0.0;
};

struct LoopTimingSummary {
  std::array<HopPercentiles, kHopCount> hops{};
  HopPercentiles command_send, state_send, tick_work, latency, round, transit_both_ways;
  HopPercentiles state_queue, state_pickup, state_pickup_woken;  // OnStateRead (count 0 if never)
  int64_t state_reads_unsplit = 0;  // OnStateRead calls with a stamp missing or out of order
  int64_t chains = 0;        // complete chains recorded
  int64_t incomplete = 0;    // a stamp missing (e.g. a command the plant never applied)
  int64_t out_of_order = 0;  // a stamp earlier than its predecessor (a clock or stamping bug)
};

// Pairs the two sides: OnTick with the controller's stamps of command `seq` (from its own tick
// or its control_status_t), OnPlantEcho with a state's echo of the plant's stamps. A chain is
// recorded once, when both are in: the first echo that reports the command applied (apply stamp
// non-zero), in either order (a logger may see the plant's echo before the controller's status:
// the plant applies a command as soon as it has it, the status goes out after it). Commands
// older than kRing ticks when their echo comes are not matched (counted incomplete).
class LoopTimer {
 public:
  static constexpr int kRing = 32;
  LoopTimer();

  // The stamps of command seq (>= 0); s's receive and apply fields are ignored.
  void OnTick(int64_t seq, const ChainStamps& s) noexcept;
  // A state (seq state_seq) with its publish stamp, the previous state's sendmsg return
  // (prev_sent, 0 = none) and the plant's stamps of command timed_seq (-1 = none).
  void OnPlantEcho(int64_t state_seq, int64_t publish, int64_t prev_sent, int64_t timed_seq,
                   int64_t receive, int64_t apply) noexcept;

  // A state read by this side: `publish` (its plant stamp), `kernel` (when the kernel queued it on
  // this side's socket, SO_TIMESTAMPNS on CLOCK_MONOTONIC) and `read` (when it was read), ns.
  // Recorded in state_queue and state_pickup when 0 < publish <= kernel <= read; otherwise
  // counted in state_reads_unsplit (no kernel stamp, e.g. memq, or an inconsistent one).
  // woken: the reader slept and the state woke it (state_pickup_woken too).
  void OnStateRead(int64_t publish, int64_t kernel, int64_t read, bool woken) noexcept;

  // A new plant run (its state seqs start again): state_send pairs only states of one run.
  void NewPlantRun() noexcept { last_state_seq_ = -1; last_publish_ = 0; }

  LoopTimingSummary Summarize() const;

 private:
  struct Slot {
    int64_t seq = -1;
    bool has_tick = false, has_echo = false, done = false;
    ChainStamps s;
  };
  void Record(Slot& slot) noexcept;

  std::vector<Slot> ring_;
  std::vector<stats::Histogram> hops_;
  stats::Histogram command_send_, state_send_, tick_work_, latency_, round_, both_ways_;
  stats::Histogram state_queue_, state_pickup_, state_pickup_woken_;
  int64_t last_state_seq_ = -1, last_publish_ = 0, reads_unsplit_ = 0;
  int64_t chains_ = 0, incomplete_ = 0, out_of_order_ = 0;
};

}  // namespace lvi::transport
