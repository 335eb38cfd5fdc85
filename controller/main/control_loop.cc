#include "controller/main/control_loop.h"

#include "lvi/wire_auth.h"
#include "lvi/wire_check.h"
#include "lvi/wire_publish.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include "common/stats/histogram.h"
#include "controller/lcm/controller_lcm.h"

namespace lvi::control {
namespace {

std::atomic<bool> g_stop{false};

int64_t MonoNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

int64_t WallUs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000LL + ts.tv_nsec / 1000;
}

void SleepUntil(int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(ns % 1000000000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    if (g_stop.load()) return;
  }
}

// steady_clock is CLOCK_MONOTONIC on Linux (libstdc++); condition waits use it.
std::chrono::steady_clock::time_point ToSteady(int64_t mono_ns) {
  return std::chrono::steady_clock::time_point(std::chrono::nanoseconds(mono_ns));
}

}  // namespace

bool StateLayoutOk(const void* data, int len) { return lvi::JointStateLayoutOk(data, len); }

namespace {

// The newest accepted state, shared between the receive thread and the control thread.
class StateInbox {
 public:
  StateInbox(int n, const wire::Authenticator& auth, const std::string& channel)
      : decoder_(n), auth_(auth), channel_(channel) {
    scratch_.q.setZero(n);
    scratch_.qd.setZero(n);
    latest_.q.setZero(n);
    latest_.qd.setZero(n);
  }

  // Raw LCM callback (receive thread). Never throws. First the MAC over the raw bytes
  // (lvi/wire_auth.h): a message that fails is dropped before any field is read and counted by
  // reason (unauthenticated()). Then the layout: lcm-gen's decoder resizes the arrays to the
  // num_joints field before it checks the buffer (-1 throws std::length_error through LCM's C
  // callback, 2^31 - 1 allocates 3 x 16 GB), so lvi::JointStateLayoutOk runs before decode.
  // Failures: malformed().
  void HandleRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    try {
      const int len = static_cast<int>(rbuf->data_size);
      const wire::AuthCheck a = auth_.Verify(channel_, rbuf->data, len);
      if (a != wire::AuthCheck::kOk) {
        auth_dropped_[static_cast<size_t>(a)].fetch_add(1);
        return;
      }
      if (!StateLayoutOk(rbuf->data, len) || raw_msg_.decode(rbuf->data, 0, len) != len) {
        malformed_.fetch_add(1);
        return;
      }
      Handle(rbuf, channel, &raw_msg_);
    } catch (...) {
      exceptions_.fetch_add(1);
    }
  }

