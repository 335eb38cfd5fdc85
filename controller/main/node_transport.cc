#include "controller/main/node_transport.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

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
  sink_->OnStateBytes(rbuf->data, static_cast<int>(rbuf->data_size), lvi::clock::MonotonicNs());
}

int LcmTransport::Receive(int64_t until_ns, StateSink& sink) {
  const int64_t left = until_ns - lvi::clock::MonotonicNs();
  pollfd pfd{};
  pfd.fd = lcm_.getFileno();
  pfd.events = POLLIN;
  const timespec ts = lvi::clock::ToTimespec(left > 0 ? left : 0);
  const int r = ppoll(&pfd, 1, &ts, nullptr);
  if (r < 0) return errno == EINTR ? 0 : -1;
  if (r == 0) return 0;
  sink_ = &sink;
  delivered_ = 0;
  const int h = lcm_.handleTimeout(0);  // one message (the fd is readable)
  sink_ = nullptr;
  if (h < 0) return -1;
  return delivered_ > 0 ? 1 : 0;  // a message of another channel counts as nothing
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

int MailboxTransport::Receive(int64_t until_ns, StateSink& sink) {
  {
    std::unique_lock<std::mutex> lock(mu_);
    // steady_clock is CLOCK_MONOTONIC on Linux (libstdc++).
    const std::chrono::steady_clock::time_point until{std::chrono::nanoseconds(until_ns)};
    if (!cv_.wait_until(lock, until, [this] { return count_ > 0; })) return 0;
    const Slot& s = ring_[static_cast<size_t>(head_)];
    out_.len = s.len;
    out_.arrival_ns = s.arrival_ns;
    std::memcpy(out_.data.data(), s.data.data(), static_cast<size_t>(s.len));
    head_ = (head_ + 1) % kSlots;
    --count_;
  }
  sink.OnStateBytes(out_.data.data(), out_.len, out_.arrival_ns);
  return 1;
}

int64_t MailboxTransport::overflowed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return overflowed_;
}

}  // namespace lvi::control

// ---- UdpmTransport -----------------------------------------------------------------------

