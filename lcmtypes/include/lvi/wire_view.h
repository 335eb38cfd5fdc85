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
// The first failing step is the returned ViewCheck. The reader's view() is valid until the next
// Read(): on kOk and kNonFinite it is the whole decoded message; on kJointCount only num_joints
// (the message's) is set and its arrays are null; after any other reason it is stale. The view structs are in lvi/message_views.h (no LCM header, so that the pure
// cores take them: plant/command_filter.h, metrics/run_metrics.h).
//
// Heap-free after construction: Read() never allocates (tests/lcm/wire_view_test.cc proves it
// with malloc interposed), never throws and never reads outside [data, data + len).

#include <cstdint>
#include <string>
#include <string_view>

#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/task_target_t.hpp"
#include "lvi/message_views.h"
#include "lvi/wire_auth.h"

namespace lvi::wire {

// Why a message has no view. The first three are the MAC check's reasons (AuthCheck).
enum class ViewCheck : int {
  kOk = 0,
  kTooShort,    // MAC: fewer bytes than a fingerprint and a MAC
  kUnsigned,    // MAC: all zero (the sender runs --insecure)
  kBadMac,      // MAC: wrong key, corrupted, truncated, spliced or forged
  kTooLong,     // longer than any lvi message (kMaxSignedBytes): refused before the MAC, O(1)
  kLayout,      // a length field disagrees with the buffer size (or the buffer is too short)
  kJointCount,  // a consistent message for another number of joints than the receiver's
  kDecode,      // lcm-gen's decode failed (wrong fingerprint)
  kNonFinite,   // NaN or Inf in a field that must be finite
  kBadName,     // control_status_t: scheme or solver_status not 1-64 printable ASCII characters
  kCount        // not a reason
};
// "ok", "too_short", "unsigned", "bad_mac", "too_long", "layout", "joint_count", "decode", "non_finite",
// "bad_name".
const char* ToString(ViewCheck check);
// True for kTooShort, kUnsigned, kBadMac, kTooLong: the message did not authenticate.
inline bool IsAuthFailure(ViewCheck c) {
  return c == ViewCheck::kTooShort || c == ViewCheck::kUnsigned || c == ViewCheck::kBadMac ||
         c == ViewCheck::kTooLong;
}
// The AuthCheck of a ViewCheck (kOk for every reason after the MAC check).
AuthCheck AuthOf(ViewCheck c);

// Views of messages decoded in this process (lvi_sim, tests): translation only, no checks; the
// view points into `m` and is valid while m lives unchanged.
JointStateView ViewOf(const lvi::joint_state_t& m) noexcept;
JointCommandView ViewOf(const lvi::joint_command_t& m) noexcept;
ControlStatusView ViewOf(const lvi::control_status_t& m) noexcept;
TaskTargetView ViewOf(const lvi::task_target_t& m) noexcept;

// Field checks of step 4 on a view (also usable on ViewOf() of an in-process message).
ViewCheck CheckFields(const JointStateView& v);
ViewCheck CheckFields(const JointCommandView& v);
ViewCheck CheckFields(const ControlStatusView& v);
// task_target_t: the frame empty (the task's frame) or 1-64 printable characters (kBadName), every number finite
// (kNonFinite; the controller counts these as its own non_finite rejections).
ViewCheck CheckFields(const TaskTargetView& v);

// The longest scheme or solver_status name a status may carry.
inline constexpr int kMaxNameBytes = kMaxWireNameBytes;  // lvi/wire_check.h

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

// task_target_t (no joint count): MAC, layout (TaskTargetLayoutOk), decode into storage reserved
// at construction, field checks.
class TargetReader {
 public:
  TargetReader();
  ViewCheck Read(const Authenticator& auth, const std::string& channel, const void* data,
                 int len) noexcept;
  const TaskTargetView& view() const { return view_; }
  const lvi::task_target_t& message() const { return msg_; }

 private:
  lvi::task_target_t msg_{};
  TaskTargetView view_{};
};

}  // namespace lvi::wire
