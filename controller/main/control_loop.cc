#include "controller/main/control_loop.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>

#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include "common/clock/clock.h"
#include "controller/lcm/target_summary.h"
#include "common/stats/histogram.h"
#include "common/transport/loop_timing_json.h"
#include "lvi/wire_check.h"

namespace lvi::control {

bool StateLayoutOk(const void* data, int len) { return lvi::JointStateLayoutOk(data, len); }

const char* ToString(Reanchor r) { return r == Reanchor::kPeriods ? "periods" : "arrival"; }

const char* ToString(Spacing s) { return s == Spacing::kRelease ? "release" : "half-period"; }

int64_t EarliestStartNs(int64_t last_start_ns, int64_t release_ns, int64_t period_ns, Spacing spacing) {
  if (period_ns <= 0) return last_start_ns;
  const int64_t half = last_start_ns + period_ns / 2;
  return spacing == Spacing::kRelease ? std::min(half, release_ns) : half;
}

GridCorrection PhaseLockCorrection(int64_t err_ns, int64_t period_ns, Reanchor mode, bool previous_off_grid) {
  GridCorrection c;
  if (period_ns <= 0) return c;
  if (err_ns <= period_ns / 2 && err_ns >= -period_ns / 2) {
    c.shift_ns = std::clamp<int64_t>(err_ns / 8, -20000, 20000);
    return c;
  }
  c.reanchored = true;
  // A state late by less than one period loses no cycle (the tick before it was stale, counted
  // in stale_ticks), as cyclictest counts a wake-up late only past the period.
  if (err_ns > 0) c.late_periods = err_ns / period_ns;
  if (mode == Reanchor::kArrival || previous_off_grid) {
    c.shift_ns = err_ns;
    return c;
  }
  const int64_t whole = err_ns / period_ns - (err_ns % period_ns < 0 ? 1 : 0);  // floor
  c.shift_ns = whole * period_ns;
  return c;
}

namespace {

std::atomic<bool> g_stop{false};

using lvi::clock::MonotonicNs;
constexpr int64_t kPollSliceNs = 20000000;  // the stop flag is checked at least this often

Percentiles Summarize(const lvi::stats::Histogram& h) {
  Percentiles p;
  if (h.empty()) return p;
  const lvi::stats::HistogramSummary s = h.Summarize();
  p.count = s.count;
  p.p50 = s.p50;
  p.p90 = s.p90;
  p.p99 = s.p99;
  p.p999 = s.p999;
  p.max = s.max;
  p.mean = s.mean;
  return p;
}

// One run of the loop: the node, the transport, the statistics and the plant-missing state.
struct Run final : StateSink {
  Run(Controller& c, NodeTransport& t, const LoopOptions& opt)
      : controller(c), node(c, NodeOptionsOf(opt)), tr(t), o(opt),
        warmer(c.num_joints(), opt.auth, opt.state_channel, opt.command_channel),
        warm_wire(opt.mode == LoopMode::kRealtime && opt.warm && opt.warm_wire),
        stop(opt.stop != nullptr ? *opt.stop : g_stop),
        period_ns(static_cast<int64_t>(std::llround(1e9 / opt.rate_hz))),
        timeout_ns(static_cast<int64_t>(opt.state_timeout_s * 1e9)),
        grace_ns(static_cast<int64_t>(opt.grace_s * 1e9)),
        duration(c.scenario().duration) {}

  static NodeOptions NodeOptionsOf(const LoopOptions& o) {
    NodeOptions n;
    n.session_id = o.session_id;
    n.state_channel = o.state_channel;
    n.command_channel = o.command_channel;
    n.status_channel = o.status_channel;
    n.target_channel = o.target_channel;
    n.auth = o.auth;
    return n;
  }

  // Transport callback: a target goes through the node's checks (planned at the next tick).
  void OnTargetBytes(const void* data, int len) override { node.OnTargetBytes(data, len); }

