#include "common/transport/udpm_bus.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>
#include <linux/sock_diag.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "common/clock/clock.h"

namespace lvi::transport {
namespace {

constexpr uint32_t kMagicShort = 0x4c433032;     // "LC02": LCM's unfragmented message
constexpr uint32_t kMagicFragment = 0x4c433033;  // "LC03": a fragment (refused)
constexpr int kHeaderBytes = 8;                  // magic, sequence number

bool ParseInt(const std::string& s, int64_t lo, int64_t hi, int64_t& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || end == nullptr || *end != '\0' || v < lo || v > hi) return false;
  out = v;
  return true;
}

std::string Errno(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

// The interface carrying `local` (an IPv4 address of this host), or "" if none.
std::string InterfaceOf(in_addr local) {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return "";
  std::string name;
  for (const ifaddrs* a = list; a != nullptr; a = a->ifa_next) {
    if (a->ifa_addr == nullptr || a->ifa_addr->sa_family != AF_INET) continue;
    if (reinterpret_cast<const sockaddr_in*>(a->ifa_addr)->sin_addr.s_addr == local.s_addr) {
      name = a->ifa_name;
      break;
    }
  }
  freeifaddrs(list);
  return name;
}

// The interface of the kernel's route to group:port: the one that carries a connected UDP
// probe's source address (the route's interface when it has an address of its own).
std::string RouteInterface(uint32_t group, uint16_t port, std::string& why) {
  const int probe = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (probe < 0) {
    why = Errno("socket");
    return "";
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = group;
  to.sin_port = port;
  sockaddr_in local{};
  socklen_t len = sizeof local;
  std::string name;
  if (connect(probe, reinterpret_cast<const sockaddr*>(&to), sizeof to) != 0) {
    why = Errno("no route to the group");
  } else if (getsockname(probe, reinterpret_cast<sockaddr*>(&local), &len) != 0) {
    why = Errno("getsockname");
  } else {
    name = InterfaceOf(local.sin_addr);
    if (name.empty()) why = "no interface carries the route's source address";
  }
  close(probe);
  return name;
}

}  // namespace

std::string EffectiveUrl(const std::string& url) {
  if (!url.empty()) return url;
  const char* env = std::getenv("LCM_DEFAULT_URL");
  return env != nullptr && *env != '\0' ? std::string(env) : std::string(kDefaultUdpmUrl);
}

bool IsUdpmUrl(const std::string& url) { return EffectiveUrl(url).rfind("udpm://", 0) == 0; }

bool IsSplitUrl(const std::string& url) {
  UdpmUrl u;
  return ParseUdpmUrl(EffectiveUrl(url), u).empty() && u.split;
}

std::string SplitNeedsUdpm(const std::string& url) {
  return "the URL '" + EffectiveUrl(url) + "' says split=1 (one port per direction), which only the udpm transport reads: drop --transport lcm or the split option";
}

std::string ParseUdpmUrl(const std::string& url, UdpmUrl& out) {
  const std::string prefix = "udpm://";
  if (url.compare(0, prefix.size(), prefix) != 0) return "not a udpm:// URL: '" + url + "'";
  std::string rest = url.substr(prefix.size()), query;
  const size_t q = rest.find('?');
  if (q != std::string::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  const size_t colon = rest.find(':');
  out.group = colon == std::string::npos ? rest : rest.substr(0, colon);
  if (out.group.empty()) out.group = UdpmUrl{}.group;
  int64_t v = 0;
  if (colon != std::string::npos) {
    if (!ParseInt(rest.substr(colon + 1), 1, 65535, v)) return "bad port in '" + url + "'";
    out.port = static_cast<int>(v);
  }
  size_t pos = 0;
  while (pos < query.size()) {
    size_t amp = query.find('&', pos);
    if (amp == std::string::npos) amp = query.size();
    const std::string kv = query.substr(pos, amp - pos);
    pos = amp + 1;
    if (kv.empty()) continue;
    const size_t eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    if (key == "ttl") {
      if (!ParseInt(value, 0, 255, v)) return "bad ttl '" + value + "' in '" + url + "' (0-255)";
      out.ttl = static_cast<int>(v);
    } else if (key == "recv_buf_size") {
      if (!ParseInt(value, 1, int64_t{1} << 31, v)) return "bad recv_buf_size '" + value + "' in '" + url + "'";
      out.recv_buf_size = v;
    } else if (key == "split") {
      if (!ParseInt(value, 0, 1, v)) return "bad split '" + value + "' in '" + url + "' (0 or 1)";
      out.split = v == 1;
    } else {
      return "URL option '" + key + "' is not supported by this udpm transport (ttl, recv_buf_size, split; --transport lcm for others): '" + url + "'";
    }
  }
  if (out.split && out.port == 65535) return "split=1 needs PORT+1 for the commands: port 65535 in '" + url + "'";
  return "";
}

UdpmBus::UdpmBus(const std::string& url_in, std::vector<std::string> channels, bool all_channels,
                 int max_datagram_bytes, int64_t default_recv_buf_bytes,
                 const std::string& command_channel)
    : channels_(std::move(channels)), all_channels_(all_channels) {
  const std::string url = EffectiveUrl(url_in);
  const std::string bad = ParseUdpmUrl(url, url_);
  if (!bad.empty()) throw std::runtime_error(bad);
  for (const std::string& c : channels_) {
    if (c.empty() || c.size() > static_cast<size_t>(kMaxChannelBytes)) {
      throw std::runtime_error("udpm: bad channel name '" + c + "'");
    }
  }
  if (max_datagram_bytes < kHeaderBytes + 2 || max_datagram_bytes > kMaxDatagramBytes) {
    throw std::invalid_argument("udpm: max_datagram_bytes out of range");
  }
  in_addr group{};
  if (inet_pton(AF_INET, url_.group.c_str(), &group) != 1 || !IN_MULTICAST(ntohl(group.s_addr))) {
    throw std::runtime_error("udpm: '" + url_.group + "' is not an IPv4 multicast group ('" + url + "')");
  }
  group_ = group.s_addr;
  port_ = htons(static_cast<uint16_t>(url_.port));
  if (url_.split) command_channel_ = command_channel;
  command_port_ = command_channel_.empty() ? port_ : htons(static_cast<uint16_t>(url_.port + 1));
  if (url_.ttl == 0) {
    ifname_ = "lo";  // ttl=0: this host only (see the header on LCM peers and the route)
  } else {
    std::string why;
    ifname_ = RouteInterface(group_, port_, why);
    if (ifname_.empty()) throw std::runtime_error("udpm: cannot find the interface of " + url_.group + ": " + why);
  }
  const int ifindex = static_cast<int>(if_nametoindex(ifname_.c_str()));
  if (ifindex == 0) throw std::runtime_error(Errno(("udpm: interface " + ifname_).c_str()));

  rx_.assign(static_cast<size_t>(max_datagram_bytes), 0);
  header_.assign(static_cast<size_t>(kHeaderBytes + kMaxChannelBytes + 1), 0);
  auto fail = [&](const std::string& what) {
    const std::string e = Errno(what.c_str());
    CloseAll();
    throw std::runtime_error("udpm: cannot open '" + url + "' on " + ifname_ + " (" + e + ")");
  };
  // The ports this bus reads: PORT for any channel but the command channel, PORT+1 for that one.
  bool reads_base = all_channels_ || command_port_ == port_, reads_command = all_channels_;
  for (const std::string& c : channels_) {
    (c == command_channel_ ? reads_command : reads_base) = true;
  }
  if (!reads_base && !reads_command) reads_base = true;  // nothing subscribed: PORT, as before
  const int64_t want_bytes = url_.recv_buf_size > 0 ? url_.recv_buf_size : default_recv_buf_bytes;
  if (reads_base) {
    rx_ports_[n_rx_] = port_;
    rx_fds_[n_rx_] = OpenRx(port_, ifindex, want_bytes);
    if (rx_fds_[n_rx_++] < 0) fail("receive socket");
  }
  if (reads_command && command_port_ != port_) {
    rx_ports_[n_rx_] = command_port_;
    rx_fds_[n_rx_] = OpenRx(command_port_, ifindex, want_bytes);
    if (rx_fds_[n_rx_++] < 0) fail("receive socket");
  }
  int granted = 0;
  socklen_t glen = sizeof granted;
  if (getsockopt(rx_fds_[0], SOL_SOCKET, SO_RCVBUF, &granted, &glen) == 0) recv_buf_granted_ = granted / 2;
  tx_fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (tx_fd_ < 0) fail("socket");
  const unsigned char ttl = static_cast<unsigned char>(url_.ttl), loop = 1;
  ip_mreqn out_if{};
  out_if.imr_ifindex = ifindex;
  if (setsockopt(tx_fd_, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0) fail("IP_MULTICAST_TTL");
  if (setsockopt(tx_fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0) fail("IP_MULTICAST_LOOP");
  if (setsockopt(tx_fd_, IPPROTO_IP, IP_MULTICAST_IF, &out_if, sizeof out_if) != 0) fail("IP_MULTICAST_IF");
}

int UdpmBus::OpenRx(uint16_t port, int ifindex, int64_t want_bytes) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  const int one = 1, zero = 0;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = group_;  // the group, not INADDR_ANY: no unicast to the port
  addr.sin_port = port;
  ip_mreqn mreq{};
  mreq.imr_multiaddr.s_addr = group_;
  mreq.imr_ifindex = ifindex;
  bool ok = setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) == 0;
  if (ok && want_bytes > 0) {
    // SO_RCVBUFFORCE (CAP_NET_ADMIN) may exceed net.core.rmem_max; else SO_RCVBUF, capped there.
    const int want = static_cast<int>(want_bytes);
    ok = setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) == 0 ||
         setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &want, sizeof want) == 0;
  }
  // The kernel's receive time of every datagram (Message::kernel_arrival_ns); not fatal.
  if (ok) (void)setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
  ok = ok && bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0 &&
       setsockopt(fd, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof zero) == 0 &&
       setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) == 0;
  if (ok) return fd;
  const int e = errno;
  close(fd);
  errno = e;
  return -1;
}

