#include "controller/lcm/controller_node.h"

#include <cmath>
#include <utility>

#include "common/clock/clock.h"

namespace lvi::control {

const char* ToString(StateEvent e) {
  switch (e) {
    case StateEvent::kNew: return "new";
    case StateEvent::kRepublished: return "republished";
    case StateEvent::kRejected: return "rejected";
    case StateEvent::kDropped: return "dropped";
  }
  return "unknown";
}

StateReceiver::StateReceiver(int num_joints, const wire::Authenticator& auth, std::string channel,
                             int64_t challenge)
    : decoder_(num_joints, challenge), auth_(auth), channel_(std::move(channel)), reader_(num_joints) {
  state_.q.setZero(num_joints);
  state_.qd.setZero(num_joints);
}

int64_t StateReceiver::unauthenticated() const {
  return unauthenticated(wire::AuthCheck::kTooShort) + unauthenticated(wire::AuthCheck::kUnsigned) +
         unauthenticated(wire::AuthCheck::kBadMac) + unauthenticated(wire::AuthCheck::kTooLong);
}

StateEvent StateReceiver::OnBytes(const void* data, int len) noexcept {
  last_wrong_challenge_ = false;
  const wire::ViewCheck c = reader_.Read(auth_, channel_, data, len);
  if (wire::IsAuthFailure(c)) {
    ++auth_dropped_[static_cast<size_t>(wire::AuthOf(c))];
    return StateEvent::kDropped;
  }
  ++verified_;
  if (c == wire::ViewCheck::kLayout || c == wire::ViewCheck::kDecode) {
    ++malformed_;
    return StateEvent::kDropped;
  }
  // kOk, kJointCount (StateDecoder: kSize) and kNonFinite: the reader's kNonFinite covers tau
  // too, which the controller does not use; StateDecoder judges q and qd.
  return Decide(decoder_.Decode(reader_.view(), state_, meta_));
}

StateEvent StateReceiver::OnMessage(const lvi::joint_state_t& msg) noexcept {
  return Decide(decoder_.Decode(msg, state_, meta_));
}

StateEvent StateReceiver::Decide(StateCheck check) noexcept {
  last_wrong_challenge_ = check == StateCheck::kWrongChallenge;
  switch (check) {
    case StateCheck::kAccepted: ++version_; return StateEvent::kNew;
    case StateCheck::kRepublished: ++republished_; return StateEvent::kRepublished;
    default: return StateEvent::kRejected;
  }
}

HelloSender::HelloSender(int num_joints, int64_t session_id, const wire::Authenticator& auth,
                         std::string channel)
    : auth_(auth), channel_(std::move(channel)) {
  const auto n = static_cast<size_t>(num_joints);
  msg_.seq = -1;
  msg_.state_seq = -1;
  msg_.session_id = session_id;
  msg_.num_joints = static_cast<int32_t>(n);
  msg_.tau.assign(n, 0.0);
  msg_.flags = lvi::joint_command_t::FLAG_HELLO;
  buf_.resize(static_cast<size_t>(msg_.getEncodedSize()));
}

bool HelloSender::Send(int64_t plant_session, int64_t wall_utime, Publisher* out) noexcept {
  msg_.plant_session_id = plant_session;
  msg_.publish_wall_utime = wall_utime;
  ++sent_;
  if (out == nullptr) return true;
  const int len = auth_.EncodeSigned(channel_, msg_, buf_);
  return len >= 0 && out->Publish(channel_, buf_.data(), len) == 0;
}

ControllerNode::ControllerNode(Controller& controller, const NodeOptions& options)
    : controller_(controller), o_(options), rx_(controller.num_joints(), options.auth, options.state_channel, options.session_id),
      hello_(controller.num_joints(), options.session_id, options.auth, options.command_channel) {
  const auto n = static_cast<size_t>(controller.num_joints());
  env_.session_id = o_.session_id;
  cmd_msg_.tau.resize(n);
  status_msg_.x.resize(n);
  status_msg_.qdd.resize(n);
  status_msg_.scheme.reserve(64);
  status_msg_.solver_status.reserve(64);
  cmd_buf_.resize(static_cast<size_t>(cmd_msg_.getEncodedSize()));
  status_buf_.resize(static_cast<size_t>(status_msg_.getEncodedSize()) + 2 * 64);
}

StateEvent ControllerNode::OnBytes(const void* data, int len, int64_t arrival_ns) noexcept {
  const StateEvent e = rx_.OnBytes(data, len);
  if (e == StateEvent::kNew && o_.measure_timing) {
    newest_arrival_ns_ = arrival_ns;
    newest_decoded_ns_ = lvi::clock::MonotonicNs();
  }
  return e;
}

void ControllerNode::Send(const std::string& channel, const lvi::joint_command_t& m, Publisher* out,
                          int64_t* signed_ns, int64_t* sent_ns) noexcept {
  if (out == nullptr) return;
  const int len = o_.auth.EncodeSigned(channel, m, cmd_buf_);  // signed in place: sent from here
  if (signed_ns != nullptr) *signed_ns = lvi::clock::MonotonicNs();
  if (len < 0 || out->Publish(channel, cmd_buf_.data(), len) != 0) ++counters_.publish_errors;
  if (sent_ns != nullptr) *sent_ns = lvi::clock::MonotonicNs();
}

void ControllerNode::Send(const std::string& channel, const lvi::control_status_t& m, Publisher* out) noexcept {
  if (out == nullptr) return;
  const int len = o_.auth.EncodeSigned(channel, m, status_buf_);
  if (len < 0 || out->Publish(channel, status_buf_.data(), len) != 0) ++counters_.publish_errors;
}

const Command& ControllerNode::Tick(double t, int64_t t_in_ns, int64_t deadline_misses, Publisher* out) noexcept {
  const Command& c = controller_.Step(rx_.state(), t);
  TickStamps& st = env_.stamps;
  st = TickStamps{};
  const bool timed = o_.measure_timing;
  if (timed) {
    st.step_done = lvi::clock::MonotonicNs();
    st.state_step_done = rx_.meta().step_done_mono_ns;
    st.state_publish = rx_.meta().publish_mono_ns;
    st.arrival = newest_arrival_ns_;
    st.decoded = newest_decoded_ns_;
    st.tick_start = t_in_ns;
  }
  env_.utime = static_cast<int64_t>(std::llround(t * 1e6));
  env_.seq = next_seq_++;
  env_.deadline_misses = deadline_misses;
  env_.rejected_states = rx_.counters().rejected;
  env_.unauthenticated_states = rx_.unauthenticated();
  env_.plant_session_id = rx_.meta().plant_session_id;
  env_.publish_wall_utime = o_.measure_timing ? lvi::clock::WallUs() : 0;
  ToLcm(c, env_, cmd_msg_);
  // The command first: nothing else delays it.
  Send(o_.command_channel, cmd_msg_, out, timed ? &st.command_signed : nullptr, timed ? &st.command_sent : nullptr);
  env_.tick_us = o_.measure_timing ? 1e-3 * static_cast<double>(lvi::clock::MonotonicNs() - t_in_ns) : 0.0;
  ToLcm(c, env_, status_msg_);
  if (!o_.measure_timing) status_msg_.solve_us = 0.0;
  Send(o_.status_channel, status_msg_, out);
  ++counters_.ticks;
  ++counters_.commands;
  have_command_ = true;
  return c;
}

const char* ToString(TargetEvent e) {
  switch (e) {
    case TargetEvent::kAccepted: return "accepted";
    case TargetEvent::kUnauthenticated: return "unauthenticated";
    case TargetEvent::kMalformed: return "malformed";
    case TargetEvent::kStale: return "stale";
    case TargetEvent::kRejected: return "rejected";
  }
  return "unknown";
}

TargetEvent ControllerNode::OnTargetBytes(const void* data, int len) noexcept {
  const wire::ViewCheck c = target_reader_.Read(o_.auth, o_.target_channel, data, len);
  if (wire::IsAuthFailure(c)) {
    ++target_counters_.unauthenticated;
    return TargetEvent::kUnauthenticated;
  }
  const wire::TaskTargetView& v = target_reader_.view();
  // kNonFinite goes on to SubmitTarget, which rejects and counts it (reason non_finite).
  if (c != wire::ViewCheck::kOk && c != wire::ViewCheck::kNonFinite) {
    ++target_counters_.malformed;
    return TargetEvent::kMalformed;
  }
  if (v.session_id != o_.session_id) {
    ++target_counters_.stale;
    return TargetEvent::kStale;
  }
  Target g;
  g.seq = v.seq;
  g.position = Eigen::Vector3d(v.position_m[0], v.position_m[1], v.position_m[2]);
  g.has_rotation = v.has_rotation;
  g.rotation = Eigen::Vector3d(v.rotation[0], v.rotation[1], v.rotation[2]);
  g.max_speed = v.max_speed;
  g.max_acceleration = v.max_acceleration;
  // The decoded frame is NUL-terminated std::string storage (lcm-gen), so c_str() is safe.
  const TargetReject why = controller_.SubmitTarget(g, target_reader_.message().frame.c_str());
  return why == TargetReject::kNone ? TargetEvent::kAccepted : TargetEvent::kRejected;
}

void ControllerNode::Hello(Publisher* out) noexcept {
  // The plant run of the newest accepted state (0 before any: the plant accepts that too).
  if (!hello_.Send(rx_.meta().plant_session_id, o_.measure_timing ? lvi::clock::WallUs() : 0, out)) {
    ++counters_.publish_errors;
  }
}

bool ControllerNode::Resend(Publisher* out) noexcept {
  if (!have_command_) return false;
  // Same seq and state_seq: the same command, not a new one (see the header).
  cmd_msg_.publish_wall_utime = o_.measure_timing ? lvi::clock::WallUs() : 0;
  Send(o_.command_channel, cmd_msg_, out);
  Send(o_.status_channel, status_msg_, out);
  ++counters_.commands;
  ++counters_.resent;
  return true;
}

}  // namespace lvi::control
