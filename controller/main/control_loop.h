#pragma once
// The lvi_controller loop: owns time and transport around one ControllerNode
// (controller/lcm/controller_node.h: bytes in -> MAC, layout, decode, checks -> Controller::Step
// -> command, then status, out).
//
// One thread, one transport (node_transport.h: one lcm::LCM, or a mailbox in tests): the loop
// thread waits for the next state message itself and the tick starts when the state it answers
// arrives, so no hand-over between threads sits between a state and its command. SCHED_FIFO,
// mlockall and CPU pinning (LoopOptions) apply to that one thread.
//
// Both modes share the tick (ControllerNode::Tick: Step, the command published first, then the
// status, then the statistics) and the plant-missing rule (below).
//
// Real time (Mode::kRealtime): a fixed-rate grid of releases on CLOCK_MONOTONIC, release k =
// grid0 + k / rate_hz. Tick k waits (in the transport) for a state it has not answered, from its
// release until release + fresh_wait_us (at most 80 % of the period); it starts the moment that
// state arrives, but not within half a period of the tick before, unless its own release has
// passed (LoopOptions::spacing, EarliestStartNs; a state that comes early waits with
// clock_nanosleep TIMER_ABSTIME: never two ticks in one period). With no new state in that window
// it ticks on the newest state it has (a stale tick, counted). The grid is phase-locked to the
// state arrivals: grid0 moves by at most 20 us per tick towards "arrival - phase_us", so the
// release opens phase_us before the state is due and the tick starts on its arrival. A tick that
// ends after the next state is due (the next release + phase_us; ending earlier delays nothing)
// is an overrun: the missed cycles are counted (deadline_misses, misses_overrun) and skipped,
// never caught up in a burst. A state more than half a period late re-anchors the grid
// on its arrival; the whole periods it came late by are counted in deadline_misses too
// (misses_late_state; less than a period late: no cycle lost, the tick before it was stale). The
// re-anchor (Reanchor, PhaseLockCorrection below) moves the grid by whole periods by default,
// keeping its phase (the plant steps on a fixed grid and skips, never shifts: its next state
// comes on the old phase); only a second off-grid state in a row re-anchors on the arrival.
// Task time is, by default (task_clock_plant), the answered
// state's plant time minus that of the first state; with task_clock_plant = false it is
// k / rate_hz for tick k (skipped cycles included).
// Lockstep (Mode::kLockstep): every new state is answered at once; task time is the plant's
// time minus the plant time of the first state. A republished state (FLAG_REPUBLISHED, same
// seq) that arrived after the last command went out gets that command re-sent unchanged (same
// seq: ControllerNode::Resend); one that arrived before it (the loop was late: the plant asked
// for the answer it has since been sent) is not answered again.
//
// Challenge (both modes; docs/SECURITY.md, "Sessions and freshness"): the loop publishes a hello
// (ControllerNode::Hello) before it waits for its first state, and again, at most every
// HelloSender::kIntervalNs, whenever a verified state answers another challenge while no state
// was accepted for that long. Only states echoing this controller's session id are accepted.
//
// Plant missing (both modes): no state for state_timeout_s -> the loop stops commanding and
// reports it on stderr; if states resume within grace_s, the controller is Reset (it
// initialises from the measured state again) and commanding resumes; otherwise the loop exits
// with kPlantMissing. The loop ends with kCompleted when the task (duration + hold) is done,
// kInterrupted when the stop flag is raised (SIGINT/SIGTERM, see RequestStop), kPlantMissing as
// above, kNoFirstState when no state came within startup_timeout_s.

#include <atomic>
#include <cstdint>
#include <string>

#include "controller/control/controller.h"
#include "controller/lcm/controller_node.h"
#include "controller/main/node_transport.h"
#include "controller/main/tick_warmer.h"
#include "common/loop/loop_mode.h"
#include "common/loop/memory_lock.h"
#include "common/transport/loop_timing.h"
#include "lvi/channels.h"
#include "lvi/wire_auth.h"