void UdpmBus::CloseAll() {
  for (int& fd : rx_fds_) {
    if (fd >= 0) close(fd);
    fd = -1;
  }
  if (tx_fd_ >= 0) close(tx_fd_);
  tx_fd_ = -1;
}

UdpmBus::~UdpmBus() { CloseAll(); }

std::vector<int> UdpmBus::bound_ports() const {
  std::vector<int> p;
  for (int i = 0; i < n_rx_; ++i) p.push_back(ntohs(rx_ports_[i]));
  return p;
}

int UdpmBus::Publish(const std::string& channel, const uint8_t* data, int len) {
  if (channel.empty() || channel.size() > static_cast<size_t>(kMaxChannelBytes) || len < 0 ||
      len > kMaxDatagramBytes - kHeaderBytes - kMaxChannelBytes - 1 - 28) {
    return -1;
  }
  const uint32_t magic = htonl(kMagicShort), seq = htonl(seqno_++);
  std::memcpy(header_.data(), &magic, 4);
  std::memcpy(header_.data() + 4, &seq, 4);
  std::memcpy(header_.data() + kHeaderBytes, channel.c_str(), channel.size() + 1);
  iovec iov[2];
  iov[0].iov_base = header_.data();
  iov[0].iov_len = kHeaderBytes + channel.size() + 1;
  iov[1].iov_base = const_cast<uint8_t*>(data);
  iov[1].iov_len = static_cast<size_t>(len);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = group_;
  to.sin_port = !command_channel_.empty() && channel == command_channel_ ? command_port_ : port_;
  msghdr m{};
  m.msg_name = &to;
  m.msg_namelen = sizeof to;
  m.msg_iov = iov;
  m.msg_iovlen = 2;
  return sendmsg(tx_fd_, &m, MSG_DONTWAIT) == static_cast<ssize_t>(iov[0].iov_len + iov[1].iov_len) ? 0 : -1;
}

