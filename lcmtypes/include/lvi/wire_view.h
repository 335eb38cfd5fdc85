#pragma once
// The one checked conversion of each received lvi message from raw bytes into a plain view.
//
// Every receiver (plant adapter, controller adapter, logger, lvi_fault, lvi_sim) reads a message
// through one of the three readers below, which do, in this order:
//
//   1. the MAC (lvi/wire_auth.h: Authenticator::Verify) over the raw bytes;
//   2. the layout (lvi/wire_check.h): every length field against the buffer size, before
//      lcm-gen's decode() sees it (its decoders resize arrays to a lying length field);
//   3. the joint count against the receiver's (before decode, so that a message of another
//      size never grows the preallocated arrays) and lcm-gen's decode into storage allocated
//      once in the reader's constructor;
//   4. the field checks: every array value finite; for control_status_t the names printable
//      and the timing and error fields finite.
//
// The first failing step is the returned ViewCheck; on kOk the reader's view() is valid until
// the next Read(). Field names carry their unit (_us, _rad, _rad_s, _nm, _m); a pointer field
// points at num_joints doubles inside the reader.
//
// Heap-free after construction: Read() never allocates (tests/lcm/wire_view_test.cc proves it
// with malloc interposed), never throws and never reads outside [data, data + len).

#include <cstdint>
#include <string>
#include <string_view>

#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"

namespace lvi::wire {

// Why a message has no view. The first three are the MAC check's reasons (AuthCheck).
enum class ViewCheck : int {
  kOk = 0,
  kTooShort,    // MAC: fewer bytes than a fingerprint and a MAC
  kUnsigned,    // MAC: all zero (the sender runs --insecure)
  kBadMac,      // MAC: wrong key, corrupted, truncated, spliced or forged
  kLayout,      // a length field disagrees with the buffer size (or the buffer is too short)
  kJointCount,  // a consistent message for another number of joints than the receiver's
  kDecode,      // lcm-gen's decode failed (wrong fingerprint)
  kNonFinite,   // NaN or Inf in a field that must be finite
  kBadName,     // control_status_t: scheme or solver_status not 1-64 printable ASCII characters
  kCount        // not a reason
};
// "ok", "too_short", "unsigned", "bad_mac", "layout", "joint_count", "decode", "non_finite",
// "bad_name".
const char* ToString(ViewCheck check);
// True for kTooShort, kUnsigned, kBadMac: the message did not authenticate.
inline bool IsAuthFailure(ViewCheck c) {
  return c == ViewCheck::kTooShort || c == ViewCheck::kUnsigned || c == ViewCheck::kBadMac;
}
// The AuthCheck of a ViewCheck (kOk for every reason after the MAC check).
AuthCheck AuthOf(ViewCheck c);

// joint_state_t (lcmtypes/joint_state_t.lcm documents each field).
struct JointStateView {
  int64_t utime_us = 0;               // plant time
  int64_t seq = 0;
  int64_t publish_wall_utime_us = 0;  // since the Unix epoch; <= 0 unknown
  int32_t num_joints = 0;
  const double* q_rad = nullptr;
  const double* qd_rad_s = nullptr;
  const double* tau_nm = nullptr;     // applied
  int32_t mode = 0;
  int32_t flags = 0;
  int64_t last_command_seq = -1;
  int64_t active_session_id = 0;
  int64_t rejected_commands = 0;
  int64_t plant_session_id = 0;
  int64_t unauthenticated_commands = 0;
};

// joint_command_t.
struct JointCommandView {
  int64_t utime_us = 0;               // controller task time
  int64_t seq = 0;
  int64_t state_seq = 0;
  int64_t session_id = 0;
  int64_t publish_wall_utime_us = 0;  // since the Unix epoch; <= 0 unknown
  int64_t plant_session_id = 0;
  int32_t num_joints = 0;
  const double* tau_nm = nullptr;
};

// control_status_t.
struct ControlStatusView {
  int64_t utime_us = 0;
  int64_t command_seq = 0;
  int64_t state_seq = 0;
  int64_t session_id = 0;
  std::string_view scheme;
  std::string_view solver_status;
  int32_t iterations = 0;
  double kkt_residual = 0.0;          // may be +inf (infeasible)
  double solve_us = 0.0;
  double tick_us = 0.0;
  bool fallback = false;
  const double* ee_position_m = nullptr;   // 3 values
  const double* ee_reference_m = nullptr;  // 3 values
  double ee_error_m = 0.0;
  int64_t deadline_misses = 0;
  int64_t rejected_states = 0;
  int64_t unauthenticated_states = 0;
  int32_t num_joints = 0;
  const double* x = nullptr;          // rad/s^2 (acceleration level) or rad/s (velocity level)
  const double* qdd_rad_s2 = nullptr;
};

// Views of messages decoded in this process (lvi_sim, tests): translation only, no checks; the
// view points into `m` and is valid while m lives unchanged.
JointStateView ViewOf(const lvi::joint_state_t& m) noexcept;
JointCommandView ViewOf(const lvi::joint_command_t& m) noexcept;
ControlStatusView ViewOf(const lvi::control_status_t& m) noexcept;

// Field checks of step 4 on a view (also usable on ViewOf() of an in-process message).
ViewCheck CheckFields(const JointStateView& v);
ViewCheck CheckFields(const JointCommandView& v);
ViewCheck CheckFields(const ControlStatusView& v);

// The longest scheme or solver_status name a status may carry.
inline constexpr int kMaxNameBytes = 64;

// One reader per message type and receiver. num_joints >= 1 is the receiver's joint count;
// throws std::invalid_argument otherwise.
class StateReader {
 public:
  explicit StateReader(int num_joints);
  ViewCheck Read(const Authenticator& auth, const std::string& channel, const void* data,
                 int len) noexcept;
  const JointStateView& view() const { return view_; }
  const lvi::joint_state_t& message() const { return msg_; }
  int num_joints() const { return n_; }

 private:
  int n_;
  lvi::joint_state_t msg_{};
  JointStateView view_{};
};

class CommandReader {
 public:
  explicit CommandReader(int num_joints);
  ViewCheck Read(const Authenticator& auth, const std::string& channel, const void* data,
                 int len) noexcept;
  const JointCommandView& view() const { return view_; }
  const lvi::joint_command_t& message() const { return msg_; }
  int num_joints() const { return n_; }

 private:
  int n_;
  lvi::joint_command_t msg_{};
  JointCommandView view_{};
};

class StatusReader {
 public:
  explicit StatusReader(int num_joints);
  ViewCheck Read(const Authenticator& auth, const std::string& channel, const void* data,
                 int len) noexcept;
  const ControlStatusView& view() const { return view_; }
  const lvi::control_status_t& message() const { return msg_; }
  int num_joints() const { return n_; }

 private:
  int n_;
  lvi::control_status_t msg_{};
  ControlStatusView view_{};
};

}  // namespace lvi::wire
