// The plant's LCM adapter and lockstep loop over LCM's in-process memq:// provider. The test
// controller subscribes on the same LCM instance and answers each state from inside the
// callback, so the whole closed loop runs in one thread, deterministically.
#include "plant/plant_lcm.h"

#include <atomic>
#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "model/arm_model.h"
#include "lvi/channels.h"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "plant/plant_loop.h"
#include "common/clock/clock.h"

namespace lvi::plant {
namespace {

// Plays the controller: gravity compensation, one command per state.
struct TestController {
  TestController(lcm::LCM& lcm, const model::Model& m) : lcm_(lcm), model_(m), data_(m) {
    lcm_.subscribe(lvi::kStateChannel, &TestController::OnState, this);
  }
  void OnState(const lcm::ReceiveBuffer*, const std::string&, const lvi::joint_state_t* s) {
    states.push_back(*s);
    if (s->seq >= silent_from && s->seq < silent_to) return;
    if (s->seq >= silent_to && new_session != 0) session = new_session;
    if (drop_next > 0) {
      --drop_next;
      return;
    }
    lvi::joint_command_t c{};
    c.utime = s->utime;
    c.seq = seq++;
    c.state_seq = s->seq;
    c.session_id = session;
    c.publish_wall_utime = 0;
    c.num_joints = joints;
    Eigen::Map<const Eigen::VectorXd> q(s->q.data(), s->num_joints);
    model::ComputeGravity(model_, data_, q);
    c.tau.assign(data_.g.data(), data_.g.data() + data_.g.size());
    c.tau.resize(static_cast<size_t>(joints), 0.0);
    if (extra_joint >= 0 && extra_joint < joints) c.tau[static_cast<size_t>(extra_joint)] += extra_tau;
    lcm_.publish(lvi::kCommandChannel, &c);
  }
  lcm::LCM& lcm_;
  const model::Model& model_;
  model::Data data_;
  std::vector<lvi::joint_state_t> states;
  int64_t seq = 0;
  int64_t session = 7;
  int32_t joints = 6;
  int drop_next = 0;
  int64_t silent_from = -1, silent_to = -1;  // no answers to states in [from, to)
  int64_t new_session = 0;                    // session id used from state silent_to on
  int extra_joint = -1;                       // add extra_tau to this joint's command
  double extra_tau = 0.0;
};

class PlantLcmTest : public ::testing::Test {
 protected:
  PlantLcmTest()
      : model_(model::LoadUrdfFile(LVI_DEFAULT_URDF)), lcm_("memq://"), plant_(model_),
        filter_(model_.nq) {
    Eigen::VectorXd q0(6);
    q0 << 0.0, 0.7853981633974483, -2.6179938779914944, 0.0, 0.0, 0.0;
    plant_.Reset(q0, Eigen::VectorXd::Zero(6));
    // Long enough that a loaded machine never triggers it by accident; tests of the timeout
    // shorten it.
    settings_.republish_timeout = 2.0;
  }
  LoopCounters Run(int64_t steps) {
    settings_.max_steps = steps;
    return RunPlantLoop(lcm_, plant_, model_, filter_, settings_, stop_);
  }

