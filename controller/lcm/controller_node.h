#pragma once
// The controller as a node: bytes in, command and status out. One class for every way the
// controller meets the plant: lvi_controller's real-time and lockstep loops
// (controller/main/control_loop.h), its --resume wait for the first state, and lvi_sim's
// in-process controller (sim/sim_runner.cc, direct and memq://).
//
//   bytes in -> lvi::wire::StateReader (lvi/wire_view.h: MAC, layout, joint count, decode into
//   storage sized once) -> StateDecoder checks (controller_lcm.h: size, q/qd finite, plant run,
//   seq) -> newest state
//   Tick():   Controller::Step on the newest state -> command encoded, signed, PUBLISHED FIRST
//             -> then the status (with the tick's compute time) -> counters
//   Hello():  a hello (joint_command_t.FLAG_HELLO) announcing this controller's challenge, its
//             session id; the plant echoes it in every state while no other controller is live,
//             and the receiver accepts only states that echo it (StateDecoder kWrongChallenge):
//             docs/SECURITY.md, "Sessions and freshness". The loop sends one at start and while
//             states arrive that answer another challenge (control_loop.h).
//   Resend(): the last command again, byte for byte the same fields (same seq, same state_seq),
//             only publish_wall_utime and the MAC are new: the answer to a lockstep state the
//             plant re-published because it did not get the answer. A receiver that did get the
//             first copy sees a duplicate (the plant: duplicate_seq; RunMetrics: not a new tick).
//
// No clock of its own beyond the wall stamp of the messages (common/clock/clock.h), no
// transport: the caller passes a Publisher (or nullptr to only fill the messages). Not thread
// safe: one thread calls everything. After construction nothing allocates: the messages and
// the encode buffers are sized for n joints and names of up to 64 characters.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "controller/control/controller.h"
#include "controller/lcm/controller_lcm.h"
#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"
#include "lvi/wire_view.h"

namespace lvi::control {

// Where the node's encoded, signed messages go (an lcm::LCM, a test's mailbox).
class Publisher {
 public:
  virtual ~Publisher() = default;
  // Returns 0 on success.
  virtual int Publish(const std::string& channel, const uint8_t* data, int len) = 0;
};

// What one received message was.
enum class StateEvent {
  kNew,          // an accepted state: the newest one, not yet answered
  kRepublished,  // the last accepted state again with FLAG_REPUBLISHED: re-send the answer
  kRejected,     // failed a StateDecoder check (counted there by reason; another joint count
                 // is kSize there, before any decode)
  kDropped,      // failed the MAC, the layout check or the decode (counted here)
};
const char* ToString(StateEvent e);  // "new", "republished", "rejected", "dropped"

// The receiving half: the checked reader (MAC, layout, joint count, decode), then StateDecoder.
// Used alone by lvi_controller --resume.
class StateReceiver {
 public:
  // challenge: the value accepted states must echo (the controller's session id; 0 = not
  // checked, tests of the other rules only).
  StateReceiver(int num_joints, const wire::Authenticator& auth, std::string channel,
                int64_t challenge = 0);

  // Raw bytes as they came off the bus. Never throws, never allocates once sized.
  StateEvent OnBytes(const void* data, int len) noexcept;
  // An already decoded and verified message (lvi_sim's direct path). Never throws.
  StateEvent OnMessage(const lvi::joint_state_t& msg) noexcept;

  const JointState& state() const { return state_; }  // the newest accepted state
  const StateMeta& meta() const { return meta_; }
  const StateDecoderCounters& counters() const { return decoder_.counters(); }
  // The last message was verified but answered another challenge (a hello is due).
  bool last_wrong_challenge() const { return last_wrong_challenge_; }
  int64_t malformed() const { return malformed_; }  // failed layout or decode
  int64_t unauthenticated(wire::AuthCheck why) const { return auth_dropped_[static_cast<size_t>(why)]; }
  int64_t unauthenticated() const;                  // the three reasons together
  int64_t verified() const { return verified_; }    // passed the MAC
  int64_t accepted_version() const { return version_; }      // +1 per kNew
  int64_t republished_version() const { return republished_; }  // +1 per kRepublished

 private:
  StateEvent Decide(StateCheck check) noexcept;

  StateDecoder decoder_;
  wire::Authenticator auth_;
  std::string channel_;
  wire::StateReader reader_;
  JointState state_;
  StateMeta meta_;
  std::array<int64_t, static_cast<size_t>(wire::AuthCheck::kCount)> auth_dropped_{};
  int64_t malformed_ = 0, verified_ = 0, version_ = 0, republished_ = 0;
  bool last_wrong_challenge_ = false;
};

// Publishes hellos (joint_command_t.FLAG_HELLO: seq and state_seq -1, zero torques) announcing
// `session_id` as the challenge, signed; the message and its buffer are sized once here. Used by
// ControllerNode and by lvi_controller --resume's wait (WaitFirstState).
class HelloSender {
 public:
  HelloSender(int num_joints, int64_t session_id, const wire::Authenticator& auth, std::string channel);
  // plant_session: the plant run of the newest accepted state, 0 before any. Fills message()
  // and publishes it (out == nullptr: fills only). Returns false when encoding or publishing
  // failed. Never throws.
  bool Send(int64_t plant_session, int64_t wall_utime, Publisher* out) noexcept;
  int64_t sent() const { return sent_; }
  const lvi::joint_command_t& message() const { return msg_; }  // the last hello (filled by Send)

  // Rate limit the loops use: at most one hello per this interval, and only while no state was
  // accepted for as long.
  static constexpr int64_t kIntervalNs = 5000000;  // 5 ms

