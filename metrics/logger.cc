#include "metrics/logger.h"

#include <stdexcept>
#include <utility>

namespace lvi::tools {
namespace {

// The metrics' reason for a reader's: a wrong size or joint count is kSize for the fixed-layout
// types; control_status_t's layout (lengths of its strings) and a bad name are kDecode, as is
// any failed decode.
RejectReason MetricsReason(wire::ViewCheck c, Channel channel) {
  switch (c) {
    case wire::ViewCheck::kLayout:
      return channel == Channel::kStatus ? RejectReason::kDecode : RejectReason::kSize;
    case wire::ViewCheck::kJointCount: return RejectReason::kSize;
    case wire::ViewCheck::kNonFinite: return RejectReason::kNonFinite;
    default: return RejectReason::kDecode;
  }
}

}  // namespace

Logger::Logger(lcm::LCM& lcm, RunMetrics& metrics, LoggerSettings settings)
    : lcm_(&lcm), metrics_(metrics), settings_(std::move(settings)),
      state_(metrics_.num_joints()), command_(metrics_.num_joints()),
      status_(metrics_.num_joints()) {
  if (!lcm_->good()) throw std::runtime_error("LCM is not initialised (bad --lcm-url?)");
  Open();
  sub_ = lcm_->subscribe(".*", &Logger::OnMessage, this);
  if (sub_ == nullptr) throw std::runtime_error("LCM subscribe to \".*\" failed");
  // LCM drops messages beyond 30 queued per subscription by default; a logger descheduled for
  // 10 ms at 3 messages/ms would lose some. Allow about a minute of traffic instead.
  sub_->setQueueCapacity(kQueueCapacity);
}

Logger::Logger(RunMetrics& metrics, LoggerSettings settings)
    : metrics_(metrics), settings_(std::move(settings)), state_(metrics_.num_joints()),
      command_(metrics_.num_joints()), status_(metrics_.num_joints()) {
  Open();
}

void Logger::Open() {
  if (!settings_.event_log_path.empty()) {
    log_ = std::make_unique<lcm::LogFile>(settings_.event_log_path, "w");
    if (!log_->good()) {
      throw std::runtime_error("cannot open event log '" + settings_.event_log_path +
                               "' for writing");
    }
  }
  if (!settings_.csv_path.empty()) {
    csv_.open(settings_.csv_path, std::ios::trunc);
    if (!csv_) throw std::runtime_error("cannot open CSV '" + settings_.csv_path + "' for writing");
    WriteCsvHeader(csv_, metrics_.num_joints(), metrics_.prismatic());
    metrics_.SetRowSink([this](const TickRow& row) { WriteCsvRow(csv_, row); });
  }
  for (const auto* name :
       {&settings_.state_channel, &settings_.command_channel, &settings_.status_channel}) {
    channels_[*name];
  }
}

Logger::~Logger() {
  if (sub_ != nullptr) lcm_->unsubscribe(sub_);
  if (!settings_.csv_path.empty()) metrics_.SetRowSink(nullptr);
}

void Logger::Flush() {
  if (log_) std::fflush(log_->getFilePtr());
  if (csv_.is_open()) csv_.flush();
}

void Logger::Finish() {
  metrics_.Finish();
  Flush();
}

void Logger::OnMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  Handle(channel, rbuf->data, static_cast<int>(rbuf->data_size), rbuf->recv_utime);
}

void Logger::Handle(const std::string& channel, const void* data, int len,
                    int64_t recv_utime) noexcept {
  // Never throw through LCM's C callback.
  try {
    ++messages_received_;
    last_recv_utime_ = recv_utime;
    ChannelCounters& cc = CountersFor(channel);
    ++cc.received;
    cc.bytes += len;
    const bool verified = Dispatch(channel, data, len, recv_utime);
    if (!log_) return;
    if (!verified) {
      if (unverified_recorded_bytes_ + len > kUnverifiedRecordBytes) {
        ++unverified_not_recorded_;
        unverified_not_recorded_bytes_ += len;
        return;
      }
      unverified_recorded_bytes_ += len;
    }
    event_.timestamp = recv_utime;
    event_.channel = channel;
    event_.datalen = len;
    event_.data = const_cast<void*>(data);
    if (log_->writeEvent(&event_) != 0) ++event_log_errors_;
  } catch (...) {
    ++handler_errors_;
  }
}

