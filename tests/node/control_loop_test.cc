// The real controller loop (RunControlLoop: ControllerNode, the shared tick, both modes) against
// the real plant loop (plant::RunPlantLoop with its adapter, filter and Bullet plant) in one
// process over memq://, without root. See loop_fixture.h for the wiring.
#include <signal.h>
#include <sys/wait.h>

#include <array>
#include <atomic>
#include <cstdlib>
#include <map>
#include <mutex>
#include <vector>
#include <thread>
#include <utility>

#include <gtest/gtest.h>

#include "metrics/logger.h"
#include "metrics/run_metrics.h"
#include "sim/sim_runner.h"
#include "tests/node/loop_fixture.h"

namespace lvi::test {
namespace {

using control::LoopExit;
using control::LoopMode;
using control::LoopSummary;

constexpr double kRate = 1000.0;

struct Bed {
  explicit Bed(double duration, LoopMode mode) : sc(ShortScenario(duration, kRate)), plant(lcm, sc, mode), tr(lcm) {}
  lcm::LCM lcm{"memq://"};
  control::Scenario sc;
  PlantThread plant;
  TestTransport tr;
  std::atomic<bool> stop{false};
};

TEST(NodeLoop, LockstepAnswersEveryStateOfThePlantLoop) {
  Bed b(0.3, LoopMode::kLockstep);
  ASSERT_TRUE(b.lcm.good());
  control::Controller ctl(b.sc);
  b.plant.Start();
  const LoopSummary s = control::RunControlLoop(ctl, b.tr, Options(LoopMode::kLockstep, kRate, &b.stop));
  b.plant.StopAfterLastCommand();
  EXPECT_EQ(s.exit, LoopExit::kCompleted);
  // Task time 0, 1 ms, ..., 300 ms: one tick per plant state, each accepted by the plant.
  EXPECT_EQ(s.ticks, ExpectedTicks(0.3, kRate));
  EXPECT_EQ(s.commands, s.ticks);
  // The only rejections: states the plant published before it heard the loop's hello (they
  // answer no challenge; docs/SECURITY.md), a few at most.
  EXPECT_EQ(s.states_rejected, s.rejected_wrong_challenge);
  EXPECT_LE(s.rejected_wrong_challenge, 10);
  EXPECT_EQ(b.plant.counters().filter.accepted, s.ticks);
  EXPECT_EQ(b.plant.counters().filter.rejected, 0);
  EXPECT_EQ(s.deadline_misses, 0);
  // The closed loop works through the node: the paper's accuracy bound, every QP solved.
  EXPECT_LE(s.max_ee_error_task, 1e-4);
  EXPECT_EQ(s.solver_not_solved, 0);
}

TEST(NodeLoop, RealtimeCompletesAgainstTheRealtimePlant) {
  Bed b(0.5, LoopMode::kRealtime);
  control::Controller ctl(b.sc);
  b.plant.Start();
  const LoopSummary s = control::RunControlLoop(ctl, b.tr, Options(LoopMode::kRealtime, kRate, &b.stop));
  b.plant.Stop();
  EXPECT_EQ(s.exit, LoopExit::kCompleted);
  // 0.5 s of plant time at 1 kHz: at most one tick per release; every cycle is a tick or a miss.
  EXPECT_LE(s.ticks, 501 + s.stale_ticks);
  EXPECT_GE(s.ticks + s.deadline_misses + s.stale_ticks, 450);
  EXPECT_LE(s.overruns, s.deadline_misses);
  // The only rejections: states the plant published before it heard the loop's hello (they
  // answer no challenge; docs/SECURITY.md), a few at most.
  EXPECT_EQ(s.states_rejected, s.rejected_wrong_challenge);
  EXPECT_LE(s.rejected_wrong_challenge, 10);
  EXPECT_EQ(b.plant.counters().filter.rejected, 0);
}

// A tick that stalls 5.5 ms inside its publish misses at least 5 releases of 1 ms; they are
// counted and skipped: in the 10 ms after the stall no more commands go out than states came in
// (+ 2 for a stale tick either side); a catch-up burst of the missed ticks would send ~5 more.
TEST(NodeLoop, RealtimeCountsAStallAsMissedDeadlinesWithoutCatchUp) {
  Bed b(0.4, LoopMode::kRealtime);
  b.tr.stall_publish_at = 100;
  b.tr.stall_ns = 5500000;
  control::Controller ctl(b.sc);
  b.plant.Start();
  const LoopSummary s = control::RunControlLoop(ctl, b.tr, Options(LoopMode::kRealtime, kRate, &b.stop));
  b.plant.Stop();
  EXPECT_EQ(s.exit, LoopExit::kCompleted);
  EXPECT_GE(s.deadline_misses, 5);
  EXPECT_GE(s.overruns, 1);
  ASSERT_GT(b.tr.command_ns.size(), 120u);
  const int64_t after = b.tr.command_ns[99];  // the stalled command, published after the stall
  int64_t sent = 0, came = 0;
  for (int64_t t : b.tr.command_ns) sent += (t > after && t <= after + 10000000) ? 1 : 0;
  for (int64_t t : b.tr.state_ns) came += (t > after && t <= after + 10000000) ? 1 : 0;
  EXPECT_LE(sent, came + 2);
}

// The plant stops after 50 steps: the loop reports it missing after state_timeout and exits
// (lvi_controller's exit status 3) after the grace, not before.
TEST(NodeLoop, PlantMissingExitsAfterTheGrace) {
  for (LoopMode mode : {LoopMode::kLockstep, LoopMode::kRealtime}) {
    Bed b(5.0, mode);
    b.plant.loop().max_steps = 50;
    control::Controller ctl(b.sc);
    control::LoopOptions o = Options(mode, kRate, &b.stop);
    o.state_timeout_s = 0.05;
    o.grace_s = 0.1;
    b.plant.Start();
    const LoopSummary s = control::RunControlLoop(ctl, b.tr, o);
    const int64_t end = lvi::clock::MonotonicNs();
    b.plant.Join();
    EXPECT_EQ(s.exit, LoopExit::kPlantMissing);
    EXPECT_EQ(s.plant_missing_events, 1);
    ASSERT_GT(b.tr.last_state_ns, 0);
    const double silent_s = 1e-9 * static_cast<double>(end - b.tr.last_state_ns);
    // timeout + grace after the last state's arrival (stamped by the plant thread, handed to the
    // loop up to a few ms later on a loaded machine: hence 10 ms)
    EXPECT_GE(silent_s, 0.15 - 0.01);
    EXPECT_LE(silent_s, 0.15 + 0.1);    // ... checked at least every 20 ms, plus a loaded machine
  }
}

// States stop reaching the controller for 80 ms (> the 30 ms timeout, < the 1 s grace): the loop
// reports the plant missing once, stops commanding, and completes the task when states resume.
TEST(NodeLoop, StatesResumingWithinTheGraceResumeTheTask) {
  for (LoopMode mode : {LoopMode::kLockstep, LoopMode::kRealtime}) {
    Bed b(0.3, mode);
    b.tr.gate_after = 50;
    b.tr.gate_ns = 80000000;
    b.plant.loop().republish_timeout = 0.01;  // lockstep: the plant re-publishes into the gap
    control::Controller ctl(b.sc);
    control::LoopOptions o = Options(mode, kRate, &b.stop);
    o.state_timeout_s = 0.03;
    o.grace_s = 1.0;
    // The logger on the same bus: its summary must report what the plant and the controller
    // counted themselves (their own counters are the oracle).
    tools::MetricsSettings ms;
    ms.rate_hz = kRate;
    tools::RunMetrics metrics(tools::LimitsOf(model::LoadUrdfFile(b.sc.urdf)), ms);
    tools::Logger logger(b.lcm, metrics, tools::LoggerSettings{});
    b.plant.Start();
    const LoopSummary s = control::RunControlLoop(ctl, b.tr, o);
    b.plant.Stop();
    for (int i = 0; i < 1000 && b.lcm.handleTimeout(0) > 0; ++i) {
    }
    EXPECT_EQ(s.exit, LoopExit::kCompleted) << static_cast<int>(mode);
    EXPECT_EQ(s.plant_missing_events, 1) << static_cast<int>(mode);
    EXPECT_EQ(metrics.plant_missing_events(), 1) << static_cast<int>(mode);
    const int64_t trips = b.plant.counters().filter.watchdog_trips;
    if (mode == LoopMode::kRealtime) {
      // 80 ms without commands: the plant's watchdog (20 ms) tripped, and its states said so.
      EXPECT_GE(trips, 1);
      EXPECT_GE(metrics.plant_watchdog_trips(), 1);
    }
    // The logger saw states up to the last one published: never more than the plant counted.
    EXPECT_LE(metrics.plant_watchdog_trips(), trips) << static_cast<int>(mode);
    EXPECT_LE(metrics.plant_late_cycles(), b.plant.counters().late_cycles) << static_cast<int>(mode);
  }
}

// One lost command: the lockstep plant re-publishes the state, the loop re-sends the same command
// (same seq), the plant accepts it as new (it never saw it) and the run completes.
TEST(NodeLoop, LockstepResendsOnARepublishedState) {
  Bed b(0.2, LoopMode::kLockstep);
  b.tr.drop_publish_at = 40;
  b.plant.loop().republish_timeout = 0.01;
  control::Controller ctl(b.sc);
  b.plant.Start();
  const LoopSummary s = control::RunControlLoop(ctl, b.tr, Options(LoopMode::kLockstep, kRate, &b.stop));
  b.plant.StopAfterLastCommand();
  EXPECT_EQ(s.exit, LoopExit::kCompleted);
  EXPECT_GE(s.resent, 1);
  EXPECT_GE(b.plant.counters().republished, 1);
  // The plant accepted the re-send (it never saw the first copy); a later one on a loaded machine
  // is a duplicate of it, nothing else.
  EXPECT_EQ(b.plant.counters().filter.accepted, s.ticks);
  EXPECT_EQ(b.plant.counters().filter.rejected,
            b.plant.counters().filter.by_reason[static_cast<size_t>(plant::RejectReason::kDuplicateSeq)]);
}

// The fault_twohost_same flake: the controller stalls 100 ms before reading state N; the plant
// re-publishes N meanwhile (about nine times); the loop answers N, then finds the
// re-publications queued. They arrived before its answer went out, so none is answered again;
// and a re-send, when one happens, keeps its seq (ControllerNode test). The logger (RunMetrics)
// counts exactly the controller's ticks, the plant accepts each answer once and rejects nothing.
// Before (a re-send with a new seq for every re-publication found) the logger counted one tick
// more than the controller ran.
TEST(NodeLoop, RepublicationsQueuedDuringAStallAreNotCountedAsTicks) {
  Bed b(0.2, LoopMode::kLockstep);
  b.tr.stall_receive_after = 60;
  b.tr.stall_ns = 100000000;  // 100 ms
  b.plant.loop().republish_timeout = 0.01;
  tools::MetricsSettings ms;
  ms.rate_hz = kRate;
  tools::RunMetrics metrics(tools::LimitsOf(model::LoadUrdfFile(b.sc.urdf)), ms);
  tools::Logger logger(b.lcm, metrics, tools::LoggerSettings{});
  control::Controller ctl(b.sc);
  b.plant.Start();
  const LoopSummary s = control::RunControlLoop(ctl, b.tr, Options(LoopMode::kLockstep, kRate, &b.stop));
  b.plant.StopAfterLastCommand();
  for (int i = 0; i < 1000 && b.lcm.handleTimeout(0) > 0; ++i) {
  }
  EXPECT_EQ(s.exit, LoopExit::kCompleted);
  ASSERT_GE(b.plant.counters().republished, 2);  // the stall did make the plant re-publish
  EXPECT_EQ(s.ticks, ExpectedTicks(0.2, kRate));
  EXPECT_EQ(metrics.ticks(), s.ticks);
  EXPECT_EQ(b.plant.counters().filter.accepted, s.ticks);
  EXPECT_EQ(b.plant.counters().filter.rejected, 0)
      << "duplicate_seq " << b.plant.counters().filter.by_reason[static_cast<size_t>(plant::RejectReason::kDuplicateSeq)]
      << " wrong_session " << b.plant.counters().filter.by_reason[static_cast<size_t>(plant::RejectReason::kWrongSession)]
      << " wrong_plant " << b.plant.counters().filter.by_reason[static_cast<size_t>(plant::RejectReason::kWrongPlant)];
}

// Every loop timing stamp is taken where its field says (lcmtypes, "Loop timing stamps"), in
// the real loop against the real plant loop: each status's eight stamps are in order and its two
// state stamps are the answered state's own; the test transport's own clock readings fall between
// the stamps that bracket them (a state handed to the loop after its decode, before its tick; a
// command's publish call between signed and sent); the plant's receive stamp of each command
// comes after that publish call began, its apply stamp is in the next step of the plant, before
// that step's done stamp; and the controller's and the logger's (RunMetrics) breakdowns pair
// every command the plant applied, the same number each, none out of order.
TEST(NodeLoop, EveryTimingStampIsTakenWhereItSays) {
  Bed b(0.2, LoopMode::kLockstep);
  struct Recorder {
    void OnState(const lcm::ReceiveBuffer*, const std::string&, const lvi::joint_state_t* m) {
      std::lock_guard<std::mutex> lock(mu);
      states.push_back(*m);
    }
    void OnStatus(const lcm::ReceiveBuffer*, const std::string&, const lvi::control_status_t* m) {
      std::lock_guard<std::mutex> lock(mu);
      statuses.push_back(*m);
    }
    std::mutex mu;
    std::vector<lvi::joint_state_t> states;
    std::vector<lvi::control_status_t> statuses;
  } rec;
  lcm::Subscription* s1 = b.lcm.subscribe(lvi::kStateChannel, &Recorder::OnState, &rec);
  lcm::Subscription* s2 = b.lcm.subscribe(lvi::kStatusChannel, &Recorder::OnStatus, &rec);
  tools::MetricsSettings ms;
  ms.rate_hz = kRate;
  tools::RunMetrics metrics(tools::LimitsOf(model::LoadUrdfFile(b.sc.urdf)), ms);
  tools::Logger logger(b.lcm, metrics, tools::LoggerSettings{});
  control::Controller ctl(b.sc);
  b.plant.Start();
  const LoopSummary s = control::RunControlLoop(ctl, b.tr, Options(LoopMode::kLockstep, kRate, &b.stop));
  b.plant.StopAfterLastCommand();
  for (int i = 0; i < 1000 && b.lcm.handleTimeout(0) > 0; ++i) {
  }
  b.lcm.unsubscribe(s1);
  b.lcm.unsubscribe(s2);
  ASSERT_EQ(s.exit, LoopExit::kCompleted);
  // The plant thread has stopped: rec is ours. States by seq (the first publication of each;
  // state 0 is published again when the loop's hello arrives, with a publish stamp of its own).
  std::map<int64_t, lvi::joint_state_t> state_of;
  std::multimap<int64_t, int64_t> publishes_of;  // seq -> every publish stamp
  for (const auto& m : rec.states) {
    state_of.emplace(m.seq, m);
    publishes_of.emplace(m.seq, m.publish_mono_ns);
  }
  ASSERT_EQ(static_cast<int64_t>(rec.statuses.size()), s.ticks);
  ASSERT_EQ(static_cast<int64_t>(b.tr.command_ns.size()), s.commands + s.hellos);  // both on LVI_COMMAND
  for (const auto& st : rec.statuses) {
    SCOPED_TRACE("command " + std::to_string(st.command_seq));
    const std::array<int64_t, 8> t = {st.state_step_done_mono_ns, st.state_publish_mono_ns,
                                      st.state_arrival_mono_ns,   st.state_decoded_mono_ns,
                                      st.tick_start_mono_ns,      st.step_done_mono_ns,
                                      st.command_signed_mono_ns,  st.command_sent_mono_ns};
    for (size_t i = 1; i < t.size(); ++i) EXPECT_LE(t[i - 1], t[i]) << "stamp " << i;
    EXPECT_GT(t[1], 0);
    ASSERT_TRUE(state_of.count(st.state_seq));
    const lvi::joint_state_t& answered = state_of.at(st.state_seq);
    bool published = false;
    for (auto [it, end] = publishes_of.equal_range(st.state_seq); it != end; ++it) {
      published = published || it->second == st.state_publish_mono_ns;
    }
    EXPECT_TRUE(published) << "the status's state_publish_mono_ns is no publication of its state";
    EXPECT_EQ(st.state_step_done_mono_ns, answered.step_done_mono_ns);
    if (st.state_seq > 0) {
      EXPECT_GT(st.state_step_done_mono_ns, 0);  // state 0: no step made it
    }
    // The transport handed the state over after its decode and before the tick began.
    bool handed = false;
    for (const int64_t h : b.tr.state_ns) handed = handed || (h >= st.state_decoded_mono_ns && h <= st.tick_start_mono_ns);
    EXPECT_TRUE(handed);
    // The publish call of this command between signed and sent.
    int64_t call = 0;
    for (const int64_t c : b.tr.command_ns) {
      if (c >= st.command_signed_mono_ns && c <= st.command_sent_mono_ns) call = c;
    }
    EXPECT_GT(call, 0) << "no publish call between the signed and sent stamps";
    // The plant's stamps of this command, in the next state (lockstep: the step it answers).
    auto next = state_of.find(st.state_seq + 1);
    if (next == state_of.end()) continue;  // the last command: the plant stopped after it
    const lvi::joint_state_t& echo = next->second;
    EXPECT_EQ(echo.timed_command_seq, st.command_seq);
    EXPECT_GE(echo.command_receive_mono_ns, call);
    EXPECT_GE(echo.command_apply_mono_ns, echo.command_receive_mono_ns);
    EXPECT_LE(echo.command_apply_mono_ns, echo.step_done_mono_ns);
    EXPECT_GE(echo.prev_sent_mono_ns, st.state_publish_mono_ns);  // the answered state's send
    EXPECT_LE(echo.prev_sent_mono_ns, echo.command_receive_mono_ns);
  }
  // Both breakdowns: a chain for every command but the first (state 0 came from no step: no
  // step_done stamp) and, in the controller's, the last (the state echoing it came after the
  // loop ended; the logger still sees it), none disordered.
  EXPECT_EQ(s.hops.chains, s.ticks - 2);
  EXPECT_EQ(s.hops.out_of_order, 0);
  const nlohmann::json j = metrics.Summary(tools::RunInfo{})["hops_us"];
  EXPECT_GE(j["chains"].get<int64_t>(), s.hops.chains);
  EXPECT_LE(j["chains"].get<int64_t>(), s.hops.chains + 1);
  EXPECT_EQ(j["out_of_order"].get<int64_t>(), 0);
}

std::atomic<bool>* g_test_stop = nullptr;
void OnTerm(int) { g_test_stop->store(true); }

// SIGTERM (a handler that raises the loop's stop flag, as lvi_controller's does) ends a running
// loop with kInterrupted within a poll slice (20 ms) plus scheduling.
TEST(NodeLoop, SigtermStopsTheLoop) {
  for (LoopMode mode : {LoopMode::kLockstep, LoopMode::kRealtime}) {
    Bed b(30.0, mode);
    g_test_stop = &b.stop;
    struct sigaction sa {};
    sa.sa_handler = OnTerm;
    struct sigaction old {};
    ASSERT_EQ(sigaction(SIGTERM, &sa, &old), 0);
    control::Controller ctl(b.sc);
    b.plant.Start();
    int64_t sent = 0;
    std::thread killer([&sent] {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      sent = lvi::clock::MonotonicNs();
      kill(getpid(), SIGTERM);
    });
    const LoopSummary s = control::RunControlLoop(ctl, b.tr, Options(mode, kRate, &b.stop));
    const int64_t end = lvi::clock::MonotonicNs();
    killer.join();
    b.plant.Stop();
    sigaction(SIGTERM, &old, nullptr);
    EXPECT_EQ(s.exit, LoopExit::kInterrupted);
    EXPECT_GT(s.ticks, 10);
    EXPECT_LE(1e-9 * static_cast<double>(end - sent), 0.02 + 0.1);
  }
}

// lvi_controller itself: no plant on the bus -> exit status 3 after --startup-timeout, with the
// summary's exit "no_first_state"; the binary runs over memq:// (nothing else in its process).
TEST(NodeLoop, ControllerBinaryExits3WithoutAPlant) {
  const std::string cmd = std::string(LVI_CONTROLLER_BIN) +
                          " --lcm-url memq:// --insecure --quiet --startup-timeout 0.2 > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 3);
}

// The plant's command watchdog over memq: the controller stops (stop flag), the real-time plant
// goes to kSafe watchdog_timeout after the last command it got. The plant applies commands at
// its steps (every dt) and trips at the first step more than the timeout after the accepting
// step, so the state with mode kSafe follows the last command by (timeout, timeout + 2 dt];
// 25 ms more is allowed for a plant thread late on a loaded machine (it is not real time): the
// bound still fails a watchdog of 50 ms, and the lower one fires for one shorter than 20 ms.
TEST(NodeLoop, WatchdogTripsWithinItsTimeoutWhenTheControllerStops) {
  Bed b(30.0, LoopMode::kRealtime);
  // Every entry into kSafe (a loaded machine can stall the controller past the timeout during
  // the run too); the one that counts is the first after the last command.
  struct Recorder {
    void OnState(const lcm::ReceiveBuffer*, const std::string&, const lvi::joint_state_t* m) {
      const bool safe = m->mode == static_cast<int32_t>(plant::Mode::kSafe);
      if (safe && !was_safe && n < safe_ns.size()) safe_ns[n++] = lvi::clock::MonotonicNs();
      was_safe = safe;
    }
    std::array<int64_t, 64> safe_ns{};
    size_t n = 0;
    bool was_safe = false;
  } rec;
  lcm::Subscription* sub = b.lcm.subscribe(lvi::kStateChannel, &Recorder::OnState, &rec);
  control::Controller ctl(b.sc);
  b.plant.Start();
  std::thread stopper([&b] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    b.stop.store(true);
  });
  const LoopSummary s = control::RunControlLoop(ctl, b.tr, Options(LoopMode::kRealtime, kRate, &b.stop));
  stopper.join();
  const int64_t last_cmd = b.tr.command_ns.back();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  b.plant.Stop();
  b.lcm.unsubscribe(sub);
  EXPECT_EQ(s.exit, LoopExit::kInterrupted);
  int64_t safe_ns = 0;  // the plant thread has stopped: rec is ours now
  for (size_t i = 0; i < rec.n; ++i) {
    if (rec.safe_ns[i] > last_cmd) {
      safe_ns = rec.safe_ns[i];
      break;
    }
  }
  ASSERT_GT(safe_ns, 0) << "no kSafe state after the last command";
  const double dt_ms = 1e-6 * static_cast<double>(safe_ns - last_cmd);
  const double timeout_ms = 1e3 * plant::FilterSettings{}.watchdog_timeout;
  std::printf("[ watchdog ] kSafe %.3f ms after the last command (timeout %.1f ms)\n", dt_ms, timeout_ms);
  EXPECT_GT(dt_ms, timeout_ms);
  EXPECT_LE(dt_ms, timeout_ms + 2.0 + 25.0);
  EXPECT_GE(b.plant.counters().filter.watchdog_trips, 1);
}

// PhaseLockCorrection (the grid's re-anchor), against a direct count on the plant's grid: the
// grid's origin at 0, the answered release at 0, the state due at the lead L and arriving at L +
// err; the plant's later states are due at j * P + L (it steps on a fixed grid and skips periods,
// never shifts). The next release after the correction is shift + P.
struct GridCase {
  int64_t period, lead;
};
constexpr GridCase kGrids[] = {{1000000, 100000}, {250000, 100000}, {333333, 20000}};

// The first due time on the plant's grid strictly after the arrival, by walking the grid.
int64_t FirstDueAfter(int64_t arrival, const GridCase& g) {
  int64_t j = -10;
  while (j * g.period + g.lead <= arrival) ++j;
  return j * g.period + g.lead;
}

// The plant's due times after the answered one that had passed when the state arrived.
int64_t DueTimesPassed(int64_t arrival, const GridCase& g) {
  int64_t n = 0;
  for (int64_t j = 1; j * g.period + g.lead <= arrival; ++j) ++n;
  return n;
}

TEST(PhaseLock, AnOffGridStateMovesTheGridByWholePeriodsKeepingThePlantsPhase) {
  int checked = 0;
  for (const GridCase& g : kGrids) {
    for (int64_t err = -3 * g.period - 7777; err <= 3 * g.period + 7777; err += g.period / 37 + 1) {
      if (err <= g.period / 2 && err >= -g.period / 2) continue;
      const control::GridCorrection c = control::PhaseLockCorrection(err, g.period, control::Reanchor::kPeriods, false);
      const int64_t arrival = g.lead + err;
      EXPECT_TRUE(c.reanchored) << err;
      EXPECT_EQ(c.shift_ns % g.period, 0) << err;  // whole periods: the phase is kept
      // The next release opens the lead before the plant's next state, not a period after this one.
      EXPECT_EQ(c.shift_ns + g.period + g.lead, FirstDueAfter(arrival, g)) << err;
      EXPECT_EQ(c.late_periods, DueTimesPassed(arrival, g)) << err;
      ++checked;
    }
  }
  EXPECT_GT(checked, 400);
}

TEST(PhaseLock, ASecondOffGridStateInARowOrTheArrivalModeReanchorsOnTheArrival) {
  for (const GridCase& g : kGrids) {
    for (const int64_t err : {-2 * g.period - 1, -g.period / 2 - 1, g.period / 2 + 1, 5 * g.period / 3}) {
      const int64_t arrival = g.lead + err;
      for (const auto& [mode, previous] : {std::pair{control::Reanchor::kPeriods, true},
                                           std::pair{control::Reanchor::kArrival, false},
                                           std::pair{control::Reanchor::kArrival, true}}) {
        const control::GridCorrection c = control::PhaseLockCorrection(err, g.period, mode, previous);
        EXPECT_TRUE(c.reanchored) << err;
        EXPECT_EQ(c.shift_ns + g.period + g.lead, arrival + g.period) << err;  // the next one a period on
        EXPECT_EQ(c.late_periods, DueTimesPassed(arrival, g)) << err;
      }
    }
  }
}

TEST(PhaseLock, AnErrorWithinHalfAPeriodSlewsAtMost20UsWithoutAReanchor) {
  for (const GridCase& g : kGrids) {
    for (int64_t err = -g.period / 2; err <= g.period / 2; err += g.period / 101 + 1) {
      for (const control::Reanchor mode : {control::Reanchor::kPeriods, control::Reanchor::kArrival}) {
        const control::GridCorrection c = control::PhaseLockCorrection(err, g.period, mode, true);
        EXPECT_FALSE(c.reanchored) << err;
        EXPECT_EQ(c.late_periods, 0) << err;
        EXPECT_LE(std::abs(c.shift_ns), 20000) << err;
        EXPECT_LE(std::abs(c.shift_ns), std::abs(err) / 8) << err;  // towards the arrival, never past it
        EXPECT_GE(c.shift_ns * err, 0) << err;
        if (std::abs(err) >= 8 * 20000) {
          EXPECT_EQ(std::abs(c.shift_ns), 20000) << err;
        }
      }
    }
  }
  EXPECT_EQ(control::PhaseLockCorrection(5000000, 0, control::Reanchor::kPeriods, false).shift_ns, 0);  // no period
}

// --spacing: the earliest start of a tick after the one before (EarliestStartNs). Oracle: the
// rule's two cases by when the tick before started, over a sweep of its start around the release.
TEST(Spacing, ATickStartsHalfAPeriodAfterTheOneBeforeOrAtItsReleaseIfThatComesFirst) {
  int late = 0, on_time = 0;
  for (const GridCase& g : kGrids) {
    const int64_t release = 10 * g.period;  // the tick's own release
    for (int64_t last = release - 2 * g.period; last <= release + g.period; last += g.period / 53 + 1) {
      const int64_t half = control::EarliestStartNs(last, release, g.period, control::Spacing::kHalfPeriod);
      const int64_t rel = control::EarliestStartNs(last, release, g.period, control::Spacing::kRelease);
      EXPECT_EQ(half, last + g.period / 2) << last;  // the rule before: never two ticks within half a period
      if (last + g.period / 2 <= release) {
        EXPECT_EQ(rel, last + g.period / 2) << last;  // the tick before started on time: the same rule
        ++on_time;
      } else {
        EXPECT_EQ(rel, release) << last;  // it started late: a state after the release goes at once
        ++late;
      }
    }
  }
  EXPECT_GT(late, 50);
  EXPECT_GT(on_time, 50);
  // At 4 kHz, a stale tick at the end of its 200 us window, then the late state 20 us later, 30 us
  // before the next release: it waited 105 us for "half a period after", 30 us now.
  const int64_t p = 250000, stale_start = 200000, next_release = 250000;
  EXPECT_EQ(control::EarliestStartNs(stale_start, next_release, p, control::Spacing::kHalfPeriod), 325000);
  EXPECT_EQ(control::EarliestStartNs(stale_start, next_release, p, control::Spacing::kRelease), 250000);
  EXPECT_EQ(control::EarliestStartNs(777, 5000, 0, control::Spacing::kRelease), 777);  // no period
}

}  // namespace
}  // namespace lvi::test
