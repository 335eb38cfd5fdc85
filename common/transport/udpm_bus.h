#pragma once
// UdpmBus: LCM's UDP multicast wire format on one socket that the caller's own thread reads.
// The one udpm transport of lvi_controller, lvi_plant and lvi_logger (docs/SECURITY.md,
// "Transport-level defences"); the LCM library stays the fallback for memq:// and other URLs
// (--transport lcm).
//
// Wire format (LCM's, so lcm-spy, lcm-logger and every LCM udpm peer interoperate):
//   "LC02" short message: magic (4, big-endian 0x4c433032), sequence number (4), channel name,
//   NUL, payload; one datagram. Sent for every message (ours are < 2 KB).
//   "LC03" fragment of a message too long for one datagram: never ours. REFUSED and counted
//   (fragments): no reassembly buffer, so no claimed length (LCM allows 256 MB) costs memory
//   or time.
//
// What it does not keep: no receive thread, no notify pipe, no state per channel name (the
// subscribed names are fixed at construction; a datagram of any other name is read, counted
// in other_channel and dropped), so memory is constant under any traffic.
//
// Where it listens: each receive socket (one; two for an all-channels bus under split=1, below)
// is bound to GROUP:PORT (not INADDR_ANY): a unicast datagram to
// any of the host's addresses on PORT is never delivered to it. It joins GROUP on exactly one
// interface, with IP_MULTICAST_ALL off (Linux delivers a group's datagrams arriving on ANY
// interface to every socket bound to the group otherwise):
//   ttl=0   the loopback interface `lo`; sends go out on `lo` with TTL 0. An LCM library peer
//           (lcm-spy, lcm-logger, --transport lcm) sends on the interface of the multicast
//           route, so it is heard only when that route is `lo` (LCM's own advice for one host:
//           `ip route add 224.0.0.0/4 dev lo`; tools/netns.sh sets it in every namespace).
//   ttl>=1  the interface the kernel's multicast route to GROUP goes out on (`ip route get
//           GROUP`), found as the interface that holds the source address the kernel picks
//           for GROUP (a connected probe socket): the route's interface needs an address.
//           Sends use it too.
//           Datagrams for GROUP arriving on any other interface are not delivered.
//
// URL: udpm://GROUP:PORT?opt=value&... with LCM's udpm options: ttl (0-255), recv_buf_size
// (bytes, SO_RCVBUF; the kernel caps it at net.core.rmem_max: the granted size is
// recv_buf_granted()), and one of ours, split (0 or 1, default 0). Any other option, or a bad
// value, is refused (std::runtime_error, one line): nothing is silently ignored.
//
// split=1: one port per direction. The command channel (the constructor's command_channel) is
// sent to and read on PORT+1; every other channel (states, statuses, targets, ...) stays on PORT.
// Each bus binds a receive socket only on the ports of the channels it reads (the plant PORT+1,
// the controller PORT, an all-channels bus such as lvi_logger's both), so the kernel never queues
// a datagram to a socket that would only drop it: the plant no longer gets its own states back,
// the controller no longer its own commands, and neither sender's sendmsg pays for those copies
// (on one host the receivers' queueing runs inside the sender's sendmsg). One copy remains: the
// statuses stay on PORT with the states (a one-port viewer shows both), so the controller still
// reads its own statuses back (sent after the command, off the state -> command path). The LCM wire format is
// unchanged; the trade: an LCM library peer (lcm-spy, lcm-logger, --transport lcm, the Python
// view) opens one port, so with the base URL it sees every channel but the commands, which it
// sees on udpm://GROUP:PORT+1. Every process of a run must agree on split (split=0, the default,
// is one port for everything, as LCM itself does). The LCM library ignores the option with a
// warning ("unknown provider argument split").
//
// Heap-free after construction: Publish and Receive never allocate.