  model::Model model_;
  lcm::LCM lcm_;
  BulletPlant plant_;
  CommandFilter filter_;
  LoopSettings settings_;
  std::atomic<bool> stop_{false};
};

TEST_F(PlantLcmTest, LockstepStepsOncePerAnswer) {
  ASSERT_TRUE(lcm_.good());
  TestController ctl(lcm_, model_);
  const LoopCounters c = Run(200);
  EXPECT_EQ(c.steps, 200);
  EXPECT_EQ(c.republished, 0);
  EXPECT_EQ(c.filter.accepted, 200);
  EXPECT_EQ(c.filter.rejected, 0);
  EXPECT_EQ(plant_.step_count(), 200);
  // States 0..200, consecutive seq, plant time 1 ms per step, running after the first answer.
  ASSERT_GE(ctl.states.size(), 200u);
  for (size_t k = 0; k < 200; ++k) {
    EXPECT_EQ(ctl.states[k].seq, static_cast<int64_t>(k));
    EXPECT_EQ(ctl.states[k].utime, static_cast<int64_t>(k) * 1000);
    EXPECT_EQ(ctl.states[k].num_joints, 6);
  }
  EXPECT_EQ(ctl.states[0].mode, lvi::joint_state_t::MODE_WAITING);
  EXPECT_EQ(ctl.states[1].mode, lvi::joint_state_t::MODE_RUNNING);
  EXPECT_EQ(ctl.states[1].last_command_seq, 0);
  EXPECT_EQ(ctl.states[1].active_session_id, 7);
  // Gravity compensation from rest: the arm barely moves.
  EXPECT_LT(plant_.qd().norm(), 1e-3);
}

TEST_F(PlantLcmTest, LockstepRepublishesAfterALostAnswer) {
  TestController ctl(lcm_, model_);
  ctl.drop_next = 1;  // the answer to state 0 is "lost"
  settings_.republish_timeout = 0.005;
  const LoopCounters c = Run(10);
  EXPECT_EQ(c.steps, 10);
  EXPECT_GE(c.republished, 1);
  ASSERT_GE(ctl.states.size(), 2u);
  EXPECT_EQ(ctl.states[1].seq, 0);
  EXPECT_NE(ctl.states[1].flags & lvi::joint_state_t::FLAG_REPUBLISHED, 0);
  EXPECT_EQ(ctl.states[0].flags & lvi::joint_state_t::FLAG_REPUBLISHED, 0);
}

TEST_F(PlantLcmTest, LockstepIsDeterministic) {
  TestController ctl(lcm_, model_);
  Run(300);
  const Eigen::VectorXd q1 = plant_.q(), qd1 = plant_.qd();
  lcm::LCM lcm2("memq://");
  BulletPlant plant2(model_);
  Eigen::VectorXd q0(6);
  q0 << 0.0, 0.7853981633974483, -2.6179938779914944, 0.0, 0.0, 0.0;
  plant2.Reset(q0, Eigen::VectorXd::Zero(6));
  CommandFilter filter2(6);
  TestController ctl2(lcm2, model_);
  RunPlantLoop(lcm2, plant2, model_, filter2, settings_, stop_);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(q1[i], plant2.q()[i]);
    EXPECT_EQ(qd1[i], plant2.qd()[i]);
  }
}

// The flags are set by what the plant did, not copied from an input: a command beyond joint 2's
// effort limit is saturated (FLAG_TORQUE_SATURATED in the states that follow, the applied torque
// at the limit), and a steady push drives joint 3 into its hard stop (FLAG_AT_POSITION_LIMIT once
// q reaches the URDF limit, never before). Limits and the expected torque come from the model.
// Mutations that turn it red (tried): either flag no longer set in plant_loop.cc's StepFlags.
TEST_F(PlantLcmTest, SaturationAndHardStopsSetTheirFlags) {
  TestController ctl(lcm_, model_);
  ctl.extra_joint = 1;
  ctl.extra_tau = 3.0 * model_.tau_max[1];
  Run(20);
  ASSERT_GE(ctl.states.size(), 20u);
  EXPECT_EQ(ctl.states[0].flags & lvi::joint_state_t::FLAG_TORQUE_SATURATED, 0);  // before any command
  for (size_t k = 1; k < 20; ++k) {
    EXPECT_NE(ctl.states[k].flags & lvi::joint_state_t::FLAG_TORQUE_SATURATED, 0) << k;
    EXPECT_EQ(ctl.states[k].tau[1], model_.tau_max[1]) << k;
  }

  // Joint 3 (index 2) pushed down from q0 = -2.618 rad towards its lower stop (q_min).
  lcm::LCM lcm2("memq://");
  BulletPlant plant2(model_);
  Eigen::VectorXd q0(6);
  q0 << 0.0, 0.7853981633974483, -2.6179938779914944, 0.0, 0.0, 0.0;
  plant2.Reset(q0, Eigen::VectorXd::Zero(6));
  CommandFilter filter2(6);
  TestController push(lcm2, model_);
  push.extra_joint = 2;
  push.extra_tau = -0.5 * model_.tau_max[2];
  settings_.max_steps = 3000;
  RunPlantLoop(lcm2, plant2, model_, filter2, settings_, stop_);
  const double lo = model_.q_min[2];
  size_t first_flag = 0;
  for (size_t k = 0; k < push.states.size(); ++k) {
    const bool flagged = (push.states[k].flags & lvi::joint_state_t::FLAG_AT_POSITION_LIMIT) != 0;
    if (flagged && first_flag == 0) first_flag = k;
    if (!flagged && first_flag == 0) {
      EXPECT_GT(push.states[k].q[2], lo - 1e-9) << k;
    }
  }
  ASSERT_GT(first_flag, 0u) << "joint 3 never reached its stop";
  EXPECT_LE(push.states[first_flag].q[2], lo + 1e-3);  // at the stop when first flagged
  EXPECT_NE(push.states.back().flags & lvi::joint_state_t::FLAG_AT_POSITION_LIMIT, 0);  // held there
}

TEST_F(PlantLcmTest, RejectedCommandsAreCountedAndFlagged) {
  TestController ctl(lcm_, model_);
  ctl.joints = 7;  // every command has the wrong joint count: the plant never steps
  settings_.republish_timeout = 0.005;
  settings_.max_steps = 0;
  // Bound the run with a stop set by a second subscriber after a few states.
  int seen = 0;
  struct Stopper {
    int* seen;
    std::atomic<bool>* stop;
    void On(const lcm::ReceiveBuffer*, const std::string&) {
      if (++*seen >= 5) stop->store(true);
    }
  } stopper{&seen, &stop_};
  lcm_.subscribe(lvi::kStateChannel, &Stopper::On, &stopper);
  const LoopCounters c = RunPlantLoop(lcm_, plant_, model_, filter_, settings_, stop_);
  EXPECT_EQ(c.steps, 0);
  EXPECT_GE(c.filter.rejected, 4);
  EXPECT_EQ(c.filter.rejected, c.filter.by_reason[static_cast<size_t>(RejectReason::kJointCount)]);
  ASSERT_GE(ctl.states.size(), 3u);
  const auto& last = ctl.states.back();
  EXPECT_NE(last.flags & lvi::joint_state_t::FLAG_COMMAND_REJECTED, 0);
  EXPECT_GE(last.rejected_commands, 1);
  EXPECT_EQ(last.mode, lvi::joint_state_t::MODE_WAITING);
}

TEST_F(PlantLcmTest, MalformedMessagesAreCountedAndDoNotStopTheAdapter) {
  const wire::Authenticator insecure;
  PlantLcmAdapter adapter(lcm_, plant_.nq(), filter_, insecure, lvi::kStateChannel, lvi::kCommandChannel, 0.0);
  lvi::joint_command_t c{};
  c.utime = 0;
  c.seq = 0;
  c.state_seq = 0;
  c.session_id = 5;
  c.publish_wall_utime = 0;
  c.num_joints = 6;
  c.tau.assign(6, 0.5);
  std::vector<uint8_t> buf(static_cast<size_t>(c.getEncodedSize()));
  ASSERT_GT(c.encode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  // Truncated.
  lcm_.publish(lvi::kCommandChannel, buf.data(), static_cast<unsigned>(buf.size() / 2));
  // Wrong fingerprint: a state message on the command channel, and a flipped hash byte.
  lvi::joint_state_t s{};
  FillState(StateOf(plant_), filter_, 0, 0, 0, 0, s);
  lcm_.publish(lvi::kCommandChannel, &s);
  std::vector<uint8_t> bad = buf;
  bad[0] ^= 0xFF;
  lcm_.publish(lvi::kCommandChannel, bad.data(), static_cast<unsigned>(bad.size()));
  lcm_.publish(lvi::kCommandChannel, buf.data(), 0u);
  // Then a good one.
  lcm_.publish(lvi::kCommandChannel, buf.data(), static_cast<unsigned>(buf.size()));
  for (int k = 0; k < 5; ++k) lcm_.handleTimeout(10);
  EXPECT_EQ(adapter.counters().received, 5);
  EXPECT_EQ(adapter.counters().malformed, 4);
  EXPECT_EQ(filter_.counters().malformed, 4);
  EXPECT_EQ(adapter.counters().handler_errors, 0);
  EXPECT_EQ(filter_.counters().accepted, 1);
  EXPECT_EQ(filter_.tau()[0], 0.5);
}

TEST_F(PlantLcmTest, StateMessageCarriesPlantState) {
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(6);
  tau[1] = 1000.0;  // saturates
  plant_.Step(tau);
  lvi::joint_state_t s{};
  FillState(StateOf(plant_), filter_, 3, 2, 123, 0, s);
  EXPECT_EQ(s.seq, 3);
  EXPECT_EQ(s.flags, 2);
  EXPECT_EQ(s.publish_wall_utime, 123);
  EXPECT_EQ(s.utime, 1000);
  EXPECT_EQ(s.num_joints, 6);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(s.q[static_cast<size_t>(i)], plant_.q()[i]);
    EXPECT_EQ(s.qd[static_cast<size_t>(i)], plant_.qd()[i]);
    EXPECT_EQ(s.tau[static_cast<size_t>(i)], plant_.applied_tau()[i]);
  }
  EXPECT_EQ(s.tau[1], model_.tau_max[1]);
  EXPECT_EQ(s.last_command_seq, -1);
  EXPECT_EQ(s.active_session_id, 0);
}

// Real-time loop on memq: the controller answers, falls silent (watchdog -> safe, hold law),
// then a new session takes over. Assertions are on modes and counters, not on speed: every
// real-time step takes at least one 1 ms period, so 100 silent steps exceed the 20 ms watchdog.
TEST_F(PlantLcmTest, RealtimeWatchdogSwitchesToSafeAndNewSessionTakesOver) {
  TestController ctl(lcm_, model_);
  ctl.silent_from = 50;
  ctl.silent_to = 150;
  ctl.new_session = 8;
  settings_.mode = LoopMode::kRealtime;
  settings_.duration = 0.25;
  const LoopCounters c = RunPlantLoop(lcm_, plant_, model_, filter_, settings_, stop_);
  EXPECT_EQ(c.steps, 250);
  EXPECT_GE(c.filter.watchdog_trips, 1);  // more only if this machine stalled > 20 ms
  EXPECT_EQ(c.filter.sessions, 2);
  EXPECT_GE(c.hold_steps, 100 - 25);
  // SafeStop brought the arm to a monitored standstill inside the silent 100 steps (watchdog
  // ~21 steps, braking from the slow motion here a few, then the 50-step dwell).
  EXPECT_GT(c.standstill_steps, 0);
  EXPECT_LT(c.standstill_steps, c.hold_steps);
  EXPECT_GE(c.missing_commands, 90);
  bool saw_safe = false;
  for (const auto& st : ctl.states) {
    if (st.seq > 50 && st.seq < 150 && st.mode == lvi::joint_state_t::MODE_SAFE) saw_safe = true;
    if (st.seq > 10 && st.seq < 50) {
      EXPECT_EQ(st.mode, lvi::joint_state_t::MODE_RUNNING) << st.seq;
    }
  }
  EXPECT_TRUE(saw_safe);
  ASSERT_FALSE(ctl.states.empty());
  EXPECT_EQ(ctl.states.back().mode, lvi::joint_state_t::MODE_RUNNING);
  EXPECT_EQ(ctl.states.back().active_session_id, 8);
  // Stopped and held in safe mode, then taken over: the arm has not fallen.
  EXPECT_LT(plant_.qd().norm(), 0.05);
  // The step's timing figures, one sample per step. Each step's state_late (due -> publish)
  // contains its wake_late (due -> awake) and its physics (step_us), so its exact max bounds
  // theirs; no speed is asserted.
  EXPECT_EQ(c.wake_late_us.count, c.steps);
  EXPECT_EQ(c.step_us.count, c.steps);
  EXPECT_EQ(c.state_late_us.count, c.steps);
  EXPECT_GT(c.step_us.min, 0.0);
  EXPECT_GE(c.state_late_us.max, c.wake_late_us.max);
  EXPECT_GE(c.state_late_us.max, c.step_us.max);
  EXPECT_GE(c.state_late_us.min, c.step_us.min);
  // Summed over the steps (the means are exact): due -> publish holds the wake-up and the physics.
  EXPECT_GE(c.state_late_us.mean + 1e-6, c.wake_late_us.mean + c.step_us.mean);
}

// lvi_plant --spin-us: WaitForStep sleeps to PlantWakeNs and polls the clock for the rest, so it
// never returns before the step is due (the clock bounds it: a loaded machine can only make it
// later; no timing figure is asserted). A spin of 1 ms of a 4 ms period: without the poll it would
// return up to 1 ms early.
TEST(PlantWaitForStep, NeverReturnsBeforeTheStepIsDue) {
  std::atomic<bool> stop{false};
  int early = 0;
  for (int i = 0; i < 10; ++i) {
    const int64_t due = clock::MonotonicNs() + 2000000;
    WaitForStep(due, 1000000, 4000000, stop);
    if (clock::MonotonicNs() < due) ++early;
  }
  EXPECT_EQ(early, 0);
}

// PlantWakeNs: the sleep ends spin_ns before the step, spin_ns clamped to [0, period / 2].
TEST(PlantWakeNs, SpinsAtMostHalfThePeriod) {
  const int64_t due = 5000000000, period = 250000;
  EXPECT_EQ(PlantWakeNs(due, 0, period), due);             // no spin: sleep to the step
  EXPECT_EQ(PlantWakeNs(due, 50000, period), due - 50000);  // 50 us at 4 kHz
  EXPECT_EQ(PlantWakeNs(due, 125000, period), due - 125000);
  EXPECT_EQ(PlantWakeNs(due, 300000, period), due - 125000);  // more than half: half
  EXPECT_EQ(PlantWakeNs(due, -7, period), due);               // negative: none
  EXPECT_EQ(PlantWakeNs(due, 50000, 0), due);                 // no period: none
}

TEST(LoopJsonTest, CountersAreOneJsonLine) {
  LoopCounters c;
  c.steps = 3;
  c.filter.by_reason[static_cast<size_t>(RejectReason::kStaleSeq)] = 2;
  const std::string j = CountersJson(c, LoopMode::kLockstep);
  EXPECT_EQ(j.find('\n'), std::string::npos);
  EXPECT_NE(j.find("\"steps\":3"), std::string::npos);
  EXPECT_NE(j.find("\"stale_seq\":2"), std::string::npos);
  EXPECT_NE(j.find("\"mode\":\"lockstep\""), std::string::npos);
  // Lockstep has no step timing: the figures are 0 with count 0 (NaN is no JSON number).
  EXPECT_NE(j.find("\"step_us\":{\"count\":0,\"max\":0.0,\"p50\":0.0,\"p99\":0.0}"), std::string::npos) << j;
}

}  // namespace
}  // namespace lvi::plant