namespace lvi::control {

using lvi::LoopMode;  // common/loop/loop_mode.h: the one loop-mode enum (the plant's too)

// How the real-time grid re-anchors on a state more than half a period off it (lvi_controller
// --reanchor): kPeriods moves it by whole periods (the phase kept) unless the previous new state
// was off the grid too; kArrival moves it onto the arrival (the phase too; the behaviour before).
enum class Reanchor { kPeriods, kArrival };
const char* ToString(Reanchor r);  // "periods", "arrival"

// One phase-lock correction of the grid (pure; RunControlLoop applies it to each new state).
// err_ns: the state's arrival minus the time it was due (its release + the phase lead), ns
// (negative: early); period_ns > 0 (otherwise the result is all zero). previous_off_grid: the
// new state before this one was off the grid too (a re-anchor).
//  |err_ns| <= period_ns / 2: shift_ns = err_ns / 8 clamped to +-20 us (the slew), no re-anchor;
//  otherwise reanchored = true, late_periods = the whole periods it came late by (err_ns / period_ns
//  for err_ns > 0, else 0), and shift_ns = floor(err_ns / period_ns) * period_ns with kPeriods
//  (the grid keeps its phase: its next release + the lead is the first due time on the old phase
//  after the arrival), or err_ns (the next release + the lead is the arrival + a period) with
//  kArrival or when previous_off_grid (two in a row: the plant's phase itself moved).
struct GridCorrection {
  int64_t shift_ns = 0;      // add to the grid's origin, ns
  int64_t late_periods = 0;  // deadline misses (misses_late_state)
  bool reanchored = false;   // counted in grid_reanchors
};
GridCorrection PhaseLockCorrection(int64_t err_ns, int64_t period_ns, Reanchor mode, bool previous_off_grid);

// How soon after the tick before a tick may start (lvi_controller --spacing): kHalfPeriod never
// two ticks within half a period (the rule before); kRelease the same, but never later than the
// tick's own release, so that a state that came after its release is answered at once even when
// the tick before started late (it answered a late state) less than half a period earlier.
enum class Spacing { kRelease, kHalfPeriod };
const char* ToString(Spacing s);  // "release", "half-period"

// The earliest start of the tick of the release at release_ns after a tick that started at
// last_start_ns (CLOCK_MONOTONIC ns; pure). period_ns > 0 (otherwise last_start_ns):
// last_start_ns + period_ns / 2, and with kRelease at most release_ns.
int64_t EarliestStartNs(int64_t last_start_ns, int64_t release_ns, int64_t period_ns, Spacing spacing);

struct LoopOptions {
  LoopMode mode = LoopMode::kRealtime;
  double rate_hz = 1000.0;             // (0, 10000]
  std::string lcm_url;                 // "" = LCM's default (LCM_DEFAULT_URL)
  std::string state_channel = lvi::kStateChannel;
  std::string command_channel = lvi::kCommandChannel;
  std::string status_channel = lvi::kStatusChannel;
  std::string target_channel = lvi::kTargetChannel;  // task_target_t ([targets] scenarios)
  int64_t session_id = 1;              // non-zero; drawn at random by main
  int fifo_priority = 0;               // 0 = no SCHED_FIFO; 1..99
  bool lock_memory = false;            // mlockall(MCL_CURRENT | MCL_FUTURE), the stack prefaulted
  int cpu = -1;                        // pin the control thread to this CPU; -1 = no pinning
  // RunControlLoop applies the three above to its thread. lvi_controller applies them itself
  // before it opens LCM (so that LCM's own receive thread inherits them) and sets this false.
  bool apply_realtime = true;
  bool quiet = false;                  // no progress lines on stderr
  double state_timeout_s = 0.1;        // no new state for this long -> plant missing
  double grace_s = 1.0;                // ... and exit if none arrives within this much more
  double startup_timeout_s = 10.0;     // wait this long for the first state
  double phase_us = 100.0;             // real time: a release opens this long before the state is due
  double fresh_wait_us = 300.0;        // real time: wait this long after a release for a new state
  // Real time: from each release, poll for the state without sleeping for this long (at most the
  // fresh-wait window; NodeTransport::SpinWindow: udpm only); it sleeps until the release, and
  // after the window. 0 = sleep in ppoll. Spinning saves the wake-up of this thread and the
  // sender's cost of waking it, for the CPU time spun (at most spin_us per period).
  double spin_us = 0.0;
  // Real time: at each release, when no new state is pending yet, rebuild the scheme's QP on the
  // newest accepted state (Controller::SchemeQp: the model terms, the reference and the QP that
  // Step builds; allocation-free, and Step after it is as without it, so no command changes) while
  // the state is still on its way: the tick's Step then finds the model's and the QP's memory and
  // code in the caches that the CPU's other tasks used while this thread slept (lvi_controller
  // --warm). Costs one QP build per period (a few us of CPU) and, without spin_us, a wake-up at
  // each release. Counted in LoopSummary::warm_ups. Off here; lvi_controller turns it on in real
  // time unless --no-warm (docs/dev/CONTROLLER-loop.md, seventh round: tick_work p99 lower in
  // 14 of 16 paired runs).
  bool warm = false;
  // With warm: the warm-up also runs the tick's wire code on copies (tick_warmer.h: the MAC check
  // and decode of the last state's datagram, the encode and signature of the last command into a
  // scratch buffer; no command changes). false (lvi_controller --warm-qp-only): the QP alone.
  bool warm_wire = true;
  bool task_clock_plant = true;        // real time: task time from the plant's state time
  Reanchor reanchor = Reanchor::kPeriods;  // real time: see PhaseLockCorrection
  Spacing spacing = Spacing::kRelease;     // real time: see EarliestStartNs
  // Verifies every state before it is read and signs every command and status
  // (lvi/wire_auth.h). The default has no key; lvi_controller sets it from --key-file or
  // --insecure.
  wire::Authenticator auth;
  // The stop flag the loop polls (at least every 20 ms); nullptr = the process-wide one that
  // RequestStop() raises.
  const std::atomic<bool>* stop = nullptr;
};

enum class LoopExit { kCompleted, kInterrupted, kPlantMissing, kNoFirstState };
const char* ToString(LoopExit e);  // "completed", "interrupted", "plant_missing", "no_first_state"

// Timing statistics of a run, from a fixed-memory histogram filled online (common/stats/
// histogram.h; allocated once before the loop, nothing grows with the run). count, max and mean
// are exact; p50, p90, p99, p999 are nearest-rank estimates with relative error < 1/128 (0.78 %,
// never above the true value; exact for the smallest and largest sample). All 0 when count == 0.
struct Percentiles {
  int64_t count = 0;
  double p50 = 0.0, p90 = 0.0, p99 = 0.0, p999 = 0.0, max = 0.0, mean = 0.0;  // us
};

struct LoopSummary {
  LoopExit exit = LoopExit::kNoFirstState;
  std::string mode;
  std::string scheme;
  double rate_hz = 0.0;
  int64_t ticks = 0;             // ticks run
  int64_t commands = 0;          // commands published (incl. re-sent ones)
  int64_t resent = 0;            // commands re-sent for republished states
  int64_t deadline_misses = 0;   // cycles skipped
  int64_t overruns = 0;          // ticks that ended after the next state was due
  // deadline_misses = misses_overrun + misses_late_state: the cycles skipped after overruns, and
  // the periods states came late by (the plant's side: a grid re-anchored on a late state).
  int64_t misses_overrun = 0, misses_late_state = 0;
  int64_t stale_ticks = 0;       // real time: ticks that found no new state
  int64_t states_accepted = 0;
  int64_t states_rejected = 0;
  int64_t states_malformed = 0;  // failed layout check or decode (truncated, fingerprint, lengths)
  int64_t rejected_size = 0, rejected_non_finite = 0, rejected_duplicate = 0, rejected_out_of_order = 0;
  int64_t rejected_wrong_plant = 0;     // states of another plant run (plant_session_id)
  int64_t rejected_wrong_challenge = 0; // states answering another challenge (recorded, replayed)
  int64_t hellos = 0;                   // hellos published (FLAG_HELLO)
  int64_t session_id = 0;               // this controller's session id and challenge
  int64_t states_unauthenticated = 0;   // dropped by the MAC check (sum of the four below)
  int64_t unauthenticated_too_short = 0, unauthenticated_unsigned = 0, unauthenticated_bad_mac = 0;
  int64_t unauthenticated_too_long = 0;  // longer than any lvi message: refused unhashed
  bool authenticated = false;           // a key was in use (false: --insecure)
  int64_t publish_errors = 0;           // encode or LCM publish failures
  int64_t states_republished = 0;
  int64_t plant_missing_events = 0;
  int64_t fallbacks = 0;
  int64_t clamped_ticks = 0;
  int64_t plant_at_limit_states = 0;   // answered states with FLAG_AT_POSITION_LIMIT (hard stop)
  int64_t plant_saturated_states = 0;  // answered states with FLAG_TORQUE_SATURATED
  int64_t solver_not_solved = 0;
  int max_iterations = 0;
  double max_ee_error = 0.0;       // m over the whole run
  double max_ee_error_task = 0.0;  // m while t <= duration
  double final_ee_error = 0.0;
  double task_time = 0.0;          // s, task time of the last tick
  Percentiles tick_us;             // compute: state in -> command out
  Percentiles latency_us;          // state publication -> command publication (wall clock)
  Percentiles wake_late_us;        // real time: wake-up after the deadline
  // Where the time goes, hop by hop, from the messages' CLOCK_MONOTONIC stamps (summary key
  // "hops_us"; common/transport/loop_timing.h): the chain of every command the plant reported
  // applied, from the plant's step that produced the answered state to the step that applied it.
  lvi::transport::LoopTimingSummary hops;
  bool fifo_active = false, memory_locked = false, cpu_pinned = false;
  // lvi_controller in real time: the PM QoS CPU-latency request it held through the loop, us
  // (common/loop/cpu_latency.h; summary key "cpu_latency_request_us"); -1 when none was held
  // (lockstep, --no-cpu-latency-request, or the kernel refused it).
  int32_t cpu_latency_request_us = -1;
  // The loop thread's CPU time (CLOCK_THREAD_CPUTIME_ID) and the wall time (CLOCK_MONOTONIC) from
  // the first state to the loop's end, s: their ratio is the share of its CPU the loop took
  // (what --spin-us costs).
  double loop_cpu_s = 0.0, loop_wall_s = 0.0;
  // The loop thread's page faults over the same span (summary key "page_faults"; none expected
  // with lock_memory: common/loop/memory_lock.h).
  lvi::loop::PageFaults page_faults;
  // Real time with --spin-us, udpm: new states whose read woke the loop from a sleep in the
  // transport (hops_us.state_pickup_woken), by where the kernel queued them: before the spin
  // window opened (an early state), or after it closed (a late one). Summary key "states_woken".
  int64_t woken_before_window = 0, woken_after_window = 0;
  int64_t grid_reanchors = 0;  // real time: states more than half a period off the grid (PhaseLock)
  std::string reanchor;        // LoopOptions::reanchor ("periods", "arrival"; summary key "reanchor")
  int64_t grid_phase_moves = 0;  // re-anchors that moved the grid's phase (onto the arrival)
  std::string spacing;           // LoopOptions::spacing ("release", "half-period"; summary key "spacing")
  bool warm = false;             // LoopOptions::warm, in real time (summary key "warm")
  int64_t warm_ups = 0;          // real time, LoopOptions::warm: SchemeQp builds at releases (key "warm_ups")
  bool warm_wire = false;        // the warm-up's wire half ran (warm and warm_wire; key "warm_wire")
  int64_t warm_wire_ups = 0;     // its reads + encodes that passed (TickWarmer::warmed; key "warm_wire_ups")
  // [targets] scenarios: the controller's and the node's target counters (the "targets" object).
  bool targets = false;
  ControllerCounters controller_counters;
  NodeTargetCounters target_counters;
};

// The layout check (after the MAC) before lcm-gen's decoder, which trusts the num_joints field (it
// resizes the arrays first: -1 throws, 2^31 - 1 allocates 3 x 16 GB): true when the bytes have
// exactly the layout of a joint_state_t with its own num_joints >= 0, i.e.
// len == 188 + 24 * num_joints (num_joints at byte 32; lvi/wire_check.h). Failures count as states_malformed.
bool StateLayoutOk(const void* data, int len);

// Async-signal-safe: asks the loop to stop at the next tick. The request is never cleared, so
// one that arrives before RunControlLoop starts (e.g. during lvi_controller --resume's wait)
// still stops it at once.
void RequestStop();

// Runs the loop on `transport` until one of the LoopExit conditions. Throws std::runtime_error
// on bad options; never throws once running.
LoopSummary RunControlLoop(Controller& controller, NodeTransport& transport, const LoopOptions& options);
// The same on one lcm::LCM opened at options.lcm_url (throws when it cannot be opened).
LoopSummary RunControlLoop(Controller& controller, const LoopOptions& options);

// lvi_controller --resume: waits up to options.startup_timeout_s for the first state `receiver`
// accepts (the same MAC, layout and decoder checks as the loop's; `receiver` must have been made
// with options.session_id as its challenge, so that only a state published after the plant heard
// this controller's hello counts). Sends a hello at once and again, at most every
// HelloSender::kIntervalNs, while states answer another challenge. False on timeout or stop.
bool WaitFirstState(NodeTransport& transport, StateReceiver& receiver, const LoopOptions& options);

// SCHED_FIFO, CPU pinning and mlockall for the calling thread as options ask; a one-line
// warning on stderr for each that is not permitted. Records what took effect in summary.
void ApplyRealtimeOptions(const LoopOptions& options, LoopSummary& summary);

// The summary as one line of JSON.
std::string SummaryJson(const LoopSummary& summary);

}  // namespace lvi::control
