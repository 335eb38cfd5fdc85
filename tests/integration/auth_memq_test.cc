// Authenticated traffic, in process (memq://, lockstep): the plant's real loop and adapter
// (plant::RunPlantLoop, PlantLcmAdapter, CommandFilter, BulletPlant) with a key, and the
// controller (MAC check, layout check, decode, StateDecoder, Controller::Step, ToLcm, signed
// publish) with the same key, on one lcm::LCM. A hostile node without the key
// (sim/hostile.h: random bytes, truncated, bit-flipped and forged copies, seq jumps, NaN,
// wrong joint counts, another session, unsigned commands, byte-exact replays of genuine
// commands, states and statuses) publishes after every tick.
//
// Property (docs/SECURITY.md): the torques the controller publishes and the states the plant
// publishes are bit-identical, tick by tick, to a run without the hostile node; the plant's
// state machine (mode, sessions, accepted commands) is unchanged; everything the hostile node
// sent is accounted for: dropped by the MAC (by reason) or, for the byte-exact replays that
// carry a genuine MAC, rejected by the seq rules.
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <thread>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "controller/control/controller.h"
#include "controller/control/scenario.h"
#include "controller/lcm/controller_lcm.h"
#include "model/arm_model.h"
#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"
#include "lvi/wire_check.h"
#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/plant_loop.h"
#include "sim/hostile.h"

namespace lvi {
namespace {

wire::Key TestKey(uint8_t salt) {
  wire::Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(31 * i + salt);
  return k;
}

struct RunRecord {
  std::vector<std::vector<double>> taus;    // every command the controller published
  std::vector<std::vector<double>> states;  // q and qd of every state it answered
  plant::LoopCounters plant;
  control::StateDecoderCounters decoder;
  wire::AuthCounters controller_auth;
  std::map<std::string, int64_t> hostile_sent;
  int32_t last_mode = -1;
};

// The controller node, and (when hostile) a keyless neighbour that publishes after each tick.
class Node {
 public:
  // Answers states with seq < answer_below (the plant's last state is published, not answered).
  Node(lcm::LCM& lcm, control::Controller& ctl, const wire::Authenticator& auth, bool hostile,
       int64_t answer_below, RunRecord& rec)
      : lcm_(lcm), ctl_(ctl), auth_(auth), decoder_(ctl.num_joints()), rec_(rec),
        hostile_(hostile), answer_below_(answer_below),
        gen_(kStateChannel, kCommandChannel, kStatusChannel, /*seed=*/5) {
    state_.q.setZero(ctl.num_joints());
    state_.qd.setZero(ctl.num_joints());
    lcm_.subscribe(kStateChannel, &Node::OnState, this);
  }

 private:
  void OnState(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    const int len = static_cast<int>(rbuf->data_size);
    const wire::AuthCheck a = auth_.Verify(channel, rbuf->data, len);
    rec_.controller_auth.Count(a);
    if (a != wire::AuthCheck::kOk) return;
    ASSERT_TRUE(JointStateLayoutOk(rbuf->data, len));
    ASSERT_EQ(msg_.decode(rbuf->data, 0, len), len);
    if (msg_.seq >= answer_below_) return;
    const control::StateCheck check = decoder_.Decode(msg_, state_, meta_);
    rec_.decoder = decoder_.counters();
    if (check != control::StateCheck::kAccepted) return;
    gen_.CaptureState(rbuf->data, len);
    rec_.last_mode = meta_.mode;
    const control::Command& c = ctl_.Step(state_, state_.t);
    control::CommandEnvelope env;
    env.utime = static_cast<int64_t>(state_.t * 1e6 + 0.5);
    env.seq = seq_++;
    env.session_id = 77;
    env.plant_session_id = meta_.plant_session_id;
    control::ToLcm(c, env, cmd_);
    control::ToLcm(c, env, status_);
    Send(kCommandChannel, cmd_, true);
    Send(kStatusChannel, status_, false);
    rec_.taus.emplace_back(cmd_.tau);
    std::vector<double> s(msg_.q);
    s.insert(s.end(), msg_.qd.begin(), msg_.qd.end());
    rec_.states.push_back(std::move(s));
    if (!hostile_) return;
    // A few hostile messages per tick: with 15 kinds every kind comes every 5 ticks.
    std::string ch, kind;
    tools::HostileGenerator::Bytes bytes;
    for (int i = 0; i < 3; ++i) {
      if (gen_.Next(&ch, &bytes, &kind)) {
        lcm_.publish(ch, bytes.data(), static_cast<unsigned>(bytes.size()));
        ++rec_.hostile_sent[kind];
      }
    }
  }
  template <class Msg>
  void Send(const std::string& ch, const Msg& m, bool command) {
    const int len = auth_.EncodeSigned(ch, m, buf_);
    ASSERT_GT(len, 0);
    ASSERT_EQ(lcm_.publish(ch, buf_.data(), static_cast<unsigned>(len)), 0);
    if (command) gen_.CaptureCommand(buf_.data(), len);
    else gen_.CaptureStatus(buf_.data(), len);
  }

