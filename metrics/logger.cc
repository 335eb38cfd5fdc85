#include "metrics/logger.h"

#include "lvi/wire_check.h"
#include "metrics/views.h"

#include <stdexcept>
#include <utility>

namespace lvi::tools {
namespace {

using lvi::ReadInt32BigEndian;

// lcm-gen's decoders trust length fields (a string length of 0 or a negative array size
// is undefined behaviour; a huge one allocates gigabytes). The fixed-layout types are
// checked against their exact encoded size; control_status_t's layout is walked here.
bool StatusLayoutOk(const uint8_t* d, int len) {
  int pos = 8 + 4 * 8;  // fingerprint, utime, command_seq, state_seq, session_id
  for (int s = 0; s < 2; ++s) {  // scheme, solver_status
    if (len - pos < 4) return false;
    const int32_t slen = ReadInt32BigEndian(d + pos);
    pos += 4;
    if (slen < 1 || slen > len - pos) return false;
    pos += slen;
  }
  pos += 4 + 3 * 8 + 1 + 6 * 8 + 8 + 3 * 8;  // iterations .. unauthenticated_states
  if (len - pos < 4) return false;
  const int32_t n = ReadInt32BigEndian(d + pos);
  pos += 4;
  const int rest = len - pos - lvi::kMacFieldBytes;  // x, qdd, then the MAC
  if (n < 0 || rest < 0 || n > rest / 16) return false;
  return rest == 16 * n;
}

int EncodedSizeForJoints(lvi::joint_state_t m, int n) {
  m.num_joints = n;
  m.q.assign(static_cast<std::size_t>(n), 0.0);
  m.qd = m.q;
  m.tau = m.q;
  return m.getEncodedSize();
}

int EncodedSizeForJoints(lvi::joint_command_t m, int n) {
  m.num_joints = n;
  m.tau.assign(static_cast<std::size_t>(n), 0.0);
  return m.getEncodedSize();
}

}  // namespace

Logger::Logger(lcm::LCM& lcm, RunMetrics& metrics, LoggerSettings settings)
    : lcm_(lcm), metrics_(metrics), settings_(std::move(settings)) {
  state_size_ = EncodedSizeForJoints(lvi::joint_state_t{}, metrics_.num_joints());
  command_size_ = EncodedSizeForJoints(lvi::joint_command_t{}, metrics_.num_joints());
  if (!lcm_.good()) throw std::runtime_error("LCM is not initialised (bad --lcm-url?)");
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
    WriteCsvHeader(csv_, metrics_.num_joints());
    metrics_.SetRowSink([this](const TickRow& row) { WriteCsvRow(csv_, row); });
  }
  for (const auto* name :
       {&settings_.state_channel, &settings_.command_channel, &settings_.status_channel}) {
    channels_[*name];
  }
  sub_ = lcm_.subscribe(".*", &Logger::OnMessage, this);
  if (sub_ == nullptr) throw std::runtime_error("LCM subscribe to \".*\" failed");
  // LCM drops messages beyond 30 queued per subscription by default; a logger descheduled for
  // 10 ms at 3 messages/ms would lose some. Allow about a minute of traffic instead.
  sub_->setQueueCapacity(kQueueCapacity);
}

Logger::~Logger() {
  if (sub_ != nullptr) lcm_.unsubscribe(sub_);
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
  // Never throw through LCM's C callback.
  try {
    ++messages_received_;
    last_recv_utime_ = rbuf->recv_utime;
    ChannelCounters& cc = CountersFor(channel);
    ++cc.received;
    cc.bytes += rbuf->data_size;
    if (log_) {
      event_.timestamp = rbuf->recv_utime;
      event_.channel = channel;
      event_.datalen = static_cast<int32_t>(rbuf->data_size);
      event_.data = rbuf->data;
      if (log_->writeEvent(&event_) != 0) ++event_log_errors_;
    }
    Dispatch(rbuf, channel);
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

void Logger::Dispatch(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  const int n = metrics_.num_joints();
  const int len = static_cast<int>(rbuf->data_size);
  auto reject = [&](Channel c, RejectReason r) {
    ++CountersFor(channel).rejected;
    metrics_.OnRejected(c, r);
  };
  const bool ours = channel == settings_.state_channel || channel == settings_.command_channel ||
                    channel == settings_.status_channel;
  if (!ours) return;
  const wire::AuthCheck a = settings_.auth.Verify(channel, rbuf->data, len);
  if (a != wire::AuthCheck::kOk) {
    auth_.Count(a);
    ++CountersFor(channel).unauthenticated;
    return;
  }

  if (channel == settings_.state_channel) {
    if (len != state_size_) return reject(Channel::kState, RejectReason::kSize);
    // The exact total size does not stop a lying num_joints (lcm-gen resizes the arrays to it
    // before reading them): check the field itself too.
    if (ReadInt32BigEndian(static_cast<const uint8_t*>(rbuf->data) + lvi::kJointStateNumJointsOffset) != n) {
      return reject(Channel::kState, RejectReason::kSize);
    }
    if (state_.decode(rbuf->data, 0, len) != len) return reject(Channel::kState, RejectReason::kDecode);
    const StateView v = ViewOf(state_);
    if (auto r = CheckState(v, n)) return reject(Channel::kState, *r);
    have_plant_state_ = true;
    plant_mode_ = state_.mode;
    plant_active_session_ = state_.active_session_id;
    metrics_.OnState(v, rbuf->recv_utime);
  } else if (channel == settings_.command_channel) {
    if (len != command_size_) return reject(Channel::kCommand, RejectReason::kSize);
    if (ReadInt32BigEndian(static_cast<const uint8_t*>(rbuf->data) + lvi::kJointCommandNumJointsOffset) != n) {
      return reject(Channel::kCommand, RejectReason::kSize);
    }
    if (command_.decode(rbuf->data, 0, len) != len) {
      return reject(Channel::kCommand, RejectReason::kDecode);
    }
    const CommandView v = ViewOf(command_);
    if (auto r = CheckCommand(v, n)) return reject(Channel::kCommand, *r);
    if (IsForeignSession(v.session_id)) {
      ++foreign_session_commands_;
      return;
    }
    metrics_.OnCommand(v, rbuf->recv_utime);
  } else if (channel == settings_.status_channel) {
    if (!StatusLayoutOk(static_cast<const uint8_t*>(rbuf->data), len) ||
        status_.decode(rbuf->data, 0, len) != len) {
      return reject(Channel::kStatus, RejectReason::kDecode);
    }
    const StatusView v = ViewOf(status_);
    if (auto r = CheckStatus(v)) return reject(Channel::kStatus, *r);
    if (IsForeignSession(v.session_id)) {
      ++foreign_session_statuses_;
      return;
    }
    metrics_.OnStatus(v, rbuf->recv_utime);
  }
}

bool Logger::IsForeignSession(int64_t session_id) const {
  return have_plant_state_ && plant_mode_ == lvi::joint_state_t::MODE_RUNNING &&
         plant_active_session_ != 0 && session_id != plant_active_session_;
}

}  // namespace lvi::tools
