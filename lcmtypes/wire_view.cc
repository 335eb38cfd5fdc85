#include "lvi/wire_view.h"

#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <stdexcept>
#include <string_view>

#include "lvi/wire_check.h"

namespace lvi::wire {

const char* ToString(ViewCheck check) {
  switch (check) {
    case ViewCheck::kOk: return "ok";
    case ViewCheck::kTooShort: return "too_short";
    case ViewCheck::kUnsigned: return "unsigned";
    case ViewCheck::kBadMac: return "bad_mac";
    case ViewCheck::kTooLong: return "too_long";
    case ViewCheck::kLayout: return "layout";
    case ViewCheck::kJointCount: return "joint_count";
    case ViewCheck::kDecode: return "decode";
    case ViewCheck::kNonFinite: return "non_finite";
    case ViewCheck::kBadName: return "bad_name";
    case ViewCheck::kCount: break;
  }
  return "unknown";
}

AuthCheck AuthOf(ViewCheck c) {
  switch (c) {
    case ViewCheck::kTooShort: return AuthCheck::kTooShort;
    case ViewCheck::kUnsigned: return AuthCheck::kUnsigned;
    case ViewCheck::kBadMac: return AuthCheck::kBadMac;
    case ViewCheck::kTooLong: return AuthCheck::kTooLong;
    default: return AuthCheck::kOk;
  }
}

namespace {

ViewCheck FromAuth(AuthCheck a) {
  switch (a) {
    case AuthCheck::kOk: return ViewCheck::kOk;
    case AuthCheck::kTooShort: return ViewCheck::kTooShort;
    case AuthCheck::kUnsigned: return ViewCheck::kUnsigned;
    case AuthCheck::kTooLong: return ViewCheck::kTooLong;
    default: return ViewCheck::kBadMac;
  }
}

bool AllFinite(const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

// 1-kMaxNameBytes printable ASCII characters: anything else (empty, control bytes, invalid
// UTF-8 from a forged message) is not a name the controller sends, and would make a summary
// JSON unwritable (nlohmann::json refuses invalid UTF-8 on dump).
bool PrintableName(std::string_view v) {
  if (v.empty() || v.size() > static_cast<std::size_t>(kMaxNameBytes)) return false;
  for (const char c : v) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u > 0x7e) return false;
  }
  return true;
}

int RequireJoints(int n) {
  if (n < 1) throw std::invalid_argument("wire view: expected num_joints >= 1, got " + std::to_string(n));
  // Every message fits one datagram and the receivers' length bound (kMaxSignedBytes): an arm
  // with more joints is refused here, at start-up, not dropped message by message as too_long.
  if (n > kMaxWireJoints) {
    throw std::invalid_argument("an arm of " + std::to_string(n) + " joints: lvi messages carry at most " +
                                std::to_string(kMaxWireJoints) + " joints (lvi/wire_check.h kMaxWireJoints)");
  }
  return n;
}

}  // namespace

static_assert(kCommandFlagHello == lvi::joint_command_t::FLAG_HELLO, "message_views.h");

JointStateView ViewOf(const lvi::joint_state_t& m) noexcept {
  JointStateView v;
  v.utime_us = m.utime;
  v.seq = m.seq;
  v.publish_wall_utime_us = m.publish_wall_utime;
  v.num_joints = m.num_joints;
  v.q_rad = m.q.data();
  v.qd_rad_s = m.qd.data();
  v.tau_nm = m.tau.data();
  v.mode = m.mode;
  v.flags = m.flags;
  v.last_command_seq = m.last_command_seq;
  v.active_session_id = m.active_session_id;
  v.rejected_commands = m.rejected_commands;
  v.plant_session_id = m.plant_session_id;
  v.unauthenticated_commands = m.unauthenticated_commands;
  v.challenge = m.challenge;
  v.late_cycles = m.late_cycles;
  v.watchdog_trips = m.watchdog_trips;
  v.step_done_mono_ns = m.step_done_mono_ns;
  v.publish_mono_ns = m.publish_mono_ns;
  v.prev_sent_mono_ns = m.prev_sent_mono_ns;
  v.timed_command_seq = m.timed_command_seq;
  v.command_receive_mono_ns = m.command_receive_mono_ns;
  v.command_apply_mono_ns = m.command_apply_mono_ns;
  return v;
}

