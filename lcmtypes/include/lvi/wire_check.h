#pragma once
// Checks on an encoded LCM buffer that must pass BEFORE lcm-gen's decode() sees it.
//
// lcm-gen's decoders resize each array to its length field before checking that the buffer
// holds that many elements: num_joints = -1 throws std::length_error (std::terminate inside
// LCM's C callback), 2^31 - 1 allocates and zero-fills gigabytes. Every adapter (plant,
// controller, logger) therefore checks the layout first with the functions below.
//
// Encoding (big-endian): an 8-byte fingerprint, then the fields in order; every type ends with
// its 32-byte MAC (lvi/wire_auth.h), which is checked before this layout check.
//   joint_state_t:   3 x int64, int32 num_joints, 3 x double[num_joints], 2 x int32, 6 x int64,
//                    6 x int64 (the timing stamps), int8[32] mac
//   joint_command_t: 6 x int64, int32 num_joints, double[num_joints], int32 flags, int8[32] mac
//   control_status_t: 4 x int64, 2 x string (int32 length incl. the NUL, bytes), int32,
//                    3 x double, int8, 6 x double, double, 3 x int64, 8 x int64 (the timing stamps),
//                    int64 target_seq, int8 target_state, double target_distance,
//                    int32 num_joints, 2 x double[num_joints], int8[32] mac
//   task_target_t:   3 x int64, string frame, 3 x double, int8, 3 x double, 2 x double,
//                    int8[32] mac
#include <cstdint>