  lcm::LCM& lcm_;
  control::Controller& ctl_;
  const wire::Authenticator& auth_;
  control::StateDecoder decoder_;
  RunRecord& rec_;
  bool hostile_;
  int64_t answer_below_;
  tools::HostileGenerator gen_;
  control::JointState state_;
  control::StateMeta meta_;
  joint_state_t msg_{};
  joint_command_t cmd_{};
  control_status_t status_{};
  std::vector<uint8_t> buf_;
  int64_t seq_ = 0;
};

RunRecord RunPaper(bool hostile, int64_t steps) {
  RunRecord rec;
  control::Scenario sc = control::LoadScenarioFile(LVI_SOURCE_DIR "/scenarios/paper.toml");
  sc.scheme = "mtn";
  // The solver's CPU-time cap (on by default) could trip in one run and not the other on a
  // loaded machine; this test is about the transport, so the solve is made load-independent.
  sc.solver.time_cap_us = 0.0;
  control::Controller ctl(sc);
  const model::Model& model = ctl.model();
  plant::BulletPlant plant(model);
  plant.Reset(Eigen::Map<const Eigen::VectorXd>(sc.q0.data(), model.nq),
              Eigen::VectorXd::Zero(model.nq));
  plant::FilterSettings fs;
  fs.plant_session_id = 0x1234;
  plant::CommandFilter filter(model.nq, fs);
  lcm::LCM lcm("memq://");
  EXPECT_TRUE(lcm.good());
  const wire::Authenticator auth(TestKey(3));
  Node node(lcm, ctl, auth, hostile, steps, rec);
  plant::LoopSettings loop;
  loop.mode = plant::StepMode::kLockstep;
  loop.republish_timeout = 0.5;  // never on a loaded machine: no re-publication in either run
  loop.max_steps = steps;
  loop.auth = auth;
  // A regression that lets a forgery through can stall the lockstep loop (the plant waits for
  // an answer it then rejects): a wall-clock guard ends the run, and the comparisons fail.
  std::atomic<bool> stop{false};
  std::mutex mu;
  std::condition_variable cv;
  bool done = false;
  std::thread guard([&] {
    std::unique_lock<std::mutex> lock(mu);
    if (!cv.wait_for(lock, std::chrono::seconds(20), [&] { return done; })) stop.store(true);
  });
  rec.plant = plant::RunPlantLoop(lcm, plant, model, filter, loop, stop);
  {
    std::lock_guard<std::mutex> lock(mu);
    done = true;
  }
  cv.notify_all();
  guard.join();
  // What the node published after the plant's last step (its final batch) reaches nobody but
  // the node itself: deliver it, so that every hostile state is accounted for.
  while (lcm.handleTimeout(0) > 0) {
  }
  return rec;
}

TEST(AuthMemq, HostileTrafficWithoutTheKeyChangesNothing) {
  constexpr int64_t kSteps = 1500;
  const RunRecord clean = RunPaper(false, kSteps);
  const RunRecord hostile = RunPaper(true, kSteps);

  // The closed loop, bit for bit.
  ASSERT_EQ(clean.taus.size(), static_cast<size_t>(kSteps));
  ASSERT_EQ(hostile.taus.size(), clean.taus.size());
  ASSERT_EQ(hostile.states.size(), clean.states.size());
  for (size_t k = 0; k < clean.taus.size(); ++k) {
    ASSERT_EQ(0, std::memcmp(clean.taus[k].data(), hostile.taus[k].data(),
                             clean.taus[k].size() * sizeof(double)))
        << "torque differs at tick " << k;
    ASSERT_EQ(0, std::memcmp(clean.states[k].data(), hostile.states[k].data(),
                             clean.states[k].size() * sizeof(double)))
        << "state differs at tick " << k;
  }

  // The plant's state machine: the same commands accepted, one session, no other rejection
  // than the replays' (below), still running.
  EXPECT_EQ(hostile.plant.steps, clean.plant.steps);
  EXPECT_EQ(hostile.plant.filter.accepted, clean.plant.filter.accepted);
  EXPECT_EQ(hostile.plant.filter.sessions, 1);
  EXPECT_EQ(hostile.plant.republished, 0);
  EXPECT_EQ(hostile.plant.malformed, 0);  // nothing without the key reaches the decoder
  EXPECT_EQ(hostile.plant.handler_errors, 0);
  EXPECT_EQ(hostile.last_mode, joint_state_t::MODE_RUNNING);
  EXPECT_EQ(clean.plant.auth.dropped(), 0);
  EXPECT_EQ(clean.plant.filter.rejected, 0);

  // Accounting: every hostile command either failed the MAC or (a byte-exact replay of a
  // genuine command) was rejected by the seq rules, never accepted.
  const auto& hs = hostile.hostile_sent;
  auto sent = [&hs](const char* k) { return hs.count(k) ? hs.at(k) : int64_t{0}; };
  int64_t cmd_sent = 0, cmd_replays = sent("cmd_replay_newest") + sent("cmd_replay_old");
  for (const auto& [kind, n] : hs) {
    if (kind.rfind("cmd_", 0) == 0) cmd_sent += n;
  }
  ASSERT_GT(cmd_replays, 100);
  ASSERT_GT(cmd_sent, 1000);
  const auto& by = hostile.plant.filter.by_reason;
  const auto stale = by[static_cast<size_t>(plant::RejectReason::kStaleSeq)] +
                     by[static_cast<size_t>(plant::RejectReason::kDuplicateSeq)];
  EXPECT_EQ(stale, cmd_replays);
  EXPECT_EQ(hostile.plant.filter.rejected, cmd_replays);
  EXPECT_EQ(hostile.plant.auth.dropped(), cmd_sent - cmd_replays);
  EXPECT_EQ(hostile.plant.auth.ok, clean.plant.auth.ok + cmd_replays);
  EXPECT_GT(hostile.plant.auth.unsigned_mac, 0);
  EXPECT_GT(hostile.plant.auth.bad_mac, 0);
  EXPECT_GT(hostile.plant.auth.too_short, 0);

  // The controller: forged and random states fail the MAC; replayed genuine states carry a
  // valid MAC and are rejected by seq (duplicate or out of order).
  const int64_t state_replays = sent("state_replay");
  const int64_t state_other = sent("state_forged") + sent("state_random");
  ASSERT_GT(state_replays, 100);
  EXPECT_EQ(hostile.controller_auth.dropped(), state_other);
  EXPECT_EQ(hostile.decoder.duplicate + hostile.decoder.out_of_order, state_replays);
  EXPECT_EQ(hostile.decoder.accepted, clean.decoder.accepted);
  EXPECT_EQ(hostile.decoder.wrong_plant, 0);
}

// The plant run id: a command signed with the key but recorded in another run of the plant
// (another plant_session_id) is rejected and changes nothing; a controller that answers states
// of this run is accepted.
TEST(AuthMemq, CommandsForAnotherPlantRunAreRejected) {
  plant::FilterSettings fs;
  fs.plant_session_id = 1000;
  plant::CommandFilter f(6, fs);
  const double tau[6] = {1, 2, 3, 4, 5, 6};
  plant::CommandView c;
  c.session_id = 9;
  c.plant_session_id = 999;  // another run's
  c.num_joints = 6;
  c.tau = tau;
  c.num_tau = 6;
  EXPECT_EQ(f.Offer(c, 0.0), plant::RejectReason::kWrongPlant);
  EXPECT_EQ(f.mode(), plant::Mode::kWaiting);
  EXPECT_EQ(f.active_session(), 0);
  c.plant_session_id = 1000;
  EXPECT_EQ(f.Offer(c, 0.001), plant::RejectReason::kNone);
  EXPECT_EQ(f.mode(), plant::Mode::kRunning);
}

// A session that held the plant and was replaced (the watchdog fired, a restarted controller
// took over) never comes back: its recorded commands, replayed while the plant is safe again,
// are rejected (kRetiredSession) and leave the mode alone.
TEST(AuthMemq, AReplacedSessionCannotTakeTheSafePlantBack) {
  plant::FilterSettings fs;
  fs.watchdog_timeout = 0.02;
  plant::CommandFilter f(6, fs);
  const double tau[6] = {0, 0, 0, 0, 0, 0};
  plant::CommandView a;
  a.session_id = 1;
  a.num_joints = 6;
  a.tau = tau;
  a.num_tau = 6;
  a.seq = 500;
  ASSERT_EQ(f.Offer(a, 0.0), plant::RejectReason::kNone);
  f.Update(0.1);  // watchdog: safe
  ASSERT_EQ(f.mode(), plant::Mode::kSafe);
  plant::CommandView b = a;
  b.session_id = 2;  // the restarted controller
  b.seq = 0;
  ASSERT_EQ(f.Offer(b, 0.11), plant::RejectReason::kNone);
  f.Update(0.2);  // dies too: safe
  ASSERT_EQ(f.mode(), plant::Mode::kSafe);
  a.seq = 501;  // a replay of session 1 with a seq it never reached
  EXPECT_EQ(f.Offer(a, 0.21), plant::RejectReason::kRetiredSession);
  EXPECT_EQ(f.mode(), plant::Mode::kSafe);
  EXPECT_EQ(f.active_session(), 2);
  // A fresh session still may.
  plant::CommandView c = a;
  c.session_id = 3;
  EXPECT_EQ(f.Offer(c, 0.22), plant::RejectReason::kNone);
  EXPECT_EQ(f.active_session(), 3);
}

}  // namespace
}  // namespace lvi
