#pragma once
// The lvi_controller loop: owns time and transport around the pure Controller.
//
// Threads: a receive thread runs LCM's handle() on its own LCM instance, decodes and checks
// every state (StateDecoder) and keeps only the newest accepted one. The control thread owns a
// second LCM instance for publishing, so publish and handle never share an instance.
//
// Real time (Mode::kRealtime): wait for the first state, then tick at rate_hz on absolute
// deadlines of CLOCK_MONOTONIC (clock_nanosleep with TIMER_ABSTIME). The tick grid starts at
// the first state's arrival plus phase_us and is then phase-locked to the state arrivals (the
// grid origin moves by at most 20 us per tick towards "arrival + phase_us"), so that with a
// plant at the same rate each tick finds a fresh state; a tick that finds none waits up to
// fresh_wait_us for it before using the newest one it has. A tick that ends after the next deadline is an overrun: the missed
// cycles are counted (deadline_misses) and skipped, never caught up in a burst. Task time is,
// by default (task_clock_plant), the answered state's plant time minus that of the first state,
// so the reference matches the time the plant is at even when a simulated plant falls behind
// the wall clock; with task_clock_plant = false it is k / rate_hz for tick k (skipped cycles
// included).
// Lockstep (Mode::kLockstep): every new state is answered at once; task time is the plant's
// time minus the plant time of the first state. A republished state (FLAG_REPUBLISHED, same
// seq) gets the last command re-sent.
//
// Plant missing: no new state for state_timeout_s -> the loop stops commanding and reports it
// on stderr; if states resume within grace_s, the controller is Reset (it initialises from the
// measured state again) and commanding resumes; otherwise the loop exits with kPlantMissing.
// The loop ends with kCompleted when the task (duration + hold) is done, kInterrupted on
// SIGINT/SIGTERM (see RequestStop), kPlantMissing as above, kNoFirstState when no state came
// within startup_timeout_s.

#include <cstdint>
#include <string>

#include "controller/control/controller.h"
#include "lvi/wire_auth.h"

namespace lvi::control {

enum class LoopMode { kRealtime, kLockstep };

struct LoopOptions {
  LoopMode mode = LoopMode::kRealtime;
  double rate_hz = 1000.0;             // (0, 10000]
  std::string lcm_url;                 // "" = LCM's default (LCM_DEFAULT_URL)
  std::string state_channel = "PUMA560_STATE";
  std::string command_channel = "PUMA560_COMMAND";
  std::string status_channel = "PUMA560_CONTROL_STATUS";
  int64_t session_id = 1;              // non-zero; drawn at random by main
  int fifo_priority = 0;               // 0 = no SCHED_FIFO; 1..99
  bool lock_memory = false;            // mlockall(MCL_CURRENT | MCL_FUTURE)
  int cpu = -1;                        // pin the control thread to this CPU; -1 = no pinning
  bool quiet = false;                  // no progress lines on stderr
  double state_timeout_s = 0.1;        // no new state for this long -> plant missing
  double grace_s = 1.0;                // ... and exit if none arrives within this much more
  double startup_timeout_s = 10.0;     // wait this long for the first state
  double phase_us = 100.0;             // real time: tick offset after the first state's arrival
  double fresh_wait_us = 300.0;        // real time: wait this long for a state not yet answered
  bool task_clock_plant = true;        // real time: task time from the plant's state time
  // Verifies every state before it is read and signs every command and status
  // (lvi/wire_auth.h). The default has no key; lvi_controller sets it from --key-file or
  // --insecure.
  wire::Authenticator auth;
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
  int64_t overruns = 0;          // ticks that ended after the next deadline
  int64_t stale_ticks = 0;       // real time: ticks that found no new state
  int64_t states_accepted = 0;
  int64_t states_rejected = 0;
  int64_t states_malformed = 0;  // failed layout check or decode (truncated, fingerprint, lengths)
  int64_t rejected_size = 0, rejected_non_finite = 0, rejected_duplicate = 0, rejected_out_of_order = 0;
  int64_t rejected_wrong_plant = 0;     // states of another plant run (plant_session_id)
  int64_t states_unauthenticated = 0;   // dropped by the MAC check (sum of the three below)
  int64_t unauthenticated_too_short = 0, unauthenticated_unsigned = 0, unauthenticated_bad_mac = 0;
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
  bool fifo_active = false, memory_locked = false, cpu_pinned = false;
};

// The receive thread's layout check (after the MAC) before lcm-gen's decoder, which trusts the num_joints field (it
// resizes the arrays first: -1 throws, 2^31 - 1 allocates 3 x 16 GB): true when the bytes have
// exactly the layout of a joint_state_t with its own num_joints >= 0, i.e.
// len == 116 + 24 * num_joints (num_joints at byte 32). Failures count as states_malformed.
bool StateLayoutOk(const void* data, int len);

// Async-signal-safe: asks the loop to stop at the next tick. The request is never cleared, so
// one that arrives before RunControlLoop starts (e.g. during lvi_controller --resume's wait)
// still stops it at once.
void RequestStop();

// Runs the loop until one of the LoopExit conditions. Throws std::runtime_error on setup
// errors (LCM URL not usable, bad options); never throws once running.
LoopSummary RunControlLoop(Controller& controller, const LoopOptions& options);

// The summary as one line of JSON.
std::string SummaryJson(const LoopSummary& summary);

}  // namespace lvi::control
