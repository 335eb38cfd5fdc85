#pragma once
// Command checks and the watchdog of the plant, as pure code (no LCM, no clock: every time is
// an argument, in seconds on any monotonic time base the caller chooses).
//
// Rules (applied in this order to every offered command):
//   1. num_joints / tau size != n                        -> kJointCount
//   2. any tau not finite                                -> kNonFinite
//   3. session_id == 0, or != the active session while that session is alive (mode kRunning)
//                                                        -> kWrongSession
//      A different non-zero session takes over when there is no active session (kWaiting) or
//      the watchdog has fired (kSafe); its first command may carry any seq.
//   4. same session, seq == last applied seq             -> kDuplicateSeq
//   5. same session, seq <  last applied seq             -> kStaleSeq
// A rejected command changes nothing but the counters: the last good command stays in force.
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

#include "controller/model/arm_model.h"

namespace lvi::plant {

// Same numbers as lvi::joint_state_t::MODE_*.
enum class Mode : int32_t { kWaiting = 0, kRunning = 1, kSafe = 2 };
const char* ModeName(Mode m);

enum class RejectReason : int {
  kNone = 0,
  kJointCount,
  kNonFinite,
  kWrongSession,
  kDuplicateSeq,
  kStaleSeq,
  kCount  // number of reasons + 1; not a reason
};
const char* RejectReasonName(RejectReason r);  // "joint_count", "non_finite", ...

struct FilterSettings {
  double watchdog_timeout = 0.020;   // s without a valid command -> kSafe
};

// A decoded command, independent of the LCM type. tau points at num_tau doubles.
struct CommandView {
  int64_t seq = 0;
  int64_t state_seq = 0;
  int64_t session_id = 0;
  int64_t utime = 0;
  int32_t num_joints = 0;
  const double* tau = nullptr;
  int num_tau = 0;
};

struct FilterCounters {
  int64_t accepted = 0;
  int64_t rejected = 0;                 // sum of by_reason
  std::array<int64_t, static_cast<int>(RejectReason::kCount)> by_reason{};  // index = reason
  int64_t malformed = 0;                // failed decodes (not part of `rejected`)
  int64_t watchdog_trips = 0;           // kRunning -> kSafe transitions
  int64_t sessions = 0;                 // session takeovers (including the first)
};

class CommandFilter {
 public:
  // n joints; throws std::invalid_argument if n < 1 or a setting is not positive/finite.
  CommandFilter(int n, const FilterSettings& settings = FilterSettings());

  // Checks cmd received at time t (s). On acceptance the command is in force, the mode becomes
  // kRunning and the watchdog restarts. Returns the reason (kNone = accepted).
  RejectReason Offer(const CommandView& cmd, double t);
  void CountMalformed() { ++counters_.malformed; }

  // Watchdog at time t (s); returns the mode now in force.
  Mode Update(double t);

  Mode mode() const { return mode_; }
  // Torque of the last accepted command (zeros before any), N*m.
  const Eigen::VectorXd& tau() const { return tau_; }
  int64_t last_seq() const { return last_seq_; }          // -1 before any command
  int64_t last_state_seq() const { return last_state_seq_; }
  int64_t active_session() const { return session_; }     // 0 before any command
  double last_accept_time() const { return last_accept_t_; }
  RejectReason last_reason() const { return last_reason_; } // of the last Offer()
  const FilterCounters& counters() const { return counters_; }
  const FilterSettings& settings() const { return settings_; }

 private:
  int n_;
  FilterSettings settings_;
  Mode mode_ = Mode::kWaiting;
  Eigen::VectorXd tau_;
  int64_t last_seq_ = -1;
  int64_t last_state_seq_ = -1;
  int64_t session_ = 0;
  double last_accept_t_ = 0.0;
  RejectReason last_reason_ = RejectReason::kNone;
  FilterCounters counters_;
};

}  // namespace lvi::plant