namespace lvi::control {
namespace {

constexpr uint32_t kMagicShort = 0x4c433032;  // "LC02": LCM's unfragmented message
constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";

std::string EffectiveUrl(const std::string& url) {
  if (!url.empty()) return url;
  const char* env = std::getenv("LCM_DEFAULT_URL");
  return env != nullptr && *env != '\0' ? std::string(env) : std::string(kDefaultUrl);
}

struct UdpmUrl {
  std::string group;
  int port = 7667;
  int ttl = 0;
};

bool ParseUdpm(const std::string& url, UdpmUrl& out) {
  const std::string prefix = "udpm://";
  if (url.compare(0, prefix.size(), prefix) != 0) return false;
  std::string rest = url.substr(prefix.size());
  std::string query;
  const size_t q = rest.find('?');
  if (q != std::string::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  const size_t colon = rest.find(':');
  out.group = colon == std::string::npos ? rest : rest.substr(0, colon);
  if (out.group.empty()) out.group = "239.255.76.67";
  if (colon != std::string::npos) {
    char* end = nullptr;
    const long p = std::strtol(rest.c_str() + colon + 1, &end, 10);
    if (end == nullptr || *end != '\0' || p <= 0 || p > 65535) return false;
    out.port = static_cast<int>(p);
  }
  size_t pos = 0;
  while (pos < query.size()) {
    size_t amp = query.find('&', pos);
    if (amp == std::string::npos) amp = query.size();
    const std::string kv = query.substr(pos, amp - pos);
    if (kv.compare(0, 4, "ttl=") == 0) out.ttl = std::atoi(kv.c_str() + 4);
    else if (!kv.empty() && kv.compare(0, 8, "recv_buf") != 0) return false;  // an option we do not implement
    pos = amp + 1;
  }
  return true;
}

}  // namespace

bool UdpmTransport::Handles(const std::string& url) {
  UdpmUrl u;
  return ParseUdpm(EffectiveUrl(url), u);
}

UdpmTransport::UdpmTransport(const std::string& url_in, const std::string& state_channel,
                             const std::string& target_channel)
    : state_channel_(state_channel), target_channel_(target_channel) {
  const std::string url = EffectiveUrl(url_in);
  UdpmUrl u;
  if (!ParseUdpm(url, u)) throw std::runtime_error("not a udpm:// URL this transport handles: '" + url + "'");
  in_addr group{};
  if (inet_pton(AF_INET, u.group.c_str(), &group) != 1) throw std::runtime_error("bad multicast group in '" + url + "'");
  group_ = group.s_addr;
  port_ = htons(static_cast<uint16_t>(u.port));
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  const int one = 1;
  const unsigned char ttl = static_cast<unsigned char>(u.ttl), loop = 1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = port_;
  ip_mreq mreq{};
  mreq.imr_multiaddr = group;
  mreq.imr_interface.s_addr = htonl(INADDR_ANY);
  if (setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0 ||
      bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 ||
      setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0 ||
      setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0 ||
      setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) {
    const std::string why = std::strerror(errno);
    close(fd_);
    throw std::runtime_error("cannot open LCM with URL '" + url + "' (" + why + ")");
  }
}

UdpmTransport::~UdpmTransport() {
  if (fd_ >= 0) close(fd_);
}

int UdpmTransport::Publish(const std::string& channel, const uint8_t* data, int len) {
  if (channel.size() + 1 > header_.size() - 8 || len < 0) return -1;
  const uint32_t magic = htonl(kMagicShort), seq = htonl(seqno_++);
  std::memcpy(header_.data(), &magic, 4);
  std::memcpy(header_.data() + 4, &seq, 4);
  std::memcpy(header_.data() + 8, channel.c_str(), channel.size() + 1);
  iovec iov[2];
  iov[0].iov_base = header_.data();
  iov[0].iov_len = 8 + channel.size() + 1;
  iov[1].iov_base = const_cast<uint8_t*>(data);
  iov[1].iov_len = static_cast<size_t>(len);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = group_;
  to.sin_port = port_;
  msghdr m{};
  m.msg_name = &to;
  m.msg_namelen = sizeof to;
  m.msg_iov = iov;
  m.msg_iovlen = 2;
  return sendmsg(fd_, &m, 0) == static_cast<ssize_t>(iov[0].iov_len + iov[1].iov_len) ? 0 : -1;
}

int UdpmTransport::Receive(int64_t until_ns, StateSink& sink) {
  const size_t clen = state_channel_.size();
  for (;;) {
    const ssize_t n = recv(fd_, rx_.data(), rx_.size(), MSG_DONTWAIT);
    if (n >= 0) {
      // Our own commands and statuses come back too (multicast loop): any other channel, and a
      // fragmented message (LC03: never a state), is read and skipped.
      const auto len = static_cast<size_t>(n);
      uint32_t magic = 0;
      if (len < 8 + 1) continue;
      std::memcpy(&magic, rx_.data(), 4);
      if (ntohl(magic) != kMagicShort) continue;
      const size_t tlen = target_channel_.size();
      if (tlen > 0 && len >= 8 + tlen + 1 &&
          std::memcmp(rx_.data() + 8, target_channel_.c_str(), tlen + 1) == 0) {
        sink.OnTargetBytes(rx_.data() + 8 + tlen + 1, static_cast<int>(len - 8 - tlen - 1));
        return 1;
      }
      if (len < 8 + clen + 1 || std::memcmp(rx_.data() + 8, state_channel_.c_str(), clen + 1) != 0) continue;
      const size_t off = 8 + clen + 1;
      sink.OnStateBytes(rx_.data() + off, static_cast<int>(len - off), lvi::clock::MonotonicNs());
      return 1;
    }
    if (errno == EINTR) return 0;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return -1;
    const int64_t left = until_ns - lvi::clock::MonotonicNs();
    if (left <= 0) return 0;
    pollfd pfd{};
    pfd.fd = fd_;
    pfd.events = POLLIN;
    const timespec ts = lvi::clock::ToTimespec(left);
    const int r = ppoll(&pfd, 1, &ts, nullptr);
    if (r < 0) return errno == EINTR ? 0 : -1;
    if (r == 0) return 0;
  }
}

}  // namespace lvi::control
