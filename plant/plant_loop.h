#pragma once
// The plant's loops: they own time and transport (LCM handle, the clock). Used by lvi_plant and
// by tests that run the plant in a thread on memq://.
//
// Lockstep: publish state k, then wait for the accepted command that answers k (state_seq == k);
// step with its torque, publish k+1. If no answer arrives within republish_timeout, the same
// state (same seq, FLAG_REPUBLISHED) is published again, so one lost packet cannot stall the
// loop. Simulation time advances only by steps: deterministic, as fast as the controller.
// The watchdog does not run in lockstep (no step happens without a command).
//
// Real time: steps every dt on CLOCK_MONOTONIC with absolute deadlines (clock_nanosleep,
// TIMER_ABSTIME), applies the newest valid command (zero-order hold), and in kWaiting/kSafe
// hands the arm to the controlled stop (SafeStop: brake at the acceleration limits, then hold).
// A step with no command accepted since the previous step counts as "missing"; a deadline already passed counts the skipped periods as "late" (never caught up).
//
// Both stop when `stop` becomes true, after max_steps steps (if > 0) or after `duration` s of
// simulation time (if > 0).

#include <atomic>
#include <cstdint>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "common/loop/loop_mode.h"
#include "common/loop/memory_lock.h"
#include "common/stats/histogram.h"
#include "common/transport/udpm_bus.h"

#include "model/arm_model.h"
#include "lvi/channels.h"
#include "lvi/wire_auth.h"
#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/robot_state.h"
#include "plant/safe_stop.h"