int UdpmBus::Classify(size_t n, msghdr* m, Message& out) {
  const int flags = m->msg_flags;
  if ((flags & MSG_TRUNC) != 0) {
    ++rx_counters_.truncated;
    return 0;
  }
  if (n < static_cast<size_t>(kHeaderBytes) + 2) {
    ++rx_counters_.malformed;
    return 0;
  }
  uint32_t magic = 0;
  std::memcpy(&magic, rx_.data(), 4);
  magic = ntohl(magic);
  if (magic == kMagicFragment) {
    ++rx_counters_.fragments;
    return 0;
  }
  if (magic != kMagicShort) {
    ++rx_counters_.malformed;
    return 0;
  }
  const char* name = reinterpret_cast<const char*>(rx_.data() + kHeaderBytes);
  const size_t room = n - kHeaderBytes;
  const size_t max_name = room < static_cast<size_t>(kMaxChannelBytes) + 1 ? room : kMaxChannelBytes + 1;
  const void* nul = std::memchr(name, '\0', max_name);
  if (nul == nullptr) {
    ++rx_counters_.malformed;
    return 0;
  }
  const size_t name_len = static_cast<const char*>(nul) - name;
  int index = -1;
  if (!all_channels_) {
    for (size_t i = 0; i < channels_.size() && index < 0; ++i) {
      if (channels_[i].size() == name_len && std::memcmp(channels_[i].data(), name, name_len) == 0) {
        index = static_cast<int>(i);
      }
    }
    if (index < 0) {
      ++rx_counters_.other_channel;
      return 0;
    }
  }
  const size_t off = kHeaderBytes + name_len + 1;
  out.channel = index;
  out.channel_name = name;
  out.data = rx_.data() + off;
  out.len = static_cast<int>(n - off);
  out.arrival_ns = clock::MonotonicNs();
  out.kernel_arrival_ns = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(m); c != nullptr; c = CMSG_NXTHDR(m, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      const int64_t rt = static_cast<int64_t>(ts.tv_sec) * clock::kNsPerS + ts.tv_nsec;
      // The clocks' offset from a realtime reading bracketed by two monotonic ones (a preemption
      // between them would be an error of its length: the tightest of three tries).
      int64_t best_gap = INT64_MAX, offset = 0;
      for (int k = 0; k < 3 && best_gap > 1000; ++k) {
        const int64_t m0 = clock::MonotonicNs();
        const int64_t rt_now = clock::ReadNs(CLOCK_REALTIME);
        const int64_t m1 = clock::MonotonicNs();
        if (m1 - m0 < best_gap) {
          best_gap = m1 - m0;
          offset = rt_now - (m0 + (m1 - m0) / 2);
        }
      }
      const int64_t mono = rt - offset;
      out.kernel_arrival_ns = mono <= out.arrival_ns ? mono : out.arrival_ns;
    }
  }
  ++rx_counters_.delivered;
  return 1;
}

