#pragma once
// LCM adapter of the plant: translates lvi::joint_command_t into CommandFilter offers and the
// plant's state into lvi::joint_state_t. It is the robot side's one endpoint on the bus, for the
// Bullet plant (plant/plant_loop.cc) and for any robot bridge (installed as lvictl::lvi_robot_side,
// docs/HARDWARE.md): no Bullet, the robot's state comes in as a plant::RobotState. The loop tells
// it the time (set_now) before it calls lcm.handle*(); the only clock it reads itself is
// CLOCK_MONOTONIC for the loop timing stamps (joint_state_t, "Loop timing stamps": a state's
// publish and sent stamps, a command's receive stamp on the LCM library path), never for a
// decision. It never throws through LCM's C callback.
//
// Every command message goes through the one checked reader, lvi::wire::CommandReader
// (lvi/wire_view.h), then the filter:
//   1. the MAC (lvi/wire_auth.h) over its raw bytes: a failure is dropped before any field is
//      read, counted by reason (unauthenticated_commands in the state, AuthCounters here) and
//      never reaches the filter: it cannot change the mode, the watchdog, the session or the
//      FLAG_COMMAND_REJECTED bit;
//   2. the layout check (lvi/wire_check.h) and lcm-gen's decode: a failure is malformed;
//   3. the CommandFilter's rules (joint count, NaN/Inf, plant run, session, seq): a message the
//      reader refused for its joint count or a NaN/Inf is offered as well, so that the filter
//      counts it under its reason (its seq is then unknown, 0, for a wrong joint count).
// Any other exception in the handler is counted, and the loop keeps running. States are
// published signed (EncodeSigned into a buffer sized once).
//
// Rejections are reported on stderr at most once per `log_interval` seconds (one line with the
// reason of the latest rejection and the number suppressed since the previous line).

#include <cstdint>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "common/transport/udpm_bus.h"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"
#include "lvi/wire_view.h"
#include "plant/command_filter.h"
#include "plant/robot_state.h"

namespace lvi::plant {

// Fills msg from the robot's measured state and the filter's state. `seq` is the state's sequence
// number, flags the FLAG_* bits, wall_utime the publication time (CLOCK_REALTIME, us). Resizes
// msg's arrays to the robot's joint count (no allocation once they have that size).
// unauthenticated: messages dropped by the MAC check so far. Timing stamps: step_done_mono_ns
// from robot, the others "not taken" (0; timed_command_seq -1): PublishState sets them.
void FillState(const RobotState& robot, const CommandFilter& filter, int64_t seq,
               int32_t flags, int64_t wall_utime, int64_t unauthenticated,
               lvi::joint_state_t& msg);

struct AdapterCounters {
  int64_t received = 0;        // messages on the command channel
  wire::AuthCounters auth;     // MAC check of every received message
  int64_t malformed = 0;       // authenticated, but failed layout/decode (also in the filter)
  int64_t handler_errors = 0;  // any other exception caught in the handler
  int64_t answers = 0;         // accepted commands answering the current state (state_seq)
};

class PlantLcmAdapter {
 public:
  // Subscribes to command_channel on lcm, for an arm of num_joints joints (>= 1, else
  // std::invalid_argument). The filter and auth must outlive the adapter.
  PlantLcmAdapter(lcm::LCM& lcm, int num_joints, CommandFilter& filter,
                  const wire::Authenticator& auth, const std::string& state_channel,
                  const std::string& command_channel, double log_interval = 1.0);
  // On a UdpmBus (common/transport/udpm_bus.h): publishes there; the caller reads the bus and
  // hands each command-channel message to OnCommandBytes. bus must outlive the adapter.
  PlantLcmAdapter(transport::UdpmBus& bus, int num_joints, CommandFilter& filter,
                  const wire::Authenticator& auth, const std::string& state_channel,
                  const std::string& command_channel, double log_interval = 1.0);
  ~PlantLcmAdapter();
  PlantLcmAdapter(const PlantLcmAdapter&) = delete;
  PlantLcmAdapter& operator=(const PlantLcmAdapter&) = delete;

  // Time (s, the loop's monotonic base) used for offers and log rate limiting.
  void set_now(double t) { now_ = t; }
  // The state sequence number a command must answer for answered() (lockstep).
  void set_current_state_seq(int64_t seq) { current_state_seq_ = seq; answered_ = false; }
  // True once an accepted command with state_seq == current state seq has arrived since the
  // last set_current_state_seq().
  bool answered() const { return answered_; }
  // True if any command was accepted since the last ClearFresh() (real-time missing count).
  bool fresh() const { return fresh_; }
  void ClearFresh() { fresh_ = false; }
  // True (once: it clears the flag) when an offer changed the challenge since the last call:
  // the lockstep loop then re-publishes its current state at once, so that a new controller's
  // hello is answered without waiting for the republish timeout.
  bool TakeChallengeChanged() {
    const bool c = challenge_changed_;
    challenge_changed_ = false;
    return c;
  }

  // Publishes the state with the given seq and flags (adds FLAG_COMMAND_REJECTED when the last
  // offered command was rejected). Returns LCM's publish status (0 = ok). Timing stamps: the
  // robot's step_done_mono_ns; publish_mono_ns read just before signing; prev_sent_mono_ns, the
  // return of the previous state's send; the stamps of the command MarkApplied last recorded.
  int PublishState(const RobotState& robot, int64_t seq, int32_t flags, int64_t wall_utime);

  // One message of the command channel: the checks above, then the filter. arrival_ns: when it
  // was read (CLOCK_MONOTONIC ns; 0 = not known: the command's receive stamp is then 0).
  // Never throws.
  void OnCommandBytes(const void* data, int len, int64_t arrival_ns = 0);

  // The step that begins at step_start_ns (CLOCK_MONOTONIC ns) applies the newest accepted
  // command: when it is one not marked before, its seq, receive stamp and step_start_ns become
  // the timed command of every later state (joint_state_t.timed_command_seq ...). Call it only
  // for a step that uses the filter's torque (not SafeStop's).
  void MarkApplied(int64_t step_start_ns);

  const AdapterCounters& counters() const { return counters_; }
  const lvi::joint_state_t& last_state() const { return state_msg_; }

 private:
  void OnCommand(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  // True (and the rate limiter restarted) when a stderr line is due (log_interval).
  bool LogDue();

  lcm::LCM* lcm_ = nullptr;             // exactly one of lcm_ and bus_
  transport::UdpmBus* bus_ = nullptr;
  CommandFilter& filter_;
  const wire::Authenticator& auth_;
  std::string state_channel_;
  std::string command_channel_;
  std::vector<uint8_t> state_buf_;
  lcm::Subscription* sub_ = nullptr;
  double log_interval_;
  double now_ = 0.0;
  double last_log_ = -1e300;
  int64_t suppressed_ = 0;
  int64_t current_state_seq_ = -1;
  bool answered_ = false;
  bool fresh_ = false;
  bool last_rejected_ = false;
  bool challenge_changed_ = false;
  // Loop timing stamps: the newest accepted command (seq, read at), the one last applied.
  int64_t newest_seq_ = -1, newest_receive_ns_ = 0;
  int64_t timed_seq_ = -1, timed_receive_ns_ = 0, timed_apply_ns_ = 0;
  int64_t prev_sent_ns_ = 0;
  wire::CommandReader reader_;
  lvi::joint_state_t state_msg_{};
  AdapterCounters counters_;
};

}  // namespace lvi::plant