// The real-time plant's overrun rule (plant/plant_loop.h, PeriodsLost) against cyclictest's
// definition of a late wake-up (later than the period): a step that ends less than a whole period
// after the next one was due loses no period; one that ends k.x periods late loses k.
TEST(PlantPeriodsLost, OnlyWholePeriodsLateAreLost) {
  const double period = 250e-6, next = 10.0;
  EXPECT_EQ(lvi::plant::PeriodsLost(next - 1e-6, next, period), 0);           // on time
  EXPECT_EQ(lvi::plant::PeriodsLost(next, next, period), 0);                  // exactly due
  EXPECT_EQ(lvi::plant::PeriodsLost(next + 0.04 * period, next, period), 0);  // 10 us late at 4 kHz
  EXPECT_EQ(lvi::plant::PeriodsLost(next + 0.99 * period, next, period), 0);
  EXPECT_EQ(lvi::plant::PeriodsLost(next + 1.5 * period, next, period), 1);
  EXPECT_EQ(lvi::plant::PeriodsLost(next + 7.2 * period, next, period), 7);
  // Bad input loses nothing and never throws: a zero or NaN period, a NaN time.
  EXPECT_EQ(lvi::plant::PeriodsLost(next + 1.0, next, 0.0), 0);
  EXPECT_EQ(lvi::plant::PeriodsLost(next + 1.0, next, std::nan("")), 0);
  EXPECT_EQ(lvi::plant::PeriodsLost(std::nan(""), next, period), 0);
}
