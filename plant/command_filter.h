#pragma once
// Command checks and the watchdog of the plant, as pure code (no LCM, no clock: every time is
// an argument, in seconds on any monotonic time base the caller chooses).
//
// Commands reach Offer() only after their MAC verified (lvi/wire_auth.h, in the LCM adapter):
// these rules order the key holder's own messages; they are not what keeps strangers out.
// Rules (applied in this order to every offered command):
//   1. num_joints / tau size != n                        -> kJointCount
//   2. any tau not finite                                -> kNonFinite
//   3. plant_session_id != this plant run's id (when set) -> kWrongPlant
//      (a command recorded in another run of the plant, replayed)
//   4. session_id == 0, or != the active session while that session is alive (mode kRunning)
//                                                        -> kWrongSession
//   5. a session that was active and has been replaced by another -> kRetiredSession
//      (a replay of an earlier controller of this run; it never comes back)
//      A different non-zero session takes over when there is no active session (kWaiting) or
//      the watchdog has fired (kSafe); its first command may carry any seq.
//   6. same session, seq == last applied seq             -> kDuplicateSeq
//   7. same session, seq <  last applied seq             -> kStaleSeq
// A hello (flags & FLAG_HELLO: a controller announcing its challenge, docs/SECURITY.md "Sessions
// and freshness") passes rules 1-2, then: plant_session_id 0 (a controller that has seen no
// state yet) or this run's id, else kWrongPlant; session_id 0 or, while another session is
// live (kRunning), any other session -> kWrongSession; a retired session -> kRetiredSession.
// An accepted hello makes its session_id the challenge that every state echoes
// (joint_state_t.challenge) and changes nothing else: no torque, mode, watchdog or seq; it is
// counted in `hellos`, not in `accepted`. The challenge is the active session while one is
// live, and becomes the new session on every takeover.
// A rejected command changes nothing but the counters: the last good command stays in force,
// the watchdog keeps its time, the mode does not change.
// Malformed messages (failed decode: truncated, wrong fingerprint) are counted with
// CountMalformed(); they never reach Offer().
//
// Watchdog: Update(t) switches kRunning -> kSafe when no valid command arrived for
// `watchdog_timeout` seconds. In kWaiting and kSafe the plant brings the arm to a controlled
// stop and holds it there (SafeStop, plant/safe_stop.h).
//
// Heap-free after construction (Offer, Update).

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "model/arm_model.h"
#include "lvi/message_views.h"

namespace lvi::plant {

// Same numbers as lvi::joint_state_t::MODE_*.
enum class Mode : int32_t { kWaiting = 0, kRunning = 1, kSafe = 2 };
const char* ToString(Mode m);

enum class RejectReason : int {
  kNone = 0,
  kJointCount,
  kNonFinite,
  kWrongSession,
  kDuplicateSeq,
  kStaleSeq,
  kWrongPlant,
  kRetiredSession,
  kCount  // number of reasons + 1; not a reason
};
const char* ToString(RejectReason r);  // "joint_count", "non_finite", ...

struct FilterSettings {
  double watchdog_timeout = 0.020;   // s without a valid command -> kSafe
  // This plant run's id (joint_state_t.plant_session_id); commands must carry it. 0 = not
  // checked (tests of the other rules only; lvi_plant always draws a random non-zero id).
  int64_t plant_session_id = 0;
};

// How many replaced sessions the filter remembers (a ring: the oldest is forgotten first).
inline constexpr int kRetiredSessionSlots = 64;

// The command the filter takes is the one command view, lvi::wire::JointCommandView
// (lvi/message_views.h: no LCM type): tau_nm points at num_joints doubles. A message of this
// process is viewed with lvi::wire::ViewOf (lvi/wire_view.h), received bytes through
// lvi::wire::CommandReader.

struct FilterCounters {
  int64_t accepted = 0;
  int64_t rejected = 0;                 // sum of by_reason
  std::array<int64_t, static_cast<int>(RejectReason::kCount)> by_reason{};  // index = reason
  int64_t malformed = 0;                // failed decodes (not part of `rejected`)
  int64_t watchdog_trips = 0;           // kRunning -> kSafe transitions
  int64_t sessions = 0;                 // session takeovers (including the first)
  int64_t hellos = 0;                   // accepted hellos (FLAG_HELLO; not in `accepted`)
};

class CommandFilter {
 public:
  // n joints; throws std::invalid_argument if n < 1 or a setting is not positive/finite.
  CommandFilter(int n, const FilterSettings& settings = FilterSettings());

  // Checks cmd received at time t (s). On acceptance the command is in force, the mode becomes
  // kRunning and the watchdog restarts. Returns the reason (kNone = accepted).
  RejectReason Offer(const wire::JointCommandView& cmd, double t);
  // True when cmd carries FLAG_HELLO.
  static bool IsHello(const wire::JointCommandView& cmd);
  void CountMalformed() { ++counters_.malformed; }

  // Watchdog at time t (s); returns the mode now in force.
  Mode Update(double t);

  Mode mode() const { return mode_; }
  // Torque of the last accepted command (zeros before any), N*m.
  const Eigen::VectorXd& tau() const { return tau_; }
  int64_t last_seq() const { return last_seq_; }          // -1 before any command
  int64_t last_state_seq() const { return last_state_seq_; }
  int64_t active_session() const { return session_; }     // 0 before any command
  // The challenge states echo (joint_state_t.challenge): 0 before any hello or command.
  int64_t challenge() const { return challenge_; }
  int64_t plant_session() const { return settings_.plant_session_id; }
  bool IsRetired(int64_t session) const;
  double last_accept_time() const { return last_accept_t_; }
  RejectReason last_reason() const { return last_reason_; } // of the last Offer()
  const FilterCounters& counters() const { return counters_; }
  const FilterSettings& settings() const { return settings_; }

 private:
  RejectReason OfferHello(const wire::JointCommandView& cmd) const;

  int n_;
  FilterSettings settings_;
  Mode mode_ = Mode::kWaiting;
  Eigen::VectorXd tau_;
  int64_t last_seq_ = -1;
  int64_t last_state_seq_ = -1;
  int64_t session_ = 0;
  int64_t challenge_ = 0;
  double last_accept_t_ = 0.0;
  RejectReason last_reason_ = RejectReason::kNone;
  FilterCounters counters_;
  std::array<int64_t, kRetiredSessionSlots> retired_{};  // 0 = empty slot
  int retired_next_ = 0;
};

}  // namespace lvi::plant