  // Transport callback: every state message goes through the node's checks.
  void OnStateBytes(const void* data, int len, int64_t arrival_ns, RxInfo rx) override {
    const StateEvent e = node.OnBytes(data, len, arrival_ns);
    if (node.receiver().last_wrong_challenge()) MaybeHello(arrival_ns);
    if (e == StateEvent::kNew) {
      // state_transit split at the kernel's stamp (hops_us.state_queue / state_pickup): udpm only.
      if (rx.kernel_arrival_ns != 0) {
        timer.OnStateRead(node.receiver().meta().publish_mono_ns, rx.kernel_arrival_ns, arrival_ns, rx.woken);
      }
      if (rx.woken && spin_until_ns > spin_from_ns) {  // a wake-up the spin window did not save
        ++(rx.kernel_arrival_ns < spin_from_ns ? s.woken_before_window : s.woken_after_window);
      }
      if (warm_wire) warmer.Remember(data, len);  // the next warm-up's read
      pending_new = true;
      pending_rep = false;  // a new state supersedes a re-publication of the old one
      new_arrival_ns = arrival_ns;
      alive_ns = arrival_ns;
    } else if (e == StateEvent::kRepublished) {
      pending_rep = true;
      rep_arrival_ns = arrival_ns;
      alive_ns = arrival_ns;
    }
  }

  // A verified state answered another challenge: the plant has not heard this controller (it
  // started, the plant restarted, or a hello was lost), or it serves another live controller,
  // or the state is a recording. Announce again, at most once per HelloSender::kIntervalNs and
  // only while no state was accepted for as long (docs/SECURITY.md).
  // The first such state after the start-up hello is answered at once (that hello may have gone
  // out before the plant listened; a lockstep plant then waits for its republish timeout).
  void MaybeHello(int64_t now_ns) {
    if (now_ns - alive_ns < HelloSender::kIntervalNs) return;
    if (node.hellos() > 1 && now_ns - last_hello_ns < HelloSender::kIntervalNs) return;
    node.Hello(&tr);
    last_hello_ns = now_ns;
  }

  bool stopped() const { return stop.load(std::memory_order_relaxed); }

