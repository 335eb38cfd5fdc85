#include "plant/plant_lcm.h"

#include "common/clock/clock.h"
#include "lvi/wire_publish.h"

#include <cstdio>
#include <exception>

namespace lvi::plant {

void FillState(const RobotState& robot, const CommandFilter& filter, int64_t seq,
               int32_t flags, int64_t wall_utime, int64_t unauthenticated,
               lvi::joint_state_t& msg) {
  const int n = static_cast<int>(robot.q_rad.size());
  msg.utime = robot.utime_us;
  msg.seq = seq;
  msg.publish_wall_utime = wall_utime;
  msg.num_joints = n;
  const auto un = static_cast<size_t>(n);
  msg.q.resize(un);
  msg.qd.resize(un);
  msg.tau.resize(un);
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<size_t>(i);
    msg.q[ui] = robot.q_rad[i];
    msg.qd[ui] = robot.qd_rad_s[i];
    msg.tau[ui] = robot.tau_nm[i];
  }
  msg.mode = static_cast<int32_t>(filter.mode());
  msg.flags = flags;
  msg.last_command_seq = filter.last_seq();
  msg.active_session_id = filter.active_session();
  msg.rejected_commands = filter.counters().rejected;
  msg.plant_session_id = filter.plant_session();
  msg.unauthenticated_commands = unauthenticated;
  msg.challenge = filter.challenge();
  msg.late_cycles = robot.late_cycles;
  msg.watchdog_trips = filter.counters().watchdog_trips;
  msg.step_done_mono_ns = robot.step_done_mono_ns;
  msg.publish_mono_ns = 0;
  msg.prev_sent_mono_ns = 0;
  msg.timed_command_seq = -1;
  msg.command_receive_mono_ns = 0;
  msg.command_apply_mono_ns = 0;
}

PlantLcmAdapter::PlantLcmAdapter(lcm::LCM& lcm, int num_joints, CommandFilter& filter,
                                 const wire::Authenticator& auth,
                                 const std::string& state_channel,
                                 const std::string& command_channel, double log_interval)
    : lcm_(&lcm), filter_(filter), auth_(auth), state_channel_(state_channel),
      command_channel_(command_channel), log_interval_(log_interval), reader_(num_joints) {
  sub_ = lcm_->subscribe(command_channel, &PlantLcmAdapter::OnCommand, this);
  const auto un = static_cast<size_t>(num_joints);
  state_msg_.q.resize(un);
  state_msg_.qd.resize(un);
  state_msg_.tau.resize(un);
  state_buf_.resize(static_cast<size_t>(state_msg_.getEncodedSize()));
}

PlantLcmAdapter::PlantLcmAdapter(transport::UdpmBus& bus, int num_joints,
                                 CommandFilter& filter, const wire::Authenticator& auth,
                                 const std::string& state_channel,
                                 const std::string& command_channel, double log_interval)
    : bus_(&bus), filter_(filter), auth_(auth), state_channel_(state_channel),
      command_channel_(command_channel), log_interval_(log_interval), reader_(num_joints) {
  const auto un = static_cast<size_t>(num_joints);
  state_msg_.q.resize(un);
  state_msg_.qd.resize(un);
  state_msg_.tau.resize(un);
  state_buf_.resize(static_cast<size_t>(state_msg_.getEncodedSize()));
}

PlantLcmAdapter::~PlantLcmAdapter() {
  if (sub_ != nullptr) lcm_->unsubscribe(sub_);
}

bool PlantLcmAdapter::LogDue() {
  if (now_ - last_log_ < log_interval_) return false;
  last_log_ = now_;
  return true;
}

void PlantLcmAdapter::OnCommand(const lcm::ReceiveBuffer* rbuf, const std::string& /*channel*/) {
  OnCommandBytes(rbuf->data, static_cast<int>(rbuf->data_size), clock::MonotonicNs());
}

