#pragma once
// Adapter between the controller core's structs and the LCM messages (lvi::joint_state_t,
// lvi::joint_command_t, lvi::control_status_t). Translation and checks only: no clock, no
// transport, no control law. Namespace lvi::control (a namespace lvi::lcm would shadow
// LCM's own ::lcm).
//
// State checks, in order (the first failure is the reason counted):
//   kSize       num_joints != n, or an array (q, qd, tau) whose length is not num_joints (a view
//               without arrays: lvi::wire::StateReader's kJointCount)
//   kNonFinite  a NaN/Inf in q or qd (tau, the applied torque reported, is not a control input)
//   kWrongChallenge challenge != this controller's challenge (its session id), when one is set:
//               a state the plant published before it heard this controller's hello, i.e. any
//               recording (of this run or another) replayed, or a plant serving another
//               controller (docs/SECURITY.md, "Sessions and freshness")
//   kWrongPlant plant_session_id == 0, or != that of the first accepted state (a state recorded
//               in another run of the plant, replayed; or a second plant)
//   kDuplicate  seq equal to the last accepted seq (without FLAG_REPUBLISHED)
//   kOutOfOrder seq lower than the last accepted seq, or negative
// These order the key holders' own messages: received bytes reach Decode() only through
// lvi::wire::StateReader (lvi/wire_view.h: MAC, layout, joint count, decode), in
// StateReceiver (controller_node.h).
// A state carrying FLAG_REPUBLISHED with the last accepted seq is kRepublished: not a new
// state, but the caller should re-send its last command (the plant's lockstep timeout).
// Before the first accepted state any non-negative seq is accepted.
// Decode never throws and never allocates once `out` is sized (it is sized on the first call).

#include <cstdint>

#include "controller/control/controller.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/message_views.h"

namespace lvi::control {

enum class StateCheck {
  kAccepted = 0,
  kRepublished,
  kSize,
  kNonFinite,
  kDuplicate,
  kOutOfOrder,
  kWrongPlant,
  kWrongChallenge,
};
const char* ToString(StateCheck check);  // "accepted", "republished", "size", ...

// The fields of a state message the loop needs besides the core's JointState; its
// wire::StateLoopStamps base: the state's loop timing stamps (lvi/message_views.h).
struct StateMeta : wire::StateLoopStamps {
  int64_t utime = 0;               // plant time, us
  int64_t publish_wall_utime = 0;  // us since the epoch (latency measurement only)
  int32_t mode = 0;
  int32_t flags = 0;
  int64_t last_command_seq = -1;
  int64_t active_session_id = 0;
  int64_t plant_session_id = 0;
  int64_t challenge = 0;
};

struct StateDecoderCounters {
  int64_t accepted = 0;
  int64_t republished = 0;
  int64_t rejected = 0;  // sum of the six below
  int64_t size = 0;
  int64_t non_finite = 0;
  int64_t duplicate = 0;
  int64_t out_of_order = 0;
  int64_t wrong_plant = 0;
  int64_t wrong_challenge = 0;
};

class StateDecoder {
 public:
  // challenge: the value every accepted state must echo (the controller's session id); 0 = not
  // checked (tests of the other rules only: lvi_controller and lvi_sim always set one).
  explicit StateDecoder(int num_joints, int64_t challenge = 0);

  // Checks msg; on kAccepted fills `out` (t = utime * 1e-6 s, seq, q, qd) and `meta`.
  // On any other result `out` is left unchanged. Never throws.
  StateCheck Decode(const wire::JointStateView& v, JointState& out, StateMeta& meta) noexcept;
  // A message of this process: its array lengths checked against num_joints, then as above.
  StateCheck Decode(const lvi::joint_state_t& msg, JointState& out, StateMeta& meta) noexcept;

  const StateDecoderCounters& counters() const { return counters_; }
  int64_t last_seq() const { return last_seq_; }  // -1 before the first accepted state
  int64_t plant_session() const { return plant_session_; }  // 0 before the first
  int64_t challenge() const { return challenge_; }
  StateCheck last_check() const { return last_check_; }  // of the last Decode()
  void Reset();  // forget the last seq and the plant run (a new plant session)

 private:
  StateCheck Count(StateCheck result) noexcept;

  int n_;
  int64_t challenge_ = 0;
  StateCheck last_check_ = StateCheck::kAccepted;
  int64_t last_seq_ = -1;
  int64_t plant_session_ = 0;
  StateDecoderCounters counters_;
};

// One tick's loop timing stamps (control_status_t, "Loop timing stamps"), CLOCK_MONOTONIC ns;
// 0 = not taken. The first two are the answered state's (the plant's clock), echoed.
struct TickStamps {
  int64_t state_step_done = 0, state_publish = 0;
  int64_t arrival = 0, decoded = 0, tick_start = 0, step_done = 0;
  int64_t command_signed = 0, command_sent = 0;
};

// Per-message fields that come from the loop, not the core.
struct CommandEnvelope {
  int64_t utime = 0;               // task time of the command, us
  int64_t seq = 0;                 // command seq within the session
  int64_t session_id = 0;          // random non-zero, drawn in main
  int64_t plant_session_id = 0;    // of the state answered (StateMeta::plant_session_id)
  int64_t publish_wall_utime = 0;  // CLOCK_REALTIME at publication, us
  double tick_us = 0.0;            // compute time of this tick, us
  int64_t deadline_misses = 0;
  int64_t rejected_states = 0;
  int64_t unauthenticated_states = 0;
  int64_t plant_missing_events = 0;  // the loop's count (control_status_t.plant_missing_events)
  TickStamps stamps;                 // status only
};

// Fill messages from the core's command. Resizes the message arrays to n (no allocation
// once they have that size). Never throws.
void ToLcm(const Command& command, const CommandEnvelope& env, lvi::joint_command_t& msg) noexcept;
void ToLcm(const Command& command, const CommandEnvelope& env, lvi::control_status_t& msg) noexcept;

// The inverse of ToLcm for the command (used by tests and the logger): checks the size and
// finiteness of tau; returns false (and leaves tau unchanged) when they are wrong.
bool FromLcm(const lvi::joint_command_t& msg, int num_joints, Eigen::VectorXd& tau) noexcept;

}  // namespace lvi::control