namespace lvi::plant {

using lvi::LoopMode;  // common/loop/loop_mode.h: the one loop-mode enum

struct LoopSettings {
  LoopMode mode = LoopMode::kLockstep;
  double republish_timeout = 0.05;   // s (lockstep)
  int64_t max_steps = 0;             // 0 = unlimited
  double duration = 0.0;             // s of simulation time, 0 = unlimited
  double log_interval = 1.0;         // s between rejection lines on stderr
  std::string state_channel = lvi::kStateChannel;
  std::string command_channel = lvi::kCommandChannel;
  // Signs the states, verifies every command (lvi/wire_auth.h). The default has no key
  // (in-process tests); lvi_plant always sets it from --key-file or --insecure.
  wire::Authenticator auth;
  // Real time: at most this many messages are handled between two steps, so that a flood
  // cannot stall the physics (the rest wait in LCM's receive queue).
  int max_messages_per_step = 256;
  SafeStopSettings safe_stop;        // real time: the stop and hold of kWaiting/kSafe
  // Real time: sleep until this long before each step is due, then poll the clock until it is
  // (lvi_plant --spin-us; at most half the period, PlantWakeNs). 0: sleep until the step is due.
  // The timer's wake-up latency (30-60 us p50 on a VM) then delays the step, and its variance
  // moves the states' arrival at the controller out of the controller's spin window.
  double spin_s = 0.0;
};

struct LoopCounters {
  int64_t steps = 0;
  int64_t published = 0;             // every state publication, re-publications included
  int64_t republished = 0;           // lockstep timeouts
  int64_t late_cycles = 0;           // real time: whole periods skipped (PeriodsLost)
  int64_t missing_commands = 0;      // real time: steps without a new accepted command
  int64_t hold_steps = 0;            // steps in kWaiting or kSafe (SafeStop)
  int64_t standstill_steps = 0;      // hold steps that started at a monitored standstill
  int64_t saturated_steps = 0;
  int64_t limit_steps = 0;
  int64_t publish_errors = 0;
  int64_t received = 0, malformed = 0, handler_errors = 0;
  wire::AuthCounters auth;           // MAC check of every command-channel message
  FilterCounters filter;
  transport::RxCounters transport;   // the udpm bus's (has_transport), not the LCM library's
  bool has_transport = false;
  double wall_seconds = 0.0;         // loop wall time
  double cpu_seconds = 0.0;          // the loop thread's CPU time over it (what --spin-us costs)
  double sim_seconds = 0.0;
  // The loop thread's page faults from the loop's start to its end (common/loop/memory_lock.h;
  // summary key "page_faults"), and whether lvi_plant locked its memory (key "mlockall").
  loop::PageFaults faults;
  bool memory_locked = false;
  // The CPU-latency request lvi_plant held through the loop, us (--cpu-latency-us; summary key
  // "cpu_latency_request_us"); -1 when none was held.
  int32_t cpu_latency_request_us = -1;
  // Real time, us, from fixed-memory histograms filled per step (common/stats/histogram.h; count
  // 0 in lockstep): the step's wake-up after it was due (WaitForStep's return - due: the timer's
  // lateness, or a preemption of the spin), the physics (BulletPlant::Step alone) and the state's
  // lateness as the plant publishes it (due -> the state handed to Publish: wake-up, drain,
  // filter, physics and fill). Summary keys "wake_late_us", "step_us", "state_late_us".
  stats::HistogramSummary wake_late_us, step_us, state_late_us;
};

// Runs the loop until a stop condition. `model` is the controller model the plant was built
// from (SafeStop: its dynamics and limits). The plant state at entry is the start state (state seq 0).
LoopCounters RunPlantLoop(lcm::LCM& lcm, BulletPlant& plant, const model::Model& model,
                          CommandFilter& filter, const LoopSettings& settings,
                          const std::atomic<bool>& stop);

// The same loop on lvictl's udpm socket (common/transport/udpm_bus.h; lvi_plant's default for
// udpm:// URLs): the bus must have been opened for settings.command_channel.
LoopCounters RunPlantLoop(transport::UdpmBus& bus, BulletPlant& plant, const model::Model& model,
                          CommandFilter& filter, const LoopSettings& settings,
                          const std::atomic<bool>& stop);

// Real time: the whole periods a step lost when its work ended at `after` and the next step was
// due at `next` (s, one clock; period > 0). 0 when it ended before `next`, and also when it ended
// less than a period after it: that step then starts at once, late by less than a period, as
// cyclictest counts a wake-up late only past the period. Else floor((after - next) / period):
// those periods are skipped, never caught up in a burst. (The rule was "any lateness skips a
// whole period": at 4 kHz that turned every step that ended a few us late into a state a whole
// period late, a deadline miss of the controller's.)
int64_t PeriodsLost(double after, double next, double period);

// Real time: when the plant's timer sleep before a step due at due_ns ends (CLOCK_MONOTONIC ns),
// the rest up to due_ns being spun: due_ns - spin_ns, with spin_ns clamped to [0, period_ns / 2]
// (the spin never takes more than half of the CPU; a negative or NaN-born value spins nothing).
int64_t PlantWakeNs(int64_t due_ns, int64_t spin_ns, int64_t period_ns);

// Real time: waits for the step due at due_ns (CLOCK_MONOTONIC ns): a timer sleep to PlantWakeNs,
// then polls the clock up to due_ns, so it returns at due_ns or later (never before), and with
// spin_ns > 0 not a timer wake-up latency after it. A raised `stop` ends the poll (the sleep ends
// early only on a signal, as clock::SleepUntilNs; the loop's stop handler raises one).
void WaitForStep(int64_t due_ns, int64_t spin_ns, int64_t period_ns, const std::atomic<bool>& stop);

// One JSON object on one line (no trailing newline) with every counter.
std::string CountersJson(const LoopCounters& c, LoopMode mode);

// The Bullet plant's measured state as the adapter publishes it (plant/robot_state.h): time =
// steps x dt in whole microseconds; the vectors are the plant's own (valid until its next Step).
RobotState StateOf(const BulletPlant& plant);

// The joint_state_t FLAG_* bits of a step (FLAG_TORQUE_SATURATED, FLAG_AT_POSITION_LIMIT).
int32_t StepFlags(const StepInfo& info);

}  // namespace lvi::plant