JointCommandView ViewOf(const lvi::joint_command_t& m) noexcept {
  JointCommandView v;
  v.utime_us = m.utime;
  v.seq = m.seq;
  v.state_seq = m.state_seq;
  v.session_id = m.session_id;
  v.publish_wall_utime_us = m.publish_wall_utime;
  v.plant_session_id = m.plant_session_id;
  v.num_joints = m.num_joints;
  v.tau_nm = m.tau.data();
  v.flags = m.flags;
  return v;
}

ControlStatusView ViewOf(const lvi::control_status_t& m) noexcept {
  ControlStatusView v;
  v.utime_us = m.utime;
  v.command_seq = m.command_seq;
  v.state_seq = m.state_seq;
  v.session_id = m.session_id;
  v.scheme = m.scheme;
  v.solver_status = m.solver_status;
  v.iterations = m.iterations;
  v.kkt_residual = m.kkt_residual;
  v.solve_us = m.solve_us;
  v.tick_us = m.tick_us;
  v.fallback = m.fallback != 0;
  v.ee_position_m = m.ee_position;
  v.ee_reference_m = m.ee_reference;
  v.ee_error_m = m.ee_error;
  v.deadline_misses = m.deadline_misses;
  v.rejected_states = m.rejected_states;
  v.unauthenticated_states = m.unauthenticated_states;
  v.state_step_done_mono_ns = m.state_step_done_mono_ns;
  v.state_publish_mono_ns = m.state_publish_mono_ns;
  v.state_arrival_mono_ns = m.state_arrival_mono_ns;
  v.state_decoded_mono_ns = m.state_decoded_mono_ns;
  v.tick_start_mono_ns = m.tick_start_mono_ns;
  v.step_done_mono_ns = m.step_done_mono_ns;
  v.command_signed_mono_ns = m.command_signed_mono_ns;
  v.command_sent_mono_ns = m.command_sent_mono_ns;
  v.target_seq = m.target_seq;
  v.target_state = m.target_state;
  v.target_distance = m.target_distance;
  v.plant_missing_events = m.plant_missing_events;
  v.num_joints = m.num_joints;
  v.x = m.x.data();
  v.qdd_rad_s2 = m.qdd.data();
  return v;
}

ViewCheck CheckFields(const JointStateView& v) {
  const int n = v.num_joints;
  if (n > 0 && (v.q_rad == nullptr || v.qd_rad_s == nullptr || v.tau_nm == nullptr)) {
    return ViewCheck::kJointCount;
  }
  if (!AllFinite(v.q_rad, n) || !AllFinite(v.qd_rad_s, n) || !AllFinite(v.tau_nm, n)) {
    return ViewCheck::kNonFinite;
  }
  return ViewCheck::kOk;
}

ViewCheck CheckFields(const JointCommandView& v) {
  if (v.num_joints > 0 && v.tau_nm == nullptr) return ViewCheck::kJointCount;
  return AllFinite(v.tau_nm, v.num_joints) ? ViewCheck::kOk : ViewCheck::kNonFinite;
}

namespace {
// The status's and the target's field checks: every name printable (else kBadName), then every
// scalar and every 3-vector finite (else kNonFinite).
ViewCheck NamesThenFinite(std::initializer_list<std::string_view> names,
                          std::initializer_list<double> scalars,
                          std::initializer_list<const double*> vectors3) {
  for (const std::string_view name : names) {
    if (!PrintableName(name)) return ViewCheck::kBadName;
  }
  for (const double x : scalars) {
    if (!std::isfinite(x)) return ViewCheck::kNonFinite;
  }
  for (const double* v : vectors3) {
    if (!AllFinite(v, 3)) return ViewCheck::kNonFinite;
  }
  return ViewCheck::kOk;
}
}  // namespace

ViewCheck CheckFields(const ControlStatusView& v) {
  // kkt_residual may legitimately be +inf (infeasible); the timing and error fields may not.
  return NamesThenFinite({v.scheme, v.solver_status},
                         {v.ee_error_m, v.solve_us, v.tick_us, v.target_distance}, {});
}

TaskTargetView ViewOf(const lvi::task_target_t& m) noexcept {
  TaskTargetView v;
  v.utime_us = m.utime;
  v.seq = m.seq;
  v.session_id = m.session_id;
  v.frame = m.frame;
  v.position_m = m.position;
  v.has_rotation = m.has_rotation != 0;
  v.rotation = m.rotation;
  v.max_speed = m.max_speed;
  v.max_acceleration = m.max_acceleration;
  return v;
}