ChannelCounters& Logger::CountersFor(const std::string& channel) {
  const auto it = channels_.find(channel);
  if (it != channels_.end()) return it->second;
  if (channels_.size() + 1 >= kMaxChannels) return channels_["(other)"];
  return channels_[channel];
}

bool Logger::Dispatch(const std::string& channel, const void* data, int len,
                      int64_t recv_utime) {
  Channel which;
  if (channel == settings_.state_channel) {
    which = Channel::kState;
  } else if (channel == settings_.command_channel) {
    which = Channel::kCommand;
  } else if (channel == settings_.status_channel) {
    which = Channel::kStatus;
  } else if (channel == settings_.target_channel) {
    return OnTarget(channel, data, len);
  } else {
    return !settings_.auth.secure();  // not ours: unauthenticated (with a key)
  }
  const wire::Authenticator& auth = settings_.auth;
  const wire::ViewCheck check =
      which == Channel::kState     ? state_.Read(auth, channel, data, len)
      : which == Channel::kCommand ? command_.Read(auth, channel, data, len)
                                   : status_.Read(auth, channel, data, len);
  if (wire::IsAuthFailure(check)) {
    auth_.Count(wire::AuthOf(check));
    ++CountersFor(channel).unauthenticated;
    return false;
  }
  if (check != wire::ViewCheck::kOk) {
    ++CountersFor(channel).rejected;
    metrics_.OnRejected(which, MetricsReason(check, which));
    return true;
  }
  switch (which) {
    case Channel::kState: {
      const StateView& v = state_.view();
      // Only the newest state of the current plant run says which session is in force: a
      // replayed state (of this run or an earlier one) must not make genuine commands foreign.
      if (metrics_.OnState(v, recv_utime)) {
        have_plant_state_ = true;
        plant_mode_ = v.mode;
        plant_active_session_ = v.active_session_id;
      }
      break;
    }
    case Channel::kCommand:
      if (IsForeignSession(command_.view().session_id)) {
        ++foreign_session_commands_;
      } else {
        metrics_.OnCommand(command_.view(), recv_utime);
      }
      break;
    case Channel::kStatus:
      if (IsForeignSession(status_.view().session_id)) {
        ++foreign_session_statuses_;
      } else {
        metrics_.OnStatus(status_.view(), recv_utime);
        OnTargetSession(status_.view().session_id);
      }
      break;
  }
  return true;
}

bool Logger::OnTarget(const std::string& channel, const void* data, int len) {
  ChannelCounters& cc = CountersFor(channel);
  const wire::ViewCheck check = target_.Read(settings_.auth, channel, data, len);
  if (wire::IsAuthFailure(check)) {
    auth_.Count(wire::AuthOf(check));
    ++cc.unauthenticated;
    ++targets_.unauthenticated;
    return false;
  }
  if (check != wire::ViewCheck::kOk && check != wire::ViewCheck::kNonFinite) {
    ++cc.rejected;
    ++targets_.malformed;
    return true;
  }
  ++targets_.received;
  const wire::TaskTargetView& v = target_.view();
  // The controller's order (controller_node.cc, Controller::SubmitTarget): session, then the
  // numbers, then the seq.
  if (have_status_session_ && v.session_id != status_session_) {
    ++targets_.stale_session;
  } else if (check == wire::ViewCheck::kNonFinite) {
    ++targets_.non_finite;
  } else if (v.max_speed < 0.0 || v.max_acceleration < 0.0) {
    ++targets_.bad_limit;
  } else if (have_target_ && v.seq <= last_target_seq_) {
    ++targets_.out_of_order;
  } else {
    ++targets_.accepted;
    if (v.has_rotation) ++targets_.with_rotation;
    have_target_ = true;
    last_target_seq_ = v.seq;
  }
  return true;
}

void Logger::OnTargetSession(int64_t session_id) {
  if (have_status_session_ && session_id == status_session_) return;
  have_status_session_ = true;  // a new controller session: seqs start over
  status_session_ = session_id;
  have_target_ = false;
}

bool Logger::IsForeignSession(int64_t session_id) const {
  return have_plant_state_ && plant_mode_ == lvi::joint_state_t::MODE_RUNNING &&
         plant_active_session_ != 0 && session_id != plant_active_session_;
}

}  // namespace lvi::tools