const char* ToString(RxResult r) {
  switch (r) {
    case RxResult::kError: return "error";
    case RxResult::kNothing: return "nothing";
    case RxResult::kMessage: return "message";
    case RxResult::kBudgetSpent: return "budget_spent";
  }
  return "unknown";
}

namespace {

// The kernel's receive time (SO_TIMESTAMPNS, CLOCK_REALTIME ns) of the datagram at the head of
// fd's queue, peeked (not read); INT64_MAX when nothing is queued, INT64_MAX - 1 when it has no
// stamp (read after any stamped one).
int64_t PeekKernelStampNs(int fd) {
  alignas(8) uint8_t control[64];
  msghdr m{};
  m.msg_control = control;
  m.msg_controllen = sizeof control;
  if (recvmsg(fd, &m, MSG_PEEK | MSG_DONTWAIT) < 0) return INT64_MAX;
  for (cmsghdr* c = CMSG_FIRSTHDR(&m); c != nullptr; c = CMSG_NXTHDR(&m, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      return static_cast<int64_t>(ts.tv_sec) * clock::kNsPerS + ts.tv_nsec;
    }
  }
  return INT64_MAX - 1;
}

}  // namespace

void UdpmBus::RefreshDrops() const {
  int64_t dropped = 0;
  for (int i = 0; i < n_rx_; ++i) {
    uint32_t mem[SK_MEMINFO_VARS] = {};
    socklen_t len = sizeof mem;
    if (getsockopt(rx_fds_[i], SOL_SOCKET, SO_MEMINFO, mem, &len) == 0 && len > SK_MEMINFO_DROPS * sizeof mem[0]) {
      dropped += mem[SK_MEMINFO_DROPS];
    }
  }
  rx_counters_.kernel_dropped = dropped;
}