  // Checks a decoded state (receive thread). Never throws.
  void Handle(const lcm::ReceiveBuffer*, const std::string&, const lvi::joint_state_t* msg) {
    try {
      const StateCheck r = decoder_.Decode(*msg, scratch_, scratch_meta_);
      const int64_t now = MonoNs();
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (r == StateCheck::kAccepted) {
          latest_.t = scratch_.t;
          latest_.seq = scratch_.seq;
          latest_.q = scratch_.q;
          latest_.qd = scratch_.qd;
          latest_meta_ = scratch_meta_;
          arrival_ns_ = now;
          ++version_;
        } else if (r == StateCheck::kRepublished) {
          ++republish_version_;
        }
        counters_ = decoder_.counters();
      }
      cv_.notify_all();
    } catch (...) {
      exceptions_.fetch_add(1);
    }
  }

  struct Snapshot {
    int64_t version = 0;
    int64_t republish_version = 0;
    int64_t arrival_ns = 0;
  };

  // Waits until version > v or republish_version > rv, or until `until_ns`. Copies the state
  // into `out` (same size: no allocation). Returns the snapshot at return time.
  Snapshot WaitAndCopy(int64_t v, int64_t rv, int64_t until_ns, JointState& out, StateMeta& meta,
                       StateDecoderCounters& counters) {
    std::unique_lock<std::mutex> lock(mu_);
    while (version_ <= v && republish_version_ <= rv && !g_stop.load()) {
      const int64_t now = MonoNs();
      if (now >= until_ns) break;
      // Wake at least every 20 ms to notice a stop request.
      cv_.wait_until(lock, ToSteady(std::min<int64_t>(until_ns, now + 20000000LL)));
    }
    if (version_ > 0) {
      out.t = latest_.t;
      out.seq = latest_.seq;
      out.q = latest_.q;
      out.qd = latest_.qd;
      meta = latest_meta_;
    }
    counters = counters_;
    return Snapshot{version_, republish_version_, arrival_ns_};
  }

  void Wake() { cv_.notify_all(); }
  int64_t exceptions() const { return exceptions_.load(); }
  int64_t malformed() const { return malformed_.load(); }
  int64_t unauthenticated(wire::AuthCheck why) const {
    return auth_dropped_[static_cast<size_t>(why)].load();
  }
  int64_t unauthenticated() const {
    return unauthenticated(wire::AuthCheck::kTooShort) +
           unauthenticated(wire::AuthCheck::kUnsigned) + unauthenticated(wire::AuthCheck::kBadMac);
  }

 private:
  StateDecoder decoder_;   // receive thread only
  const wire::Authenticator& auth_;
  std::string channel_;
  std::array<std::atomic<int64_t>, static_cast<size_t>(wire::AuthCheck::kCount)> auth_dropped_{};
  JointState scratch_;     // receive thread only
  StateMeta scratch_meta_;
  std::mutex mu_;
  std::condition_variable cv_;
  JointState latest_;
  StateMeta latest_meta_;
  int64_t arrival_ns_ = 0;
  int64_t version_ = 0;
  int64_t republish_version_ = 0;
  StateDecoderCounters counters_;
  std::atomic<int64_t> exceptions_{0};
  std::atomic<int64_t> malformed_{0};  // failed layout check or decode (receive thread)
  lvi::joint_state_t raw_msg_{};       // receive thread only
};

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