 private:
  wire::Authenticator auth_;
  std::string channel_;
  lvi::joint_command_t msg_{};
  std::vector<uint8_t> buf_;
  int64_t sent_ = 0;
};

// What one received task_target_t was (ControllerNode::OnTargetBytes).
enum class TargetEvent {
  kAccepted,        // passed every check: planned at the next Tick
  kUnauthenticated, // failed the MAC (too short, unsigned, bad MAC)
  kMalformed,       // failed the layout check, the decode or the frame name check
  kStale,           // session_id is not this controller's (an old session's target: replayed)
  kRejected,        // failed Controller::SubmitTarget (counted there by reason)
};
const char* ToString(TargetEvent e);  // "accepted", "unauthenticated", "malformed", "stale", "rejected"

struct NodeTargetCounters {
  int64_t unauthenticated = 0, malformed = 0, stale = 0;  // the rest: ControllerCounters
};

struct NodeOptions {
  int64_t session_id = 1;  // non-zero; also the challenge (docs/SECURITY.md)
  std::string state_channel = lvi::kStateChannel;
  std::string command_channel = lvi::kCommandChannel;
  std::string status_channel = lvi::kStatusChannel;
  std::string target_channel = lvi::kTargetChannel;
  wire::Authenticator auth;   // verifies states and targets, signs command and status (no key: zero MAC)
  bool measure_timing = true; // false: tick_us, solve_us and publish_wall_utime are 0 (lvi_sim)
};

struct NodeCounters {
  int64_t ticks = 0;           // Tick() calls
  int64_t commands = 0;        // commands published or filled (re-sent ones included)
  int64_t resent = 0;
  int64_t publish_errors = 0;  // encode or publish failures
};

class ControllerNode {
 public:
  ControllerNode(Controller& controller, const NodeOptions& options);
  ControllerNode(const ControllerNode&) = delete;
  ControllerNode& operator=(const ControllerNode&) = delete;

  // arrival_ns: when the bytes were read (CLOCK_MONOTONIC ns, 0 = not known). For a kNew state
  // (and options.measure_timing) the node keeps it and the time the checks passed as the next
  // tick's arrival and decoded stamps (control_status_t, "Loop timing stamps").
  StateEvent OnBytes(const void* data, int len, int64_t arrival_ns = 0) noexcept;
  StateEvent OnMessage(const lvi::joint_state_t& msg) noexcept { return rx_.OnMessage(msg); }
  // A task_target_t as it came off the bus: the MAC first, then the layout and decode
  // (wire::TargetReader), then the session id (must be options.session_id: the freshness
  // contract, docs/SECURITY.md), then Controller::SubmitTarget (finite, limits, frame, seq order).
  // A failing target changes nothing but a counter. Never throws, never allocates.
  TargetEvent OnTargetBytes(const void* data, int len) noexcept;
  const NodeTargetCounters& target_counters() const { return target_counters_; }

  // One tick on the newest accepted state at task time t (s): Step, then the command (to `out`
  // first, when not null), then the status with tick_us = now - t_in_ns (CLOCK_MONOTONIC ns at
  // the start of the tick) and the tick's stamps (tick_stamps(): the state's two, its arrival
  // and decoded stamps, t_in_ns, Step done, the command signed, its send returned; all 0 without
  // options.measure_timing). deadline_misses goes into the status. Never throws.
  const Command& Tick(double t, int64_t t_in_ns, int64_t deadline_misses, Publisher* out) noexcept;
  // The loop's count of plant-missing events, carried by every later status (the logger reports
  // it). Never throws.
  void SetPlantMissingEvents(int64_t n) noexcept { env_.plant_missing_events = n; }
  // The last command again (see the header comment); false when there is none yet.
  bool Resend(Publisher* out) noexcept;
  // A hello announcing session_id() (see the header comment). Never throws.
  void Hello(Publisher* out) noexcept;

  // This controller's session id and current challenge: the value every accepted state echoes
  // (joint_state_t.challenge), published as control_status_t.session_id, and the value a
  // streamed target must carry to be accepted.
  int64_t session_id() const { return o_.session_id; }
  int64_t hellos() const { return hello_.sent(); }
  const lvi::joint_command_t& hello_msg() const { return hello_.message(); }
  Controller& controller() { return controller_; }
  const StateReceiver& receiver() const { return rx_; }
  const NodeCounters& counters() const { return counters_; }
  bool have_command() const { return have_command_; }
  const lvi::joint_command_t& command_msg() const { return cmd_msg_; }
  const lvi::control_status_t& status_msg() const { return status_msg_; }
  const TickStamps& tick_stamps() const { return env_.stamps; }  // of the last Tick

 private:
  // Encodes, signs and publishes the command; *signed_ns / *sent_ns (when not null): the
  // CLOCK_MONOTONIC ns after signing and after the send call returned.
  void Send(const std::string& channel, const lvi::joint_command_t& m, Publisher* out,
            int64_t* signed_ns = nullptr, int64_t* sent_ns = nullptr) noexcept;
  void Send(const std::string& channel, const lvi::control_status_t& m, Publisher* out) noexcept;

  Controller& controller_;
  NodeOptions o_;
  StateReceiver rx_;
  wire::TargetReader target_reader_;
  NodeTargetCounters target_counters_;
  CommandEnvelope env_;
  lvi::joint_command_t cmd_msg_{};
  HelloSender hello_;
  lvi::control_status_t status_msg_{};
  std::vector<uint8_t> cmd_buf_, status_buf_;
  int64_t next_seq_ = 0;
  int64_t newest_arrival_ns_ = 0, newest_decoded_ns_ = 0;  // of the newest accepted state
  bool have_command_ = false;
  NodeCounters counters_;
};

}  // namespace lvi::control