int UdpmBus::FirstToRead() {
  if (n_rx_ < 2) return 0;
  const int64_t t0 = PeekKernelStampNs(rx_fds_[0]), t1 = PeekKernelStampNs(rx_fds_[1]);
  if (t0 == t1) return next_rx_;  // both empty, or neither stamped: round robin
  return t0 < t1 ? 0 : 1;
}

int64_t SpinWaitUntilNs(int64_t now, int64_t until_ns, int64_t spin_from_ns, int64_t spin_until_ns) {
  if (spin_from_ns >= spin_until_ns || now >= spin_until_ns) return until_ns;
  if (now >= spin_from_ns) return now;
  return std::min(until_ns, spin_from_ns);
}

RxResult UdpmBus::Receive(int64_t until_ns, const std::atomic<bool>* stop, Message& out) {
  int skipped = 0;
  bool woken = false;  // the last wait was a ppoll that a datagram ended (Message::woken)
  for (;;) {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) return RxResult::kNothing;
    bool read_one = false;
    const int first = FirstToRead();
    for (int k = 0; k < n_rx_ && !read_one; ++k) {
      const int i = (first + k) % n_rx_;
      iovec iov{rx_.data(), rx_.size()};
      msghdr m{};
      m.msg_iov = &iov;
      m.msg_iovlen = 1;
      m.msg_control = control_;
      m.msg_controllen = sizeof control_;
      const ssize_t n = recvmsg(rx_fds_[i], &m, MSG_DONTWAIT);
      if (n >= 0) {
        read_one = true;
        next_rx_ = (i + 1) % n_rx_;
        ++rx_counters_.datagrams;
        if (Classify(static_cast<size_t>(n), &m, out) == 1) {
          out.woken = woken;
          return RxResult::kMessage;
        }
        continue;
      }
      if (errno == EINTR) return RxResult::kNothing;
      if (errno != EAGAIN && errno != EWOULDBLOCK) return RxResult::kError;
    }
    if (read_one) {
      // Not ours: the deadline still holds (a flood cannot keep the caller here).
      if (++skipped >= kSkipBudget && clock::MonotonicNs() >= until_ns) return RxResult::kBudgetSpent;
      continue;
    }
    const int64_t now = clock::MonotonicNs();
    if (until_ns - now <= 0) return RxResult::kNothing;
    const int64_t wait_until = SpinWaitUntilNs(now, until_ns, spin_from_ns_, spin_until_ns_);
    if (wait_until <= now) {  // spinning: poll again, no sleep (stop checked above)
      woken = false;
      continue;
    }
    pollfd pfd[2] = {};
    for (int i = 0; i < n_rx_; ++i) {
      pfd[i].fd = rx_fds_[i];
      pfd[i].events = POLLIN;
    }
    const timespec ts = clock::ToTimespec(wait_until - now);
    const int r = ppoll(pfd, static_cast<nfds_t>(n_rx_), &ts, nullptr);
    if (r < 0) return errno == EINTR ? RxResult::kNothing : RxResult::kError;
    woken = r > 0;
    if (r == 0 && wait_until >= until_ns) return RxResult::kNothing;  // else: the window opened
  }
}

}  // namespace lvi::transport
