#include "controller/main/node_transport.h"

#include <poll.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "common/clock/clock.h"

namespace lvi::control {

LcmTransport::LcmTransport(lcm::LCM& lcm, const std::string& state_channel,
                           const std::string& target_channel)
    : lcm_(lcm) {
  sub_ = lcm_.subscribe(state_channel, &LcmTransport::OnRaw, this);
  if (!target_channel.empty()) {
    target_sub_ = lcm_.subscribe(target_channel, &LcmTransport::OnTargetRaw, this);
  }
}

LcmTransport::~LcmTransport() {
  if (sub_ != nullptr) lcm_.unsubscribe(sub_);
  if (target_sub_ != nullptr) lcm_.unsubscribe(target_sub_);
}

void LcmTransport::OnTargetRaw(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  if (sink_ == nullptr) return;
  ++delivered_;
  sink_->OnTargetBytes(rbuf->data, static_cast<int>(rbuf->data_size));
}

int LcmTransport::Publish(const std::string& channel, const uint8_t* data, int len) {
  return lcm_.publish(channel, data, static_cast<unsigned int>(len));
}

void LcmTransport::OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  if (sink_ == nullptr) return;
  ++delivered_;
  sink_->OnStateBytes(rbuf->data, static_cast<int>(rbuf->data_size), lvi::clock::MonotonicNs(), {});
}

RxResult LcmTransport::Receive(int64_t until_ns, StateSink& sink) {
  const int64_t left = until_ns - lvi::clock::MonotonicNs();
  pollfd pfd{};
  pfd.fd = lcm_.getFileno();
  pfd.events = POLLIN;
  const timespec ts = lvi::clock::ToTimespec(left > 0 ? left : 0);
  const int r = ppoll(&pfd, 1, &ts, nullptr);
  if (r < 0) return errno == EINTR ? RxResult::kNothing : RxResult::kError;
  if (r == 0) return RxResult::kNothing;
  sink_ = &sink;
  delivered_ = 0;
  const int h = lcm_.handleTimeout(0);  // one message (the fd is readable)
  sink_ = nullptr;
  if (h < 0) return RxResult::kError;
  // A message of another channel counts as nothing.
  return delivered_ > 0 ? RxResult::kMessage : RxResult::kNothing;
}

MailboxTransport::MailboxTransport(lcm::LCM& lcm, const std::string& state_channel) : lcm_(lcm) {
  sub_ = lcm_.subscribe(state_channel, &MailboxTransport::OnRaw, this);
}

MailboxTransport::~MailboxTransport() {
  if (sub_ != nullptr) lcm_.unsubscribe(sub_);
}

int MailboxTransport::Publish(const std::string& channel, const uint8_t* data, int len) {
  return lcm_.publish(channel, data, static_cast<unsigned int>(len));
}

void MailboxTransport::OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  const int len = static_cast<int>(rbuf->data_size);
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (count_ == kSlots || len > kSlotBytes || len < 0) {
      ++overflowed_;
      return;
    }
    Slot& s = ring_[static_cast<size_t>((head_ + count_) % kSlots)];
    s.len = len;
    s.arrival_ns = lvi::clock::MonotonicNs();
    std::memcpy(s.data.data(), rbuf->data, static_cast<size_t>(len));
    ++count_;
  }
  cv_.notify_one();
}

RxResult MailboxTransport::Receive(int64_t until_ns, StateSink& sink) {
  {
    std::unique_lock<std::mutex> lock(mu_);
    // steady_clock is CLOCK_MONOTONIC on Linux (libstdc++).
    const std::chrono::steady_clock::time_point until{std::chrono::nanoseconds(until_ns)};
    if (!cv_.wait_until(lock, until, [this] { return count_ > 0; })) return RxResult::kNothing;
    const Slot& s = ring_[static_cast<size_t>(head_)];
    out_.len = s.len;
    out_.arrival_ns = s.arrival_ns;
    std::memcpy(out_.data.data(), s.data.data(), static_cast<size_t>(s.len));
    head_ = (head_ + 1) % kSlots;
    --count_;
  }
  sink.OnStateBytes(out_.data.data(), out_.len, out_.arrival_ns, {});
  return RxResult::kMessage;
}

int64_t MailboxTransport::overflowed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return overflowed_;
}

}  // namespace lvi::control

// ---- UdpmTransport -----------------------------------------------------------------------

namespace lvi::control {

bool UdpmTransport::Handles(const std::string& url) {
  lvi::transport::UdpmUrl u;
  return lvi::transport::ParseUdpmUrl(lvi::transport::EffectiveUrl(url), u).empty();
}

namespace {
std::vector<std::string> ControllerChannels(const std::string& state_channel, const std::string& target_channel) {
  std::vector<std::string> c{state_channel};
  if (!target_channel.empty()) c.push_back(target_channel);
  return c;
}
}  // namespace

UdpmTransport::UdpmTransport(const std::string& url, const std::string& state_channel,
                             const std::string& target_channel, const std::atomic<bool>* stop,
                             const std::string& command_channel)
    : bus_(url, ControllerChannels(state_channel, target_channel), false, kMaxBytes,
           lvi::transport::UdpmBus::kControlRecvBufBytes, command_channel),
      stop_(stop) {}

int UdpmTransport::Publish(const std::string& channel, const uint8_t* data, int len) {
  return bus_.Publish(channel, data, len);
}

RxResult UdpmTransport::Receive(int64_t until_ns, StateSink& sink) {
  lvi::transport::Message m;
  const RxResult r = bus_.Receive(until_ns, stop_, m);
  if (r != RxResult::kMessage) return r;  // kBudgetSpent: more may be queued (a drain calls again)
  if (m.channel == 1) {
    sink.OnTargetBytes(m.data, m.len);  // the target channel (subscribed second)
  } else {
    sink.OnStateBytes(m.data, m.len, m.arrival_ns, {m.kernel_arrival_ns, m.woken});
  }
  return RxResult::kMessage;
}

}  // namespace lvi::control
