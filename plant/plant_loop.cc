#include "plant/plant_loop.h"

#include <algorithm>
#include <cerrno>
#include <cmath>

#include <nlohmann/json.hpp>

#include "common/clock/clock.h"
#include "lvi/joint_state_t.hpp"
#include "common/transport/counters_json.h"
#include "plant/plant_lcm.h"

namespace lvi::plant {
namespace {

double MonoNow() { return clock::MonotonicS(); }

}  // namespace

void WaitForStep(int64_t due_ns, int64_t spin_ns, int64_t period_ns, const std::atomic<bool>& stop) {
  auto stopped = [&stop] { return stop.load(std::memory_order_relaxed); };
  if (!clock::SleepUntilNs(PlantWakeNs(due_ns, spin_ns, period_ns), stopped)) return;
  while (clock::MonotonicNs() < due_ns && !stopped()) {
  }
}

RobotState StateOf(const BulletPlant& plant) {
  const int64_t utime =
      plant.step_count() * static_cast<int64_t>(plant.settings().dt * 1e6 + 0.5);
  return RobotState{utime, plant.q(), plant.qd(), plant.applied_tau()};
}

int32_t StepFlags(const StepInfo& info) {
  int32_t f = 0;
  if (info.torque_saturated) f |= lvi::joint_state_t::FLAG_TORQUE_SATURATED;
  if (info.at_position_limit) f |= lvi::joint_state_t::FLAG_AT_POSITION_LIMIT;
  return f;
}

namespace {

bool Done(const LoopSettings& s, const BulletPlant& plant, const std::atomic<bool>& stop) {
  if (stop.load(std::memory_order_relaxed)) return true;
  if (s.max_steps > 0 && plant.step_count() >= s.max_steps) return true;
  if (s.duration > 0.0 && plant.time() >= s.duration - 1e-12) return true;
  return false;
}

void Account(const StepInfo& info, LoopCounters& c) {
  ++c.steps;
  if (info.torque_saturated) ++c.saturated_steps;
  if (info.at_position_limit) ++c.limit_steps;
}

// step_done_ns: when the step that produced the state returned (0: the start state, no step).
void Publish(PlantLcmAdapter& adapter, const BulletPlant& plant, int64_t seq, int32_t flags,
             int64_t step_done_ns, LoopCounters& c) {
  ++c.published;
  RobotState robot = StateOf(plant);
  robot.late_cycles = c.late_cycles;
  robot.step_done_mono_ns = step_done_ns;
  if (adapter.PublishState(robot, seq, flags, clock::WallUs()) != 0) ++c.publish_errors;
}

}  // namespace

namespace {

// The loop on any transport: pump(until_ns) handles at most one message (waiting until the
// absolute CLOCK_MONOTONIC time until_ns) and returns how it ended (transport::RxResult).
template <class Pump>
LoopCounters RunLoop(PlantLcmAdapter& adapter, Pump&& pump, BulletPlant& plant,
                     const model::Model& model, CommandFilter& filter,
                     const LoopSettings& settings, const std::atomic<bool>& stop) {
  LoopCounters c;
  SafeStop safe_stop(model, plant.settings().dt, settings.safe_stop);
  const double wall0 = MonoNow();
  const int64_t cpu0 = clock::ThreadCpuNs();
  const loop::PageFaults faults0 = loop::ThreadFaults();
  int64_t seq = 0;
  int32_t flags = StepFlags(plant.last_step());

  if (settings.mode == LoopMode::kLockstep) {
    adapter.set_current_state_seq(seq);
    adapter.set_now(MonoNow());
    int64_t step_done_ns = 0;
    Publish(adapter, plant, seq, flags, step_done_ns, c);
    double t_pub = MonoNow();
    while (!Done(settings, plant, stop)) {
      const double now = MonoNow();
      adapter.set_now(now);
      if (!adapter.answered()) {
        const double remaining = settings.republish_timeout - (now - t_pub);
        if (remaining <= 0.0 || adapter.TakeChallengeChanged()) {
          Publish(adapter, plant, seq, flags | lvi::joint_state_t::FLAG_REPUBLISHED, step_done_ns, c);
          ++c.republished;
          t_pub = MonoNow();
          continue;
        }
        const int ms = std::max(1, static_cast<int>(std::ceil(remaining * 1e3)));
        pump(clock::MonotonicNs() + int64_t{1000000} * std::min(ms, 100));  // `stop` seen promptly
        continue;
      }
      adapter.MarkApplied(clock::MonotonicNs());
      const StepInfo& info = plant.Step(filter.tau());
      step_done_ns = clock::MonotonicNs();
      Account(info, c);
      flags = StepFlags(info);
      ++seq;
      adapter.set_current_state_seq(seq);
      Publish(adapter, plant, seq, flags, step_done_ns, c);
      t_pub = MonoNow();
    }
  } else {
    const double period = plant.settings().dt;
    const int64_t period_ns = static_cast<int64_t>(std::llround(period * 1e9));
    const int64_t spin_ns = static_cast<int64_t>(std::llround(settings.spin_s * 1e9));
    adapter.set_now(MonoNow());
    Publish(adapter, plant, seq, flags, 0, c);
    // Allocated here, before the first step: Add never allocates.
    stats::Histogram wake_late_us, step_us, state_late_us;
    double next = MonoNow() + period;
    while (!Done(settings, plant, stop)) {
      WaitForStep(static_cast<int64_t>(next * 1e9), spin_ns, period_ns, stop);
      const double now = MonoNow();
      wake_late_us.Add(std::max(0.0, 1e6 * (now - next)));
      adapter.set_now(now);
      // Drain what is queued: every command, whatever else the socket holds ahead of it (pump
      // returns 2 after a run of other traffic), for at most half a period, then step on time.
      const double drain_until = now + 0.5 * period;
      for (int k = 0; k < settings.max_messages_per_step; ++k) {
        const transport::RxResult r = pump(0);
        if (r != transport::RxResult::kMessage &&
            (r != transport::RxResult::kBudgetSpent || MonoNow() > drain_until)) {
          break;
        }
      }
      const Mode mode = filter.Update(now);
      const Eigen::VectorXd* tau = &filter.tau();
      bool standstill = false;
      if (safe_stop.Step(mode, plant.q(), plant.qd())) {
        tau = &safe_stop.tau();
        ++c.hold_steps;
        standstill = safe_stop.standstill();
        if (standstill) ++c.standstill_steps;
      }
      if (filter.active_session() != 0 && !adapter.fresh()) ++c.missing_commands;
      adapter.ClearFresh();
      const int64_t step_start_ns = clock::MonotonicNs();
      if (tau == &filter.tau()) adapter.MarkApplied(step_start_ns);
      const StepInfo& info = plant.Step(*tau);
      const int64_t step_done_ns = clock::MonotonicNs();
      step_us.Add(1e-3 * static_cast<double>(step_done_ns - step_start_ns));
      Account(info, c);
      flags = StepFlags(info);
      if (standstill) flags |= lvi::joint_state_t::FLAG_STANDSTILL;
      ++seq;
      const double publish_s = MonoNow();
      Publish(adapter, plant, seq, flags, step_done_ns, c);  // first, before any bookkeeping
      state_late_us.Add(std::max(0.0, 1e6 * (publish_s - next)));
      next += period;
      // Overrun by a whole period or more: skip the periods lost, never burst to catch up (late by
      // less: the next step starts at once).
      const int64_t missed = PeriodsLost(MonoNow(), next, period);
      c.late_cycles += missed;
      next += static_cast<double>(missed) * period;
    }
    c.wake_late_us = wake_late_us.Summarize();
    c.step_us = step_us.Summarize();
    c.state_late_us = state_late_us.Summarize();
  }
  c.wall_seconds = MonoNow() - wall0;
  c.cpu_seconds = 1e-9 * static_cast<double>(clock::ThreadCpuNs() - cpu0);
  c.faults = loop::ThreadFaults() - faults0;
  c.sim_seconds = plant.time();
  c.received = adapter.counters().received;
  c.malformed = adapter.counters().malformed;
  c.handler_errors = adapter.counters().handler_errors;
  c.auth = adapter.counters().auth;
  c.filter = filter.counters();
  return c;
}

}  // namespace

LoopCounters RunPlantLoop(lcm::LCM& lcm, BulletPlant& plant, const model::Model& model,
                          CommandFilter& filter, const LoopSettings& settings,
                          const std::atomic<bool>& stop) {
  PlantLcmAdapter adapter(lcm, plant.nq(), filter, settings.auth, settings.state_channel,
                          settings.command_channel, settings.log_interval);
  auto pump = [&lcm](int64_t until_ns) {
    const int64_t left = until_ns - clock::MonotonicNs();
    const int h = lcm.handleTimeout(left > 0 ? static_cast<int>((left + 999999) / 1000000) : 0);
    return h > 0 ? transport::RxResult::kMessage : h == 0 ? transport::RxResult::kNothing : transport::RxResult::kError;
  };
  return RunLoop(adapter, pump, plant, model, filter, settings, stop);
}

LoopCounters RunPlantLoop(transport::UdpmBus& bus, BulletPlant& plant, const model::Model& model,
                          CommandFilter& filter, const LoopSettings& settings,
                          const std::atomic<bool>& stop) {
  PlantLcmAdapter adapter(bus, plant.nq(), filter, settings.auth, settings.state_channel,
                          settings.command_channel, settings.log_interval);
  auto pump = [&](int64_t until_ns) {
    transport::Message m;
    const transport::RxResult r = bus.Receive(until_ns, &stop, m);
    // The command's receive stamp: when the kernel queued it for the plant (the plant reads its
    // socket at its steps, so the read time would be the plant's period, not the network's).
    if (r == transport::RxResult::kMessage) {
      adapter.OnCommandBytes(m.data, m.len, m.kernel_arrival_ns != 0 ? m.kernel_arrival_ns : m.arrival_ns);
    }
    return r;
  };
  LoopCounters c = RunLoop(adapter, pump, plant, model, filter, settings, stop);
  c.transport = bus.counters();
  c.has_transport = true;
  return c;
}

int64_t PlantWakeNs(int64_t due_ns, int64_t spin_ns, int64_t period_ns) {
  return due_ns - std::clamp<int64_t>(spin_ns, 0, std::max<int64_t>(period_ns, 0) / 2);
}

int64_t PeriodsLost(double after, double next, double period) {
  if (!(after > next) || !(period > 0.0)) return 0;
  return static_cast<int64_t>(std::floor((after - next) / period));
}

std::string CountersJson(const LoopCounters& c, LoopMode mode) {
  nlohmann::json j;
  j["mode"] = ToString(mode);
  j["steps"] = c.steps;
  j["published"] = c.published;
  j["republished"] = c.republished;
  j["late_cycles"] = c.late_cycles;
  j["missing_commands"] = c.missing_commands;
  j["hold_steps"] = c.hold_steps;
  j["standstill_steps"] = c.standstill_steps;
  j["saturated_steps"] = c.saturated_steps;
  j["limit_steps"] = c.limit_steps;
  j["publish_errors"] = c.publish_errors;
  j["received"] = c.received;
  j["malformed"] = c.malformed;
  j["handler_errors"] = c.handler_errors;
  j["authenticated"] = c.auth.ok;
  j["unauthenticated"] = c.auth.dropped();
  j["unauthenticated_by_reason"] = {{"too_short", c.auth.too_short},
                                    {"unsigned", c.auth.unsigned_mac},
                                    {"bad_mac", c.auth.bad_mac},
                                    {"too_long", c.auth.too_long}};
  j["accepted"] = c.filter.accepted;
  j["rejected"] = c.filter.rejected;
  nlohmann::json by;
  for (int r = 1; r < static_cast<int>(RejectReason::kCount); ++r) {
    by[ToString(static_cast<RejectReason>(r))] = c.filter.by_reason[static_cast<size_t>(r)];
  }
  j["rejected_by_reason"] = by;
  j["watchdog_trips"] = c.filter.watchdog_trips;
  if (c.has_transport) j["transport"] = transport::CountersJson(c.transport);
  j["sessions"] = c.filter.sessions;
  j["hellos"] = c.filter.hellos;
  j["wall_seconds"] = c.wall_seconds;
  j["cpu_seconds"] = c.cpu_seconds;
  j["sim_seconds"] = c.sim_seconds;
  j["page_faults"] = {{"minor", c.faults.minor}, {"major", c.faults.major}};
  j["mlockall"] = c.memory_locked;
  j["cpu_latency_request_us"] = c.cpu_latency_request_us;
  j["realtime_factor"] = c.wall_seconds > 0.0 ? c.sim_seconds / c.wall_seconds : 0.0;
  auto us = [](const stats::HistogramSummary& h) {
    const bool any = h.count > 0;  // NaN is no JSON number: 0 when empty (lockstep)
    return nlohmann::json{{"count", h.count}, {"p50", any ? h.p50 : 0.0}, {"p99", any ? h.p99 : 0.0},
                          {"max", any ? h.max : 0.0}};
  };
  j["wake_late_us"] = us(c.wake_late_us);
  j["step_us"] = us(c.step_us);
  j["state_late_us"] = us(c.state_late_us);
  return j.dump();
}

}  // namespace lvi::plant