#include <sys/socket.h>

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace lvi::transport {

inline constexpr const char* kDefaultUdpmUrl = "udpm://239.255.76.67:7667?ttl=0";

struct UdpmUrl {
  std::string group = "239.255.76.67";
  int port = 7667;
  int ttl = 0;
  int64_t recv_buf_size = 0;  // 0: the kernel's default
  bool split = false;         // split=1: the command channel on port + 1 (above)
};

// url, or "" -> $LCM_DEFAULT_URL, else kDefaultUdpmUrl (LCM's rule).
std::string EffectiveUrl(const std::string& url);
// True when url (after EffectiveUrl) starts with "udpm://".
bool IsUdpmUrl(const std::string& url);
// True when url (after EffectiveUrl) is a udpm:// URL that parses and says split=1: only this
// transport reads it (the LCM library would open PORT alone and miss the commands).
bool IsSplitUrl(const std::string& url);
// One line for a process asked to open a split=1 URL with the LCM library (--transport lcm).
std::string SplitNeedsUdpm(const std::string& url);
// Parses a udpm:// URL. Returns "" on success, else a one-line reason (unknown option, bad
// port, ttl or buffer size, not udpm://).
std::string ParseUdpmUrl(const std::string& url, UdpmUrl& out);

// What Receive read and did not deliver, by reason.
struct RxCounters {
  int64_t datagrams = 0;      // every datagram read from the socket
  int64_t delivered = 0;      // LC02 on a subscribed channel, handed to the caller
  int64_t other_channel = 0;  // LC02 on a channel not subscribed
  int64_t fragments = 0;      // LC03: refused, never reassembled
  int64_t truncated = 0;      // longer than kMaxDatagramBytes (MSG_TRUNC): malformed
  int64_t malformed = 0;      // too short, unknown magic, channel name without NUL or too long
  // Datagrams the kernel dropped on the bus's receive sockets (a full buffer: the sockets'
  // SO_MEMINFO drop counts, read by counters()): never read, so in none of the above. A reader
  // that drains on a timer (lvi_logger --poll-us) loses nothing without counting it here.
  int64_t kernel_dropped = 0;
};

// How a Receive call ended (UdpmBus::Receive, and every control::NodeTransport::Receive).
enum class RxResult : int {
  kError = -1,       // a socket or transport error
  kNothing = 0,      // the deadline passed, the stop flag was raised or a signal came: nothing
  kMessage = 1,      // a message on a subscribed channel was delivered
  kBudgetSpent = 2,  // stopped past the deadline after kSkipBudget datagrams not for us: more may
                     // be queued, so a caller draining the socket calls again
};
const char* ToString(RxResult r);  // "error", "nothing", "message", "budget_spent"

// One delivered message: valid until the next Receive.
struct Message {
  int channel = -1;              // index into the subscribed list (-1 when subscribed to all)
  const char* channel_name = "";  // NUL-terminated, inside the receive buffer
  const uint8_t* data = nullptr;
  int len = 0;
  int64_t arrival_ns = 0;  // CLOCK_MONOTONIC, when Receive read it
  // When the kernel queued it on this socket (SO_TIMESTAMPNS, moved from CLOCK_REALTIME to
  // CLOCK_MONOTONIC at the read, ~0.1 us); 0 when the kernel gave none.
  int64_t kernel_arrival_ns = 0;
  // True when this Receive slept in ppoll and a datagram's arrival ended that sleep right before
  // it was read (the reader paid a wake-up); false when it was read by polling (the spin window)
  // or was already queued when Receive was called.
  bool woken = false;
};

// Where a receive with nothing queued at `now` waits, under the deadline until_ns and the spin
// window [spin_from_ns, spin_until_ns): `now` (poll again at once: spin) inside the window; the
// earlier of the deadline and the window's start before it opens; the deadline otherwise (after
// the window, or an empty one: spin_from_ns >= spin_until_ns). All absolute CLOCK_MONOTONIC ns.
int64_t SpinWaitUntilNs(int64_t now, int64_t until_ns, int64_t spin_from_ns, int64_t spin_until_ns);

class UdpmBus {
 public:
  static constexpr int kMaxDatagramBytes = 65536;  // the most a datagram can carry
  static constexpr int kMaxChannelBytes = 63;      // LCM's limit on a channel name
  // Skipped datagrams Receive may read past its deadline (a caller draining with until_ns = 0
  // still finds a state queued behind a few others; a flood costs at most this many reads).
  static constexpr int kSkipBudget = 16;
  // The receive buffer lvi_plant and lvi_controller ask for without recv_buf_size: 12 ms of a
  // 10 000/s flood of 65 KB datagrams (docs/SECURITY.md, "Transport-level defences").
  static constexpr int64_t kControlRecvBufBytes = 8 << 20;

  // Parses url, opens and binds the receive socket, joins the group, opens the send socket (a
  // socket bound to a multicast address cannot send). `channels`: the names delivered;
  // all_channels: deliver every LC02 message (the logger), `channels` ignored.
  // max_datagram_bytes (<= kMaxDatagramBytes): the receive buffer; a longer datagram is read
  // only that far (the kernel copies no more), counted in `truncated` and dropped: the plant and
  // the controller use a few KB, so a 65 KB flood costs them a short copy per datagram.
  // default_recv_buf_bytes: the socket receive buffer when the URL has no recv_buf_size (0: the
  // kernel's default, about 208 KB, which three 65 KB datagrams fill: a flood of them on ANY
  // channel of the group then makes the kernel drop our own messages). Both are requested with
  // SO_RCVBUFFORCE when the process may (CAP_NET_ADMIN), else SO_RCVBUF, which the kernel caps
  // at net.core.rmem_max (recv_buf_granted() is what it gave).
  // command_channel: the channel carried on PORT+1 when the URL says split=1 (ignored otherwise;
  // "" with split=1: every channel on PORT). Sockets bound: PORT when the bus reads any other
  // channel (or all), PORT+1 when it reads command_channel (or all); at least one.
  // Throws std::runtime_error with one line on a bad URL or a socket/interface error.
  UdpmBus(const std::string& url, std::vector<std::string> channels, bool all_channels = false,
          int max_datagram_bytes = kMaxDatagramBytes, int64_t default_recv_buf_bytes = 0,
          const std::string& command_channel = "");
  ~UdpmBus();
  UdpmBus(const UdpmBus&) = delete;
  UdpmBus& operator=(const UdpmBus&) = delete;

  // Sends one LC02 datagram (to PORT+1 for the command channel under split=1, else PORT), never
  // blocking (MSG_DONTWAIT: a full send buffer is an error, not a wait). 0 on success, -1
  // (channel too long, payload too long for one datagram, send error).
  int Publish(const std::string& channel, const uint8_t* data, int len);

  // Reads until a message on a subscribed channel arrives (kMessage, `out` set, out.arrival_ns
  // taken right after the datagram was read), the absolute CLOCK_MONOTONIC time until_ns passes
  // or *stop becomes true (kNothing; both are checked between any two datagrams, so a flood of
  // other traffic cannot hold the caller past its deadline), a signal interrupts the wait
  // (kNothing), or a socket error (kError). until_ns <= now: only what is already queued.
  // kBudgetSpent when it stopped past the deadline after kSkipBudget datagrams not for us: more
  // may be queued, so a caller draining the socket (until_ns = 0) calls again within its own
  // time budget instead of leaving its messages behind a flood (a plant that stopped at the
  // budget fell ever further behind 20 replayed states per ms: its commands arrived steps late).
  // Never throws.
  RxResult Receive(int64_t until_ns, const std::atomic<bool>* stop, Message& out);

  // Inside the window [spin_from_ns, spin_until_ns) (absolute CLOCK_MONOTONIC), Receive polls
  // the socket without sleeping (recvmsg MSG_DONTWAIT in a loop) instead of waiting in ppoll:
  // nothing is asleep on the socket, so neither the sender's sendmsg nor this thread pays a
  // wake-up (lvi_controller --spin-us). Before the window it sleeps in ppoll until the window
  // opens (or a datagram comes), after it until the deadline: the CPU time spun is the window's
  // (SpinWaitUntilNs). An empty window (the default, 0 and 0): never spin. A SCHED_FIFO thread
  // that spun from the end of one tick to the next state starved the CPU's other tasks until
  // the kernel's fair server ran them for 50 ms at once (docs/dev/CONTROLLER-loop.md).
  void SpinWindow(int64_t spin_from_ns, int64_t spin_until_ns) {
    spin_from_ns_ = spin_from_ns;
    spin_until_ns_ = spin_until_ns;
  }

  int fd() const { return rx_fds_[0]; }  // the (first) receive socket
  // The UDP ports (host order) the bus has receive sockets on: one or, split, two.
  std::vector<int> bound_ports() const;
  // The receive counters; kernel_dropped read from the kernel at this call (a syscall per socket).
  const RxCounters& counters() const {
    RefreshDrops();
    return rx_counters_;
  }
  const UdpmUrl& url() const { return url_; }
  const std::string& interface_name() const { return ifname_; }
  int64_t recv_buf_granted() const { return recv_buf_granted_; }

 private:
  // The receive socket to read first: with two (split=1, all channels), the one whose queued
  // datagram the kernel received first (both heads' SO_TIMESTAMPNS, peeked), so that the bus
  // delivers in arrival order across the two ports (lvi_logger saw most commands before the
  // states they answered when it read the two sockets in turn); round robin on a tie. 0 with one.
  int FirstToRead();
  // rx_counters_.kernel_dropped from the kernel (getsockopt SO_MEMINFO of every receive socket).
  void RefreshDrops() const;
  // 1: out set; 0: not for us (counted). m: the recvmsg header (flags, ancillary data).
  int Classify(size_t n, msghdr* m, Message& out);
  // A receive socket bound to GROUP:port (network order), joined on ifindex; -1 with errno set.
  int OpenRx(uint16_t port, int ifindex, int64_t want_bytes);
  void CloseAll();

  int rx_fds_[2] = {-1, -1};  // receive: bound to GROUP:PORT and/or GROUP:PORT+1
  uint16_t rx_ports_[2] = {0, 0};  // network order
  int n_rx_ = 0;
  int next_rx_ = 0;  // the socket read first on a tie of FirstToRead (round robin)
  int tx_fd_ = -1;  // send
  UdpmUrl url_;
  std::string ifname_;
  int64_t recv_buf_granted_ = 0;
  std::vector<std::string> channels_;
  bool all_channels_ = false;
  uint32_t group_ = 0;  // network order
  uint16_t port_ = 0;   // network order
  uint16_t command_port_ = 0;  // network order: PORT+1 under split, else PORT
  std::string command_channel_;  // "" unless split
  uint32_t seqno_ = 0;
  mutable RxCounters rx_counters_;  // mutable: counters() refreshes kernel_dropped
  std::vector<uint8_t> rx_;      // kMaxDatagramBytes, sized once
  std::vector<uint8_t> header_;  // 8 + kMaxChannelBytes + 1, sized once
  alignas(8) uint8_t control_[64] = {};  // recvmsg's ancillary data (the SO_TIMESTAMPNS stamp)
  int64_t spin_from_ns_ = 0, spin_until_ns_ = 0;  // the spin window (SpinWindow)
};

}  // namespace lvi::transport
