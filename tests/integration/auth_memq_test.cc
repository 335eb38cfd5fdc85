// Authenticated traffic, in process (memq://, lockstep): the plant's real loop and adapter
// (plant::RunPlantLoop, PlantLcmAdapter, CommandFilter, BulletPlant) with a key, and the
// controller's node (control::ControllerNode: MAC check, layout check, decode, StateDecoder,
// Controller::Step, ToLcm, signed publish) with the same key, on one lcm::LCM. A hostile node without the key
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
#include "controller/lcm/controller_node.h"
#include "model/arm_model.h"
#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"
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
  int64_t controller_malformed = 0;  // verified but failed the layout check or the decode
  int64_t publish_errors = 0;
  std::map<std::string, int64_t> hostile_sent;
  int32_t last_mode = -1;
};

// The controller's node (controller/lcm/controller_node.h, the one lvi_controller and lvi_sim
// use: MAC, layout, decode, StateDecoder, Step, signed publish) with the key, and (when
// hostile) a keyless neighbour that publishes after each tick.
class Node final : public control::Publisher {
 public:
  // Answers states with seq < answer_below (the plant's last state is published, not answered).
  Node(lcm::LCM& lcm, control::Controller& ctl, const wire::Authenticator& auth, bool hostile,
       int64_t answer_below, RunRecord& rec)
      : lcm_(lcm), node_(ctl, Options(auth)), rec_(rec), hostile_(hostile),
        answer_below_(answer_below),
        gen_(kStateChannel, kCommandChannel, kStatusChannel, /*seed=*/5) {
    lcm_.subscribe(kStateChannel, &Node::OnState, this);
  }

  int Publish(const std::string& channel, const uint8_t* data, int len) override {
    if (channel == kCommandChannel) gen_.CaptureCommand(data, len);
    else gen_.CaptureStatus(data, len);
    return lcm_.publish(channel, data, static_cast<unsigned>(len));
  }

  // The node's receive counters, copied into the record (call after the run).
  void Record() const {
    const control::StateReceiver& rx = node_.receiver();
    rec_.decoder = rx.counters();
    rec_.controller_auth.ok = rx.verified();
    rec_.controller_auth.too_short = rx.unauthenticated(wire::AuthCheck::kTooShort);
    rec_.controller_auth.unsigned_mac = rx.unauthenticated(wire::AuthCheck::kUnsigned);
    rec_.controller_auth.bad_mac = rx.unauthenticated(wire::AuthCheck::kBadMac);
    rec_.controller_malformed = rx.malformed();
    rec_.publish_errors = node_.counters().publish_errors;
  }

 private:
  static control::NodeOptions Options(const wire::Authenticator& auth) {
    control::NodeOptions o;
    o.session_id = 77;  // channels: the lvi/channels.h defaults
    o.auth = auth;
    o.measure_timing = false;
    return o;
  }

  void OnState(const lcm::ReceiveBuffer* rbuf, const std::string& /*channel*/) {
    const int len = static_cast<int>(rbuf->data_size);
    const control::StateEvent e = node_.OnBytes(rbuf->data, len);
    // The plant has not heard the node's challenge yet (docs/SECURITY.md): announce it; the
    // lockstep plant re-publishes its state with the challenge at once.
    if (node_.receiver().last_wrong_challenge()) node_.Hello(this);
    if (e != control::StateEvent::kNew) return;  // no re-publication in these runs (asserted)
    const control::JointState& st = node_.receiver().state();
    if (st.seq >= answer_below_) return;
    gen_.CaptureState(rbuf->data, len);
    rec_.last_mode = node_.receiver().meta().mode;
    node_.Tick(st.t, 0, 0, this);
    rec_.taus.emplace_back(node_.command_msg().tau);
    std::vector<double> s(st.q.data(), st.q.data() + st.q.size());
    s.insert(s.end(), st.qd.data(), st.qd.data() + st.qd.size());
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

  lcm::LCM& lcm_;
  control::ControllerNode node_;
  RunRecord& rec_;
  bool hostile_;
  int64_t answer_below_;
  tools::HostileGenerator gen_;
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
  loop.mode = plant::LoopMode::kLockstep;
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
  node.Record();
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
  // One re-publication in each run: state 0 again, answering the node's hello (state 0 was
  // published before the plant heard the node's challenge; docs/SECURITY.md). No timeouts.
  EXPECT_EQ(clean.plant.republished, 1);
  EXPECT_EQ(hostile.plant.republished, 1);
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
  // A replay of the node's own hello while its session is live is a no-op hello (accepted,
  // changes nothing); every other replay is rejected by seq.
  const int64_t replayed_hellos = hostile.plant.filter.hellos - clean.plant.filter.hellos;
  EXPECT_EQ(clean.plant.filter.hellos, 1);
  EXPECT_EQ(stale + replayed_hellos, cmd_replays);
  EXPECT_EQ(hostile.plant.filter.rejected, cmd_replays - replayed_hellos);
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
  EXPECT_EQ(hostile.controller_malformed, 0);  // nothing without the key reaches the decoder
  EXPECT_EQ(hostile.publish_errors, 0);
}

// The plant run id: a command signed with the key but recorded in another run of the plant
// (another plant_session_id) is rejected and changes nothing; a controller that answers states
// of this run is accepted.
TEST(AuthMemq, CommandsForAnotherPlantRunAreRejected) {
  plant::FilterSettings fs;
  fs.plant_session_id = 1000;
  plant::CommandFilter f(6, fs);
  const double tau[6] = {1, 2, 3, 4, 5, 6};
  wire::JointCommandView c;
  c.session_id = 9;
  c.plant_session_id = 999;  // another run's
  c.num_joints = 6;
  c.tau_nm = tau;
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
  wire::JointCommandView a;
  a.session_id = 1;
  a.num_joints = 6;
  a.tau_nm = tau;
  a.seq = 500;
  ASSERT_EQ(f.Offer(a, 0.0), plant::RejectReason::kNone);
  f.Update(0.1);  // watchdog: safe
  ASSERT_EQ(f.mode(), plant::Mode::kSafe);
  wire::JointCommandView b = a;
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
  wire::JointCommandView c = a;
  c.session_id = 3;
  EXPECT_EQ(f.Offer(c, 0.22), plant::RejectReason::kNone);
  EXPECT_EQ(f.active_session(), 3);
}

}  // namespace
}  // namespace lvi