ViewCheck CheckFields(const TaskTargetView& v) {
  if (v.frame.empty()) {  // "": the task's frame
    return NamesThenFinite({}, {v.max_speed, v.max_acceleration}, {v.position_m, v.rotation});
  }
  return NamesThenFinite({v.frame}, {v.max_speed, v.max_acceleration}, {v.position_m, v.rotation});
}

// The readers' common second half, once the MAC and the layout are checked and the joint count
// n read from the bytes: a count other than the reader's is kJointCount (the view carries it);
// else decode into the storage sized at construction (the arrays keep their size, so nothing is
// allocated), convert, check the fields.
namespace {
template <class Msg, class View>
ViewCheck DecodeAndCheck(int32_t n, int expected, const void* data, int len, Msg& msg, View& view) {
  if (n != expected) {
    view = {};
    view.num_joints = n;
    return ViewCheck::kJointCount;
  }
  if (msg.decode(data, 0, len) != len) return ViewCheck::kDecode;
  view = ViewOf(msg);
  return CheckFields(view);
}
}  // namespace

// --- readers --------------------------------------------------------------------------------

StateReader::StateReader(int num_joints) : n_(RequireJoints(num_joints)) {
  const auto un = static_cast<std::size_t>(n_);
  msg_.num_joints = n_;
  msg_.q.resize(un);
  msg_.qd.resize(un);
  msg_.tau.resize(un);
}

ViewCheck StateReader::Read(const Authenticator& auth, const std::string& channel,
                            const void* data, int len) noexcept {
  const ViewCheck a = FromAuth(auth.Verify(channel, data, len));
  if (a != ViewCheck::kOk) return a;
  if (!JointStateLayoutOk(data, len)) return ViewCheck::kLayout;
  const int32_t n = ReadInt32BigEndian(static_cast<const uint8_t*>(data) + kJointStateNumJointsOffset);
  return DecodeAndCheck(n, n_, data, len, msg_, view_);
}

CommandReader::CommandReader(int num_joints) : n_(RequireJoints(num_joints)) {
  msg_.num_joints = n_;
  msg_.tau.resize(static_cast<std::size_t>(n_));
}

ViewCheck CommandReader::Read(const Authenticator& auth, const std::string& channel,
                              const void* data, int len) noexcept {
  const ViewCheck a = FromAuth(auth.Verify(channel, data, len));
  if (a != ViewCheck::kOk) return a;
  if (!JointCommandLayoutOk(data, len)) return ViewCheck::kLayout;
  const int32_t n = ReadInt32BigEndian(static_cast<const uint8_t*>(data) + kJointCommandNumJointsOffset);
  return DecodeAndCheck(n, n_, data, len, msg_, view_);
}

StatusReader::StatusReader(int num_joints) : n_(RequireJoints(num_joints)) {
  const auto un = static_cast<std::size_t>(n_);
  msg_.num_joints = n_;
  msg_.x.resize(un);
  msg_.qdd.resize(un);
  // std::string::assign reuses capacity: the longest name the layout check lets through fits.
  msg_.scheme.reserve(kMaxNameBytes + 1);
  msg_.solver_status.reserve(kMaxNameBytes + 1);
}

ViewCheck StatusReader::Read(const Authenticator& auth, const std::string& channel,
                             const void* data, int len) noexcept {
  const ViewCheck a = FromAuth(auth.Verify(channel, data, len));
  if (a != ViewCheck::kOk) return a;
  int32_t n = -1;
  if (!ControlStatusLayoutOk(data, len, kMaxNameBytes, &n)) return ViewCheck::kLayout;
  return DecodeAndCheck(n, n_, data, len, msg_, view_);
}

TargetReader::TargetReader() { msg_.frame.reserve(kMaxNameBytes + 1); }

ViewCheck TargetReader::Read(const Authenticator& auth, const std::string& channel,
                             const void* data, int len) noexcept {
  const ViewCheck a = FromAuth(auth.Verify(channel, data, len));
  if (a != ViewCheck::kOk) return a;
  if (!TaskTargetLayoutOk(data, len, kMaxNameBytes)) return ViewCheck::kLayout;
  if (msg_.decode(data, 0, len) != len) return ViewCheck::kDecode;
  view_ = ViewOf(msg_);
  return CheckFields(view_);
}

}  // namespace lvi::wire