void PlantLcmAdapter::MarkApplied(int64_t step_start_ns) {
  if (newest_seq_ < 0 || newest_seq_ == timed_seq_) return;  // nothing new: the old one holds
  timed_seq_ = newest_seq_;
  timed_receive_ns_ = newest_receive_ns_;
  timed_apply_ns_ = step_start_ns;
}

void PlantLcmAdapter::OnCommandBytes(const void* data, int len, int64_t arrival_ns) {
  // Never let anything escape (into LCM's C callback, or the loop).
  try {
    ++counters_.received;
    const wire::ViewCheck check = reader_.Read(auth_, command_channel_, data, len);
    counters_.auth.Count(wire::AuthOf(check));
    if (wire::IsAuthFailure(check)) {
      if (LogDue()) {
        std::fprintf(stderr,
                     "lvi_plant: dropped an unauthenticated command message (%s, %d bytes), %lld "
                     "dropped so far\n",
                     wire::ToString(check), len, static_cast<long long>(counters_.auth.dropped()));
      }
      return;
    }
    if (check == wire::ViewCheck::kLayout || check == wire::ViewCheck::kDecode) {
      ++counters_.malformed;
      filter_.CountMalformed();
      if (LogDue()) {
        std::fprintf(stderr, "lvi_plant: malformed command message (%d bytes), %lld malformed so far\n",
                     len, static_cast<long long>(counters_.malformed));
      }
      return;
    }
    // kOk, kJointCount, kNonFinite: the filter rejects the last two under its own reason.
    const wire::JointCommandView& cmd = reader_.view();
    const int64_t challenge_before = filter_.challenge();
    const RejectReason r = filter_.Offer(cmd, now_);
    if (CommandFilter::IsHello(cmd) && filter_.challenge() != challenge_before) challenge_changed_ = true;
    last_rejected_ = r != RejectReason::kNone;
    if (last_rejected_) {
      if (LogDue()) {
        std::fprintf(stderr,
                     "lvi_plant: rejected command seq %lld session %lld: %s (%lld rejected, %lld "
                     "lines suppressed)\n",
                     static_cast<long long>(cmd.seq),
                     static_cast<long long>(cmd.session_id), ToString(r),
                     static_cast<long long>(filter_.counters().rejected),
                     static_cast<long long>(suppressed_));
        suppressed_ = 0;
      } else {
        ++suppressed_;
      }
      return;
    }
    if (CommandFilter::IsHello(cmd)) return;  // an announcement: no torque, no answer
    fresh_ = true;
    newest_seq_ = cmd.seq;
    newest_receive_ns_ = arrival_ns;
    if (cmd.state_seq == current_state_seq_) {
      answered_ = true;
      ++counters_.answers;
    }
  } catch (...) {
    ++counters_.handler_errors;
  }
}

int PlantLcmAdapter::PublishState(const RobotState& robot, int64_t seq, int32_t flags,
                                  int64_t wall_utime) {
  if (last_rejected_) flags |= lvi::joint_state_t::FLAG_COMMAND_REJECTED;
  FillState(robot, filter_, seq, flags, wall_utime, counters_.auth.dropped(), state_msg_);
  state_msg_.prev_sent_mono_ns = prev_sent_ns_;
  state_msg_.timed_command_seq = timed_seq_;
  state_msg_.command_receive_mono_ns = timed_receive_ns_;
  state_msg_.command_apply_mono_ns = timed_apply_ns_;
  state_msg_.publish_mono_ns = clock::MonotonicNs();  // last: just before signing
  int rc = -1;
  if (lcm_ != nullptr) {
    rc = wire::PublishSigned(*lcm_, auth_, state_channel_, state_msg_, state_buf_);
  } else {
    const int len = auth_.EncodeSigned(state_channel_, state_msg_, state_buf_);
    rc = len < 0 ? -1 : bus_->Publish(state_channel_, state_buf_.data(), len);
  }
  prev_sent_ns_ = clock::MonotonicNs();
  return rc;
}

}  // namespace lvi::plant