namespace lvi {

inline constexpr int kFingerprintBytes = 8;                     // lcm-gen's type hash, first
inline constexpr int kMacFieldBytes = 32;                       // int8_t mac[32], always last
inline constexpr int kJointStateNumJointsOffset = 8 + 3 * 8;    // 32
inline constexpr int kJointStateStampBytes = 6 * 8;             // step_done .. command_apply
inline constexpr int kJointStateFixedBytes =
    8 + 3 * 8 + 4 + 2 * 4 + 8 * 8 + kJointStateStampBytes + kMacFieldBytes;  // 188
inline constexpr int kJointStateBytesPerJoint = 3 * 8;          // q, qd, tau
inline constexpr int kJointCommandNumJointsOffset = 8 + 6 * 8;  // 56
inline constexpr int kJointCommandFixedBytes = 8 + 6 * 8 + 4 + 4 + kMacFieldBytes;  // 96
inline constexpr int kJointCommandBytesPerJoint = 8;            // tau

// The longest message of any lvi type that a receiver hashes (lvi/wire_auth.h: Verify): every
// type at kMaxWireJoints joints, control_status_t with both names at their longest (64
// characters and the NUL, lvi/wire_view.h kMaxNameBytes). A longer buffer (an LCM fragmented
// message of up to 256 MB, a 65 KB datagram) is refused in O(1), before any byte is hashed.
inline constexpr int kMaxWireJoints = 64;
inline constexpr int kMaxWireNameBytes = 64;

// The big-endian int32 at p (4 readable bytes).
inline int32_t ReadInt32BigEndian(const uint8_t* p) {
  return static_cast<int32_t>((static_cast<uint32_t>(p[0]) << 24) | (static_cast<uint32_t>(p[1]) << 16) |
                              (static_cast<uint32_t>(p[2]) << 8) | static_cast<uint32_t>(p[3]));
}

// True when the num_joints field at `offset` is >= 0 and `len` is exactly the encoded size of a
// message with that many joints. A consistent message of another joint count passes (decoding
// it is safe); the caller's own joint-count check rejects it, so its reason stays visible.
inline bool ArrayLayoutOk(const void* data, int len, int offset, int fixed_bytes,
                          int bytes_per_joint) {
  if (data == nullptr || len < offset + 4) return false;
  const int32_t n = ReadInt32BigEndian(static_cast<const uint8_t*>(data) + offset);
  return n >= 0 && (len - fixed_bytes) % bytes_per_joint == 0 &&
         (len - fixed_bytes) / bytes_per_joint == n;
}

inline bool JointStateLayoutOk(const void* data, int len) {
  return ArrayLayoutOk(data, len, kJointStateNumJointsOffset, kJointStateFixedBytes,
                       kJointStateBytesPerJoint);
}
inline bool JointCommandLayoutOk(const void* data, int len) {
  return ArrayLayoutOk(data, len, kJointCommandNumJointsOffset, kJointCommandFixedBytes,
                       kJointCommandBytesPerJoint);
}

// control_status_t has two strings before its array: walk the layout. True when both string
// lengths (which count the NUL) are in [1, max_string_bytes + 1] and inside the buffer, and `len`
// is exactly the encoded size for the num_joints field found (>= 0), stored in *num_joints.
inline constexpr int kStatusStringsOffset = 8 + 4 * 8;  // fingerprint, utime .. session_id
inline constexpr int kStatusTargetBytes = 8 + 1 + 8;  // target_seq, target_state, target_distance
inline constexpr int kStatusStampBytes = 8 * 8;      // state_step_done .. command_sent
inline constexpr int kStatusBetweenStringsAndJoints =
    4 + 3 * 8 + 1 + 6 * 8 + 8 + 3 * 8 + kStatusStampBytes + kStatusTargetBytes + 8;  // ... plant_missing_events
inline constexpr int kStatusBytesPerJoint = 2 * 8;      // x, qdd
inline bool ControlStatusLayoutOk(const void* data, int len, int max_string_bytes,
                                  int32_t* num_joints) {
  if (data == nullptr) return false;
  const auto* d = static_cast<const uint8_t*>(data);
  int pos = kStatusStringsOffset;
  for (int s = 0; s < 2; ++s) {  // scheme, solver_status
    if (len - pos < 4) return false;
    const int32_t slen = ReadInt32BigEndian(d + pos);
    pos += 4;
    if (slen < 1 || slen > max_string_bytes + 1 || slen > len - pos) return false;
    pos += slen;
  }
  pos += kStatusBetweenStringsAndJoints;
  if (len - pos < 4) return false;
  const int32_t n = ReadInt32BigEndian(d + pos);
  pos += 4;
  const int rest = len - pos - kMacFieldBytes;  // x, qdd, then the MAC
  if (n < 0 || rest < 0 || n > rest / kStatusBytesPerJoint) return false;
  if (rest != kStatusBytesPerJoint * n) return false;
  *num_joints = n;
  return true;
}

// task_target_t: one string (the frame) between fixed parts. True when its length (counting the
// NUL) is in [1, max_string_bytes + 1] and `len` is exactly the encoded size.
inline constexpr int kTargetStringOffset = 8 + 3 * 8;                       // fingerprint, 3 x int64
inline constexpr int kTargetAfterString = 3 * 8 + 1 + 3 * 8 + 2 * 8 + kMacFieldBytes;  // 97
// (kMaxSignedBytes below: after every layout constant it is made of.)
inline constexpr int kStatusMaxBytes = kStatusStringsOffset + 2 * (4 + kMaxWireNameBytes + 1) +
                                       kStatusBetweenStringsAndJoints + 4 +
                                       kMaxWireJoints * kStatusBytesPerJoint + kMacFieldBytes;
inline constexpr int kStateMaxBytes = kJointStateFixedBytes + kMaxWireJoints * kJointStateBytesPerJoint;
inline constexpr int kMaxSignedBytes = kStateMaxBytes > kStatusMaxBytes ? kStateMaxBytes : kStatusMaxBytes;
static_assert(kMaxSignedBytes == 1724, "the bound documented in docs/SECURITY.md (a 64-joint state)");
static_assert(kMaxSignedBytes >= kJointCommandFixedBytes + kMaxWireJoints * kJointCommandBytesPerJoint,
              "joint_command_t must fit the bound");
static_assert(kMaxSignedBytes >= kTargetStringOffset + 4 + kMaxWireNameBytes + 1 + kTargetAfterString,
              "task_target_t must fit the bound");
inline bool TaskTargetLayoutOk(const void* data, int len, int max_string_bytes) {
  if (data == nullptr || len < kTargetStringOffset + 4) return false;
  const int32_t slen = ReadInt32BigEndian(static_cast<const uint8_t*>(data) + kTargetStringOffset);
  if (slen < 1 || slen > max_string_bytes + 1) return false;
  return len == kTargetStringOffset + 4 + slen + kTargetAfterString;
}

}  // namespace lvi