  Controller& controller;
  ControllerNode node;
  NodeTransport& tr;
  const LoopOptions& o;
  TickWarmer warmer;  // LoopOptions::warm_wire
  const bool warm_wire;
  const std::atomic<bool>& stop;
  const int64_t period_ns, timeout_ns, grace_ns;
  const double duration;
  LoopSummary s;
  // Fixed-size histograms allocated once here (nothing grows with the run).
  lvi::stats::Histogram tick_us, latency_us, wake_us;
  lvi::transport::LoopTimer timer;  // the hop breakdown (hops_us), sized once here
  bool pending_new = false, pending_rep = false, missing = false;
  int64_t new_arrival_ns = 0, alive_ns = 0, receive_errors = 0, next_progress = 0;
  int64_t last_command_ns = 0;  // CLOCK_MONOTONIC when the last command was published
  int64_t rep_arrival_ns = 0;   // arrival of the newest re-publication
  int64_t last_hello_ns = 0;
  int64_t spin_from_ns = 0, spin_until_ns = 0;  // real time: the current spin window
  bool off_grid = false;  // real time: the last new state re-anchored the grid (PhaseLock)
  double t_plant0 = 0.0;
};

// Receives until a new state (or, with republished, a re-publication) is pending, `until_ns`
// passes or the stop flag is raised; then takes what is already queued without waiting (at most
// kDrainMax messages), so that a tick after a stall answers the newest state, not a backlog.
constexpr int kDrainMax = 64;
bool IsMore(RxResult x) { return x == RxResult::kMessage || x == RxResult::kBudgetSpent; }
void ReceiveUntil(Run& r, int64_t until_ns, bool republished) {
  while (!r.pending_new && !(republished && r.pending_rep) && !r.stopped()) {
    const int64_t now = MonotonicNs();
    if (now >= until_ns) return;
    if (r.tr.Receive(std::min(until_ns, now + kPollSliceNs), r) == RxResult::kError) {
      ++r.receive_errors;  // do not spin on a broken transport
      lvi::clock::SleepUntilNs(std::min(until_ns, now + 1000000));
    }
  }
  // kMessage or kBudgetSpent: more may be queued.
  for (int i = 0; i < kDrainMax && IsMore(r.tr.Receive(0, r)); ++i) {
  }
}

// The plant's echo in the answered state (its stamps of an earlier command), then this tick's.
void RecordHops(Run& r) {
  const StateMeta& m = r.node.receiver().meta();
  r.timer.OnPlantEcho(r.node.receiver().state().seq, m.publish_mono_ns, m.prev_sent_mono_ns,
                      m.timed_command_seq, m.command_receive_mono_ns, m.command_apply_mono_ns);
  const TickStamps& t = r.node.tick_stamps();
  lvi::transport::ChainStamps c;
  c.state_step_done = t.state_step_done;
  c.state_publish = t.state_publish;
  c.arrival = t.arrival;
  c.decoded = t.decoded;
  c.tick_start = t.tick_start;
  c.step_done = t.step_done;
  c.command_signed = t.command_signed;
  c.command_sent = t.command_sent;
  r.timer.OnTick(r.node.command_msg().seq, c);
}

void Record(Run& r, const Command& c, double t) {
  LoopSummary& s = r.s;
  const int32_t flags = r.node.receiver().meta().flags;
  ++s.ticks;
  if (flags & lvi::joint_state_t::FLAG_AT_POSITION_LIMIT) ++s.plant_at_limit_states;
  if (flags & lvi::joint_state_t::FLAG_TORQUE_SATURATED) ++s.plant_saturated_states;
  s.task_time = t;
  s.max_ee_error = std::max(s.max_ee_error, c.status.ee_error);
  if (t <= r.duration) s.max_ee_error_task = std::max(s.max_ee_error_task, c.status.ee_error);
  s.final_ee_error = c.status.ee_error;
  r.tick_us.Add(r.node.status_msg().tick_us);
  RecordHops(r);
  const int64_t state_wall = r.node.receiver().meta().publish_wall_utime;
  if (state_wall > 0) {
    r.latency_us.Add(static_cast<double>(r.node.command_msg().publish_wall_utime - state_wall));
  }
  if (r.o.quiet || s.ticks < r.next_progress) return;
  r.next_progress = s.ticks + static_cast<int64_t>(r.o.rate_hz);
  std::fprintf(stderr, "lvi_controller: t=%6.3f s  |e|=%.3e m  solver=%s iter=%d  fallback=%d  misses=%lld\n",
               t, c.status.ee_error, c.status.solver_used ? c.status.solver_status_name : "none",
               c.status.iterations, c.status.fallback ? 1 : 0, static_cast<long long>(s.deadline_misses));
}

// The tick both modes share: Step, command out first, status, statistics. True when the task
// is done.
bool Tick(Run& r, double t, int64_t t_in) {
  r.pending_new = false;
  const Command& c = r.node.Tick(t, t_in, r.s.deadline_misses, &r.tr);
  r.last_command_ns = MonotonicNs();
  Record(r, c, t);
  return r.controller.Finished(t);
}

enum class Health { kOk, kMissing, kGone };

// The plant-missing rule both modes share (see control_loop.h).
Health CheckPlant(Run& r, int64_t now) {
  const int64_t silent = now - r.alive_ns;
  if (silent > r.timeout_ns) {
    if (!r.missing) {
      r.missing = true;
      ++r.s.plant_missing_events;
      r.node.SetPlantMissingEvents(r.s.plant_missing_events);
      std::fprintf(stderr, "lvi_controller: no state for %.0f ms: plant missing, commanding stopped\n",
                   r.o.state_timeout_s * 1e3);
    }
    if (silent > r.timeout_ns + r.grace_ns) {
      std::fprintf(stderr, "lvi_controller: plant still missing after %.1f s grace, exiting\n", r.o.grace_s);
      return Health::kGone;
    }
    return Health::kMissing;
  }
  if (r.missing) {
    r.missing = false;
    r.controller.Reset();
    std::fprintf(stderr, "lvi_controller: states resumed; controller re-initialised from the measured state\n");
  }
  return Health::kOk;
}

LoopExit RunLockstep(Run& r) {
  for (;;) {
    ReceiveUntil(r, MonotonicNs() + std::min(r.timeout_ns, kPollSliceNs), true);
    if (r.stopped()) return LoopExit::kInterrupted;
    const int64_t t_in = MonotonicNs();
    if (r.pending_new) {
      CheckPlant(r, t_in);  // states are back: resets after a missing plant
      if (Tick(r, r.node.receiver().state().t - r.t_plant0, t_in)) return LoopExit::kCompleted;
    } else if (r.pending_rep) {
      r.pending_rep = false;
      // A re-publication that arrived before our last command went out asked for an answer the
      // plant has since been sent (the loop was late, e.g. a host stall): not answered again.
      if (r.rep_arrival_ns > r.last_command_ns) {
        r.node.Resend(&r.tr);  // the plant did not get our answer: the same command again
        r.last_command_ns = MonotonicNs();
      }
    } else if (CheckPlant(r, t_in) == Health::kGone) {
      return LoopExit::kPlantMissing;
    }
  }
}

// Phase lock: moves the grid so that releases fall phase_us before state arrivals
// (PhaseLockCorrection, control_loop.h). A small error is corrected by at most 20 us per tick; an
// error of more than half a period (after a stall or an overrun the state answered belongs to a
// release the grid skipped) re-anchors the grid at once, so that a slip never leaves every later
// tick waiting a period for its release. The rate stays fixed: releases stay one period apart.
// A forward re-anchor skips the whole periods the state came late by: they are counted as
// deadline misses (the grid is kept, not the count: a gap never hides the periods it cost).
void PhaseLock(Run& r, int64_t release, int64_t lead_ns, int64_t& grid0) {
  const int64_t err = (r.new_arrival_ns - release) - lead_ns;
  const GridCorrection c = PhaseLockCorrection(err, r.period_ns, r.o.reanchor, r.off_grid);
  r.off_grid = c.reanchored;
  if (c.reanchored) ++r.s.grid_reanchors;
  if (c.reanchored && c.shift_ns % r.period_ns != 0) ++r.s.grid_phase_moves;
  r.s.deadline_misses += c.late_periods;
  r.s.misses_late_state += c.late_periods;
  grid0 += c.shift_ns;
}

// LoopOptions::warm: the scheme's QP on the newest accepted state at the last tick's task time,
// its result unused (Step recomputes every term SchemeQp writes), then (warm_wire) the tick's
// read and encode on copies (TickWarmer: nothing of the node changes). An accepted state has the
// model's sizes and finite values, so SchemeQp cannot throw; the catch keeps the loop's no-throw.
void WarmUp(Run& r) {
  const JointState& st = r.node.receiver().state();
  try {
    r.controller.SchemeQp(st.q, st.qd, r.s.task_time);
    ++r.s.warm_ups;
  } catch (...) {
  }
  if (r.warm_wire && r.node.have_command()) r.warmer.Warm(r.node.command_msg());
}

LoopExit RunRealtime(Run& r) {
  const int64_t lead_ns = static_cast<int64_t>(r.o.phase_us * 1e3);
  const int64_t window_ns = std::min(static_cast<int64_t>(r.o.fresh_wait_us * 1e3), r.period_ns * 4 / 5);
  const int64_t spin_ns = std::min(static_cast<int64_t>(r.o.spin_us * 1e3), window_ns);
  int64_t grid0 = r.new_arrival_ns - lead_ns;  // the first state is answered at once
  const double period_s = static_cast<double>(r.period_ns) * 1e-9;
  int64_t last_start = 0;
  for (int64_t k = 0;;) {
    const int64_t release = grid0 + k * r.period_ns;
    // The spin window opens at the release, not before: a thread at SCHED_FIFO that spun from
    // the end of its last tick starved its CPU until the kernel's fair server preempted it.
    if (spin_ns > 0) {
      r.spin_from_ns = release;
      r.spin_until_ns = release + spin_ns;
      r.tr.SpinWindow(r.spin_from_ns, r.spin_until_ns);
    }
    if (r.o.warm && r.s.ticks > 0) {  // up to the release (a state that comes earlier ends it)
      if (!r.pending_new) ReceiveUntil(r, release, false);
      if (!r.pending_new && !r.stopped()) WarmUp(r);
    }
    ReceiveUntil(r, release + window_ns, false);
    if (r.stopped()) return LoopExit::kInterrupted;
    // Never two ticks within half a period (a burst of queued states is one tick: the newest),
    // with Spacing::kRelease unless the tick's release has passed (EarliestStartNs).
    const int64_t earliest = EarliestStartNs(last_start, release, r.period_ns, r.o.spacing);
    if (MonotonicNs() < earliest) lvi::clock::SleepUntilNs(earliest, [&r] { return r.stopped(); });
    const int64_t t_in = MonotonicNs();
    last_start = t_in;
    if (r.pending_new) {
      r.wake_us.Add(1e-3 * static_cast<double>(t_in - std::max(earliest, r.new_arrival_ns)));
      PhaseLock(r, release, lead_ns, grid0);
    } else {
      ++r.s.stale_ticks;
    }
    const Health h = CheckPlant(r, t_in);
    if (h == Health::kGone) return LoopExit::kPlantMissing;
    if (h == Health::kOk) {
      const double t = r.o.task_clock_plant ? r.node.receiver().state().t - r.t_plant0
                                            : static_cast<double>(k) * period_s;
      if (Tick(r, t, t_in)) return LoopExit::kCompleted;
    }
    // Overrun: the tick ended after the next state was due (the next release + the phase lead:
    // a tick that ends before then delays nothing) -> skip the missed cycles, no burst.
    const int64_t next = grid0 + (k + 1) * r.period_ns;
    const int64_t due = next + lead_ns;
    const int64_t now = MonotonicNs();
    if (now > due) {
      const int64_t missed = (now - due) / r.period_ns + 1;
      r.s.deadline_misses += missed;
      r.s.misses_overrun += missed;
      ++r.s.overruns;
      k += missed + 1;
    } else {
      ++k;
    }
  }
}

void FillSummary(Run& r) {
  LoopSummary& s = r.s;
  const StateReceiver& rx = r.node.receiver();
  const StateDecoderCounters& dc = rx.counters();
  const ControllerCounters& cc = r.controller.counters();
  s.commands = r.node.counters().commands;
  s.resent = r.node.counters().resent;
  s.publish_errors = r.node.counters().publish_errors;
  s.states_accepted = dc.accepted;
  s.states_rejected = dc.rejected;
  s.states_malformed = rx.malformed();
  s.rejected_size = dc.size;
  s.rejected_non_finite = dc.non_finite;
  s.rejected_duplicate = dc.duplicate;
  s.rejected_out_of_order = dc.out_of_order;
  s.rejected_wrong_plant = dc.wrong_plant;
  s.rejected_wrong_challenge = dc.wrong_challenge;
  s.hellos = r.node.hellos();
  s.states_unauthenticated = rx.unauthenticated();
  s.unauthenticated_too_short = rx.unauthenticated(wire::AuthCheck::kTooShort);
  s.unauthenticated_unsigned = rx.unauthenticated(wire::AuthCheck::kUnsigned);
  s.unauthenticated_bad_mac = rx.unauthenticated(wire::AuthCheck::kBadMac);
  s.unauthenticated_too_long = rx.unauthenticated(wire::AuthCheck::kTooLong);
  s.states_republished = dc.republished;
  s.fallbacks = cc.fallbacks;
  s.targets = r.controller.scenario().path == Scenario::Path::kTargets;
  s.controller_counters = cc;
  s.target_counters = r.node.target_counters();
  s.clamped_ticks = cc.clamped_ticks;
  s.solver_not_solved = cc.solver_not_solved;
  s.max_iterations = cc.max_iterations;
  s.tick_us = Summarize(r.tick_us);
  s.latency_us = Summarize(r.latency_us);
  s.wake_late_us = Summarize(r.wake_us);
  s.hops = r.timer.Summarize();
  s.warm_wire_ups = r.warmer.warmed();
}

void CheckOptions(const LoopOptions& o) {
  if (!(o.rate_hz > 0.0 && o.rate_hz <= 10000.0)) {
    throw std::runtime_error("--rate: expected a rate in (0, 10000] Hz, got " + std::to_string(o.rate_hz));
  }
  if (o.session_id == 0) throw std::runtime_error("session id must be non-zero");
  if (!(o.state_timeout_s > 0.0)) throw std::runtime_error("--state-timeout: expected a value > 0 s");
  if (!(o.spin_us >= 0.0)) throw std::runtime_error("--spin-us: expected a value >= 0 us");
}

// Adapts a StateReceiver to the transport's sink (WaitFirstState), with the loop's hello rule
// (Run::MaybeHello) until a state answers the receiver's challenge.
struct FirstStateSink final : StateSink {
  FirstStateSink(StateReceiver& r, NodeTransport& t, const LoopOptions& o)
      : rx(r), tr(t), hello(static_cast<int>(r.state().q.size()), o.session_id, o.auth, o.command_channel) {}
  void OnStateBytes(const void* data, int len, int64_t arrival_ns, RxInfo /*rx*/) override {
    if (rx.OnBytes(data, len) == StateEvent::kNew) have = true;
    if (rx.last_wrong_challenge() && (hello.sent() < 2 || arrival_ns - last_hello_ns >= HelloSender::kIntervalNs)) {
      Hello(arrival_ns);  // the first at once, as Run::MaybeHello
    }
  }
  void Hello(int64_t now_ns) {
    hello.Send(0, lvi::clock::WallUs(), &tr);
    last_hello_ns = now_ns;
  }
  StateReceiver& rx;
  NodeTransport& tr;
  HelloSender hello;
  int64_t last_hello_ns = 0;
  bool have = false;
};

}  // namespace

const char* ToString(LoopExit e) {
  switch (e) {
    case LoopExit::kCompleted: return "completed";
    case LoopExit::kInterrupted: return "interrupted";
    case LoopExit::kPlantMissing: return "plant_missing";
    case LoopExit::kNoFirstState: return "no_first_state";
  }
  return "unknown";
}

void RequestStop() { g_stop.store(true); }

void ApplyRealtimeOptions(const LoopOptions& o, LoopSummary& s) {
  if (o.lock_memory) {
    if (lvi::loop::LockMemory()) {  // and the stack prefaulted
      s.memory_locked = true;
    } else {
      std::fprintf(stderr, "lvi_controller: warning: mlockall failed (%s); running with pageable memory\n",
                   std::strerror(errno));
    }
  }
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(o.cpu, &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (rc == 0) {
      s.cpu_pinned = true;
    } else {
      std::fprintf(stderr, "lvi_controller: warning: cannot pin to CPU %d (%s); running unpinned\n",
                   o.cpu, std::strerror(rc));
    }
  }
  if (o.fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = o.fifo_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (rc == 0) {
      s.fifo_active = true;
    } else {
      std::fprintf(stderr,
                   "lvi_controller: warning: SCHED_FIFO priority %d not permitted (%s); running with "
                   "the default scheduler (needs CAP_SYS_NICE or an rtprio limit)\n",
                   o.fifo_priority, std::strerror(rc));
    }
  }
}


bool WaitFirstState(NodeTransport& transport, StateReceiver& receiver, const LoopOptions& o) {
  const std::atomic<bool>& stop = o.stop != nullptr ? *o.stop : g_stop;
  FirstStateSink sink(receiver, transport, o);
  sink.Hello(MonotonicNs());
  const int64_t until = MonotonicNs() + static_cast<int64_t>(o.startup_timeout_s * 1e9);
  for (int64_t now = MonotonicNs(); !sink.have && !stop.load() && now < until; now = MonotonicNs()) {
    if (transport.Receive(std::min(until, now + kPollSliceNs), sink) == RxResult::kError) {
      lvi::clock::SleepUntilNs(std::min(until, now + 1000000));
    }
  }
  return sink.have;
}

LoopSummary RunControlLoop(Controller& controller, NodeTransport& transport, const LoopOptions& o) {
  CheckOptions(o);
  // The stop flag is not cleared here: a stop requested before the loop starts must not be lost.
  auto run = std::make_unique<Run>(controller, transport, o);
  Run& r = *run;
  r.s.authenticated = o.auth.secure();
  r.s.session_id = o.session_id;
  r.s.mode = ToString(o.mode);
  r.s.scheme = controller.scheme();
  r.s.rate_hz = o.rate_hz;
  r.s.reanchor = ToString(o.reanchor);
  r.s.spacing = ToString(o.spacing);
  r.s.warm = o.mode == LoopMode::kRealtime && o.warm;
  r.s.warm_wire = r.warm_wire;
  if (o.apply_realtime) ApplyRealtimeOptions(o, r.s);

  r.node.Hello(&r.tr);  // the challenge first: the plant echoes it from its next state on
  r.last_hello_ns = MonotonicNs();
  ReceiveUntil(r, MonotonicNs() + static_cast<int64_t>(o.startup_timeout_s * 1e9), false);
  if (!r.pending_new) {
    r.s.exit = r.stopped() ? LoopExit::kInterrupted : LoopExit::kNoFirstState;
  } else {
    r.t_plant0 = r.node.receiver().state().t;
    const int64_t cpu0 = lvi::clock::ThreadCpuNs(), wall0 = MonotonicNs();
    const lvi::loop::PageFaults faults0 = lvi::loop::ThreadFaults();
    r.s.exit = o.mode == LoopMode::kRealtime ? RunRealtime(r) : RunLockstep(r);
    r.s.page_faults = lvi::loop::ThreadFaults() - faults0;
    r.s.loop_cpu_s = 1e-9 * static_cast<double>(lvi::clock::ThreadCpuNs() - cpu0);
    r.s.loop_wall_s = 1e-9 * static_cast<double>(MonotonicNs() - wall0);
  }
  FillSummary(r);
  return r.s;
}

LoopSummary RunControlLoop(Controller& controller, const LoopOptions& o) {
  CheckOptions(o);
  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM with URL '" + o.lcm_url + "'");
  LcmTransport transport(lcm, o.state_channel, o.target_channel);
  return RunControlLoop(controller, transport, o);
}

std::string SummaryJson(const LoopSummary& s) {
  auto pct = [](const Percentiles& p) {
    return nlohmann::json{{"count", p.count}, {"p50", p.p50}, {"p90", p.p90}, {"p99", p.p99},
                          {"p999", p.p999}, {"max", p.max}, {"mean", p.mean}};
  };
  nlohmann::json j = {
      {"exit", ToString(s.exit)},
      {"mode", s.mode},
      {"scheme", s.scheme},
      {"rate_hz", s.rate_hz},
      {"ticks", s.ticks},
      {"commands", s.commands},
      {"resent", s.resent},
      {"deadline_misses", s.deadline_misses},
      {"overruns", s.overruns},
      {"misses_overrun", s.misses_overrun},
      {"misses_late_state", s.misses_late_state},
      {"stale_ticks", s.stale_ticks},
      {"states_accepted", s.states_accepted},
      {"states_rejected", s.states_rejected},
      {"states_malformed", s.states_malformed},
      {"rejected", {{"size", s.rejected_size}, {"non_finite", s.rejected_non_finite},
                    {"duplicate", s.rejected_duplicate}, {"out_of_order", s.rejected_out_of_order},
                    {"wrong_plant", s.rejected_wrong_plant},
                    {"wrong_challenge", s.rejected_wrong_challenge}}},
      {"hellos", s.hellos},
      {"session_id", s.session_id},
      {"states_unauthenticated", s.states_unauthenticated},
      {"unauthenticated", {{"too_short", s.unauthenticated_too_short},
                           {"unsigned", s.unauthenticated_unsigned},
                           {"bad_mac", s.unauthenticated_bad_mac},
                           {"too_long", s.unauthenticated_too_long}}},
      {"publish_errors", s.publish_errors},
      {"authenticated", s.authenticated},
      {"states_republished", s.states_republished},
      {"plant_missing_events", s.plant_missing_events},
      {"fallbacks", s.fallbacks},
      {"plant_at_limit_states", s.plant_at_limit_states},
      {"plant_saturated_states", s.plant_saturated_states},
      {"clamped_ticks", s.clamped_ticks},
      {"solver_not_solved", s.solver_not_solved},
      {"max_iterations", s.max_iterations},
      {"max_ee_error", s.max_ee_error},
      {"max_ee_error_task", s.max_ee_error_task},
      {"final_ee_error", s.final_ee_error},
      {"task_time", s.task_time},
      {"tick_us", pct(s.tick_us)},
      {"latency_us", pct(s.latency_us)},
      {"wake_late_us", pct(s.wake_late_us)},
      {"hops_us", lvi::transport::LoopTimingJson(s.hops)},
      {"fifo", s.fifo_active},
      {"mlockall", s.memory_locked},
      {"cpu_pinned", s.cpu_pinned},
      {"cpu_latency_request_us", s.cpu_latency_request_us},
      {"loop_cpu_s", s.loop_cpu_s},
      {"loop_wall_s", s.loop_wall_s},
      {"page_faults", {{"minor", s.page_faults.minor}, {"major", s.page_faults.major}}},
      {"states_woken", {{"before_window", s.woken_before_window}, {"after_window", s.woken_after_window}}},
      {"grid_reanchors", s.grid_reanchors},
      {"reanchor", s.reanchor},
      {"grid_phase_moves", s.grid_phase_moves},
      {"spacing", s.spacing},
      {"warm", s.warm},
      {"warm_ups", s.warm_ups},
      {"warm_wire", s.warm_wire},
      {"warm_wire_ups", s.warm_wire_ups},
  };
  if (s.targets) j["targets"] = TargetCountsJson(s.controller_counters, s.target_counters);
  return j.dump();
}

}  // namespace lvi::control