void ApplyRealtimeOptions(const LoopOptions& o, LoopSummary& s) {
  if (o.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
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

LoopSummary RunControlLoop(Controller& controller, const LoopOptions& o) {
  if (!(o.rate_hz > 0.0 && o.rate_hz <= 10000.0)) {
    throw std::runtime_error("--rate: expected a rate in (0, 10000] Hz, got " + std::to_string(o.rate_hz));
  }
  if (o.session_id == 0) throw std::runtime_error("session id must be non-zero");
  if (!(o.state_timeout_s > 0.0)) throw std::runtime_error("--state-timeout: expected a value > 0 s");
  // g_stop is not cleared here: a stop requested before the loop starts must not be lost.

  LoopSummary s;
  s.authenticated = o.auth.secure();
  s.mode = o.mode == LoopMode::kRealtime ? "realtime" : "lockstep";
  s.scheme = controller.scheme();
  s.rate_hz = o.rate_hz;
  const int n = controller.num_joints();
  const double duration = controller.scenario().duration;

  lcm::LCM lcm_in(o.lcm_url);
  lcm::LCM lcm_out(o.lcm_url);
  if (!lcm_in.good() || !lcm_out.good()) {
    throw std::runtime_error("cannot open LCM with URL '" + o.lcm_url + "'");
  }
  StateInbox inbox(n, o.auth, o.state_channel);
  lcm_in.subscribe(o.state_channel, &StateInbox::HandleRaw, &inbox);
  std::atomic<bool> rx_done{false};
  std::thread rx([&lcm_in, &rx_done]() {
    while (!rx_done.load()) lcm_in.handleTimeout(20);
  });

  ApplyRealtimeOptions(o, s);

  const int64_t period_ns = static_cast<int64_t>(std::llround(1e9 / o.rate_hz));
  const double period_s = static_cast<double>(period_ns) * 1e-9;
  const int64_t timeout_ns = static_cast<int64_t>(o.state_timeout_s * 1e9);
  const int64_t grace_ns = static_cast<int64_t>(o.grace_s * 1e9);
  // Timing statistics: fixed-size histograms allocated here, once (no growth with the run; the
  // buckets are written at construction, so they are resident before mlockall matters).
  lvi::stats::Histogram tick_us, latency_us, wake_us;

  JointState state;
  state.q.setZero(n);
  state.qd.setZero(n);
  StateMeta meta;
  StateDecoderCounters dc;
  lvi::joint_command_t cmd_msg{};
  lvi::control_status_t status_msg{};
  cmd_msg.tau.resize(static_cast<size_t>(n));
  status_msg.x.resize(static_cast<size_t>(n));
  status_msg.qdd.resize(static_cast<size_t>(n));
  status_msg.scheme.reserve(64);
  status_msg.solver_status.reserve(64);
  // Encoded, signed messages are built here (sized once: joint count fixed, names <= 64 chars).
  std::vector<uint8_t> cmd_buf(static_cast<size_t>(cmd_msg.getEncodedSize()));
  std::vector<uint8_t> status_buf(static_cast<size_t>(status_msg.getEncodedSize()) + 2 * 64);
  auto send = [&](const std::string& channel, const auto& msg, std::vector<uint8_t>& buf) {
    if (wire::PublishSigned(lcm_out, o.auth, channel, msg, buf) != 0) ++s.publish_errors;
  };
  CommandEnvelope env;
  env.session_id = o.session_id;
  int64_t command_seq = 0;
  bool have_command = false;

  auto publish = [&](const Command& c, double t, int64_t t_in_ns, int64_t state_wall_us) {
    env.utime = static_cast<int64_t>(std::llround(t * 1e6));
    env.seq = command_seq++;
    env.deadline_misses = s.deadline_misses;
    env.rejected_states = dc.rejected;
    env.unauthenticated_states = inbox.unauthenticated();
    env.plant_session_id = meta.plant_session_id;
    env.publish_wall_utime = WallUs();
    ToLcm(c, env, cmd_msg);
    send(o.command_channel, cmd_msg, cmd_buf);
    const int64_t t_out = MonoNs();
    env.tick_us = static_cast<double>(t_out - t_in_ns) * 1e-3;
    ToLcm(c, env, status_msg);
    send(o.status_channel, status_msg, status_buf);
    ++s.commands;
    tick_us.Add(env.tick_us);
    if (state_wall_us > 0) latency_us.Add(static_cast<double>(env.publish_wall_utime - state_wall_us));
    have_command = true;
  };
  auto record = [&](const Command& c, double t) {
    ++s.ticks;
    if (meta.flags & lvi::joint_state_t::FLAG_AT_POSITION_LIMIT) ++s.plant_at_limit_states;
    if (meta.flags & lvi::joint_state_t::FLAG_TORQUE_SATURATED) ++s.plant_saturated_states;
    s.task_time = t;
    s.max_ee_error = std::max(s.max_ee_error, c.status.ee_error);
    if (t <= duration) s.max_ee_error_task = std::max(s.max_ee_error_task, c.status.ee_error);
    s.final_ee_error = c.status.ee_error;
  };
  int64_t next_progress = 0;
  auto progress = [&](const Command& c, double t) {
    if (o.quiet || s.ticks < next_progress) return;
    next_progress = s.ticks + static_cast<int64_t>(o.rate_hz);
    std::fprintf(stderr, "lvi_controller: t=%6.3f s  |e|=%.3e m  solver=%s iter=%d  fallback=%d  misses=%lld\n",
                 t, c.status.ee_error, c.status.solver_used ? c.status.solver_status_name : "none",
                 c.status.iterations, c.status.fallback ? 1 : 0, static_cast<long long>(s.deadline_misses));
  };

  // Wait for the first state.
  StateInbox::Snapshot snap =
      inbox.WaitAndCopy(0, 0, MonoNs() + static_cast<int64_t>(o.startup_timeout_s * 1e9), state, meta, dc);
  if (snap.version == 0) {
    s.exit = g_stop.load() ? LoopExit::kInterrupted : LoopExit::kNoFirstState;
  } else if (o.mode == LoopMode::kRealtime) {
    const int64_t phase_ns = static_cast<int64_t>(o.phase_us * 1e3);
    int64_t grid0 = snap.arrival_ns + phase_ns;
    const double t_plant0 = state.t;
    int64_t answered = 0;
    bool missing = false;
    int64_t k = 0;
    for (;;) {
      const int64_t deadline = grid0 + k * period_ns;
      SleepUntil(deadline);
      const int64_t wake = MonoNs();
      wake_us.Add(static_cast<double>(wake - deadline) * 1e-3);
      if (g_stop.load()) {
        s.exit = LoopExit::kInterrupted;
        break;
      }
      int64_t until = deadline + static_cast<int64_t>(o.fresh_wait_us * 1e3);
      snap = inbox.WaitAndCopy(answered, INT64_MAX, until, state, meta, dc);
      const int64_t t_in = MonoNs();
      if (snap.version == answered) {
        ++s.stale_ticks;
      } else {
        // Phase lock to the plant: move the grid (slowly, at most 20 us per tick) so that ticks
        // fall phase_us after state arrivals. The rate stays fixed; no tick is added or dropped.
        int64_t err = (t_in - snap.arrival_ns) - phase_ns;
        err = ((err + period_ns / 2) % period_ns + period_ns) % period_ns - period_ns / 2;
        grid0 -= std::clamp<int64_t>(err / 8, -20000, 20000);
      }
      if (t_in - snap.arrival_ns > timeout_ns) {
        if (!missing) {
          missing = true;
          ++s.plant_missing_events;
          std::fprintf(stderr, "lvi_controller: no state for %.0f ms: plant missing, commanding stopped\n",
                       o.state_timeout_s * 1e3);
        }
        if (t_in - snap.arrival_ns > timeout_ns + grace_ns) {
          std::fprintf(stderr, "lvi_controller: plant still missing after %.1f s grace, exiting\n", o.grace_s);
          s.exit = LoopExit::kPlantMissing;
          break;
        }
      } else {
        if (missing) {
          missing = false;
          controller.Reset();
          std::fprintf(stderr, "lvi_controller: states resumed; controller re-initialised from the measured state\n");
        }
        const double t = o.task_clock_plant ? state.t - t_plant0 : static_cast<double>(k) * period_s;
        const Command& c = controller.Step(state, t);
        publish(c, t, t_in, meta.publish_wall_utime);
        answered = snap.version;
        record(c, t);
        progress(c, t);
        if (controller.Finished(t)) {
          s.exit = LoopExit::kCompleted;
          break;
        }
      }
      // Overrun: the tick ended after the next deadline -> skip the missed cycles, no burst.
      const int64_t next = deadline + period_ns;
      const int64_t now = MonoNs();
      if (now > next) {
        const int64_t missed = (now - next) / period_ns + 1;
        s.deadline_misses += missed;
        ++s.overruns;
        k += missed + 1;
      } else {
        ++k;
      }
    }
  } else {
    // Lockstep: answer every new state at once; time is the plant's.
    const double t_plant0 = state.t;
    int64_t answered = 0;
    int64_t answered_rep = snap.republish_version;
    bool first = true;
    int64_t last_new_ns = MonoNs();
    bool missing = false;
    for (;;) {
      if (!first) {
        snap = inbox.WaitAndCopy(answered, answered_rep, MonoNs() + std::min<int64_t>(timeout_ns, 20000000LL),
                                 state, meta, dc);
      }
      if (g_stop.load()) {
        s.exit = LoopExit::kInterrupted;
        break;
      }
      const int64_t t_in = MonoNs();
      if (snap.version > answered) {
        if (missing) {
          missing = false;
          std::fprintf(stderr, "lvi_controller: states resumed\n");
        }
        first = false;
        last_new_ns = t_in;
        answered_rep = snap.republish_version;
        const double t = state.t - t_plant0;
        const Command& c = controller.Step(state, t);
        publish(c, t, t_in, meta.publish_wall_utime);
        answered = snap.version;
        record(c, t);
        progress(c, t);
        if (controller.Finished(t)) {
          s.exit = LoopExit::kCompleted;
          break;
        }
      } else if (snap.republish_version > answered_rep) {
        answered_rep = snap.republish_version;
        if (have_command) {
          // The plant did not get our answer: re-send it with a new seq.
          env.seq = command_seq++;
          cmd_msg.seq = env.seq;
          status_msg.command_seq = env.seq;
          cmd_msg.publish_wall_utime = WallUs();
          send(o.command_channel, cmd_msg, cmd_buf);
          send(o.status_channel, status_msg, status_buf);
          ++s.commands;
          ++s.resent;
        }
        last_new_ns = t_in;
      } else if (t_in - last_new_ns > timeout_ns) {
        if (!missing) {
          missing = true;
          ++s.plant_missing_events;
          std::fprintf(stderr, "lvi_controller: no state for %.0f ms: plant missing\n", o.state_timeout_s * 1e3);
        }
        if (t_in - last_new_ns > timeout_ns + grace_ns) {
          std::fprintf(stderr, "lvi_controller: plant still missing after %.1f s grace, exiting\n", o.grace_s);
          s.exit = LoopExit::kPlantMissing;
          break;
        }
      }
    }
  }

  rx_done.store(true);
  inbox.Wake();
  rx.join();

  const ControllerCounters& cc = controller.counters();
  s.states_accepted = dc.accepted;
  s.states_rejected = dc.rejected;
  s.states_malformed = inbox.malformed();
  s.rejected_size = dc.size;
  s.rejected_non_finite = dc.non_finite;
  s.rejected_duplicate = dc.duplicate;
  s.rejected_out_of_order = dc.out_of_order;
  s.rejected_wrong_plant = dc.wrong_plant;
  s.states_unauthenticated = inbox.unauthenticated();
  s.unauthenticated_too_short = inbox.unauthenticated(wire::AuthCheck::kTooShort);
  s.unauthenticated_unsigned = inbox.unauthenticated(wire::AuthCheck::kUnsigned);
  s.unauthenticated_bad_mac = inbox.unauthenticated(wire::AuthCheck::kBadMac);
  s.states_republished = dc.republished;
  s.fallbacks = cc.fallbacks;
  s.clamped_ticks = cc.clamped_ticks;
  s.solver_not_solved = cc.solver_not_solved;
  s.max_iterations = cc.max_iterations;
  s.tick_us = Summarize(tick_us);
  s.latency_us = Summarize(latency_us);
  s.wake_late_us = Summarize(wake_us);
  return s;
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
      {"stale_ticks", s.stale_ticks},
      {"states_accepted", s.states_accepted},
      {"states_rejected", s.states_rejected},
      {"states_malformed", s.states_malformed},
      {"rejected", {{"size", s.rejected_size}, {"non_finite", s.rejected_non_finite},
                    {"duplicate", s.rejected_duplicate}, {"out_of_order", s.rejected_out_of_order},
                    {"wrong_plant", s.rejected_wrong_plant}}},
      {"states_unauthenticated", s.states_unauthenticated},
      {"unauthenticated", {{"too_short", s.unauthenticated_too_short},
                           {"unsigned", s.unauthenticated_unsigned},
                           {"bad_mac", s.unauthenticated_bad_mac}}},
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
      {"fifo", s.fifo_active},
      {"mlockall", s.memory_locked},
      {"cpu_pinned", s.cpu_pinned},
  };
  return j.dump();
}

}  // namespace lvi::control
