// lvi_fault wire-attack --attack KIND[,KIND...] [--channel CH] [--duration S] [--rate HZ]
//                       [--to ADDR] [--names N] [--claimed-bytes B]
//   Raw UDP datagrams in LCM's wire format, sent by a stranger without the key (no LCM library:
//   the bytes are written by hand), to the LCM group of --lcm-url, or with --to ADDR as unicast
//   to ADDR on the URL's port (an attacker on the LAN). Kinds (docs/SECURITY.md, "Transport-level
//   defences"), sent in turn at --rate datagrams per second in total for --duration s:
//     fragments  pairs of LC03 fragments (fragment 0 and the last one) of a message that claims
//                --claimed-bytes (default 200 MB) on --channel: LCM reassembles them into one
//                message and a reader that hashes before it checks the length stalls.
//     big        65 000-byte LC02 messages of random bytes on --channel.
//     junk       100-byte LC02 messages of random bytes on --channel.
//     names      small LC02 messages on --names distinct channel names (LCM keeps state for
//                each name it sees), then again from the first.
//   Prints {"wire_attack": {"sent": {kind: n}, "errors": n, "seconds": s}} on stdout.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/clock/clock.h"
#include "common/transport/udpm_bus.h"
#include "tools/fault/fault_common.h"

namespace lvi::tools::fault {
namespace {

struct WireAttackOptions {
  std::string attacks = "fragments";
  std::string channel;
  double duration_s = 2.0;
  double rate_hz = 1000.0;
  std::string to;  // unicast address; empty: the group
  int64_t names = 100000;
  int64_t claimed_bytes = 200 * 1000 * 1000;
  uint64_t seed = 1;
};

void Put32(std::vector<uint8_t>& b, uint32_t v) {
  const uint32_t n = htonl(v);
  const auto* p = reinterpret_cast<const uint8_t*>(&n);
  b.insert(b.end(), p, p + 4);
}
void Put16(std::vector<uint8_t>& b, uint16_t v) {
  const uint16_t n = htons(v);
  const auto* p = reinterpret_cast<const uint8_t*>(&n);
  b.insert(b.end(), p, p + 2);
}

// LC02: magic, seq, channel, NUL, payload.
std::vector<uint8_t> Short(uint32_t seq, const std::string& channel, size_t payload, std::mt19937_64& rng) {
  std::vector<uint8_t> b;
  Put32(b, 0x4c433032);
  Put32(b, seq);
  b.insert(b.end(), channel.begin(), channel.end());
  b.push_back(0);
  for (size_t i = 0; i < payload; ++i) b.push_back(static_cast<uint8_t>(rng()));
  return b;
}

// LC03: magic, seq, msg_size, fragment_offset, fragment_no, fragments_in_msg; fragment 0 then
// carries the channel name and its NUL before the data.
std::vector<uint8_t> Fragment(uint32_t seq, uint32_t msg_size, uint32_t offset, uint16_t no,
                              uint16_t count, const std::string* channel, size_t data) {
  std::vector<uint8_t> b;
  Put32(b, 0x4c433033);
  Put32(b, seq);
  Put32(b, msg_size);
  Put32(b, offset);
  Put16(b, no);
  Put16(b, count);
  if (channel != nullptr) {
    b.insert(b.end(), channel->begin(), channel->end());
    b.push_back(0);
  }
  b.insert(b.end(), data, 0x5a);
  return b;
}

int RunWireAttack(const WireAttackOptions& o, const CommonOptions& c) {
  transport::UdpmUrl u;
  const std::string why = transport::ParseUdpmUrl(transport::EffectiveUrl(c.url), u);
  if (!why.empty()) throw std::runtime_error(why);
  std::vector<std::string> kinds;
  {
    std::stringstream ss(o.attacks);
    for (std::string k; std::getline(ss, k, ',');) {
      if (k != "fragments" && k != "big" && k != "junk" && k != "names") {
        throw std::runtime_error("--attack: unknown kind '" + k + "' (fragments, big, junk, names)");
      }
      kinds.push_back(k);
    }
  }
  if (kinds.empty()) throw std::runtime_error("--attack: no kind given");
  if (o.claimed_bytes < 2000 || o.claimed_bytes > (int64_t{1} << 28)) {
    throw std::runtime_error("--claimed-bytes: expected 2000 .. 268435456");
  }
  const std::string channel = o.channel.empty() ? c.cmd_ch : o.channel;
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<uint16_t>(u.port));
  const std::string dest = o.to.empty() ? u.group : o.to;
  if (inet_pton(AF_INET, dest.c_str(), &to.sin_addr) != 1) throw std::runtime_error("bad address '" + dest + "'");
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  const unsigned char ttl = static_cast<unsigned char>(u.ttl), loop = 1;
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop);
  const int sndbuf = 4 << 20;
  setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);

  std::mt19937_64 rng(o.seed);
  std::map<std::string, int64_t> sent;
  int64_t errors = 0, name_i = 0;
  uint32_t seq = 0x40000000;
  auto send = [&](const std::vector<uint8_t>& b) {
    if (sendto(fd, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) !=
        static_cast<ssize_t>(b.size())) {
      ++errors;
      return false;
    }
    return true;
  };
  const int64_t period_ns = static_cast<int64_t>(1e9 / (o.rate_hz > 0 ? o.rate_hz : 1.0));
  const int64_t t0 = clock::MonotonicNs(), end = t0 + static_cast<int64_t>(o.duration_s * 1e9);
  int64_t next = t0;
  for (size_t turn = 0; !Stopped() && clock::MonotonicNs() < end; ++turn) {
    const std::string& k = kinds[turn % kinds.size()];
    if (k == "fragments") {
      const auto size = static_cast<uint32_t>(o.claimed_bytes);
      const size_t piece = 64;
      // Fragment 0 at offset 0 and the last one at the end: LCM completes the message when it
      // has as many fragments as fragments_in_msg says (2).
      const bool a = send(Fragment(seq, size, 0, 0, 2, &channel, piece));
      const bool b = send(Fragment(seq, size, size - static_cast<uint32_t>(piece), 1, 2, nullptr, piece));
      if (a && b) ++sent[k];
      ++seq;
    } else if (k == "big") {
      if (send(Short(seq++, channel, 65000, rng))) ++sent[k];
    } else if (k == "junk") {
      if (send(Short(seq++, channel, 100, rng))) ++sent[k];
    } else {
      const std::string name = "LVI_JUNK_" + std::to_string(name_i);
      name_i = (name_i + 1) % o.names;
      if (send(Short(seq++, name, 16, rng))) ++sent[k];
    }
    next += period_ns;
    const int64_t now = clock::MonotonicNs();
    if (next > now) clock::SleepUntilNs(next);
    else if (now - next > 100 * period_ns) next = now;  // cannot keep up: no burst to catch up
  }
  close(fd);
  nlohmann::json j;
  j["sent"] = sent;
  j["errors"] = errors;
  j["seconds"] = 1e-9 * static_cast<double>(clock::MonotonicNs() - t0);
  j["to"] = dest;
  j["channel"] = channel;
  std::cout << nlohmann::json{{"wire_attack", j}}.dump() << std::endl;
  return 0;
}

}  // namespace

Subcommand AddWireAttack(CLI::App& app, CommonOptions& c) {
  auto o = std::make_shared<WireAttackOptions>();
  CLI::App* s = app.add_subcommand(
      "wire-attack", "raw LCM datagrams without the key: fragment pairs, 65 KB and small junk, many channel names");
  AddCommonOptions(s, c, true);
  s->add_option("--attack", o->attacks, "comma-separated: fragments, big, junk, names")->capture_default_str();
  s->add_option("--channel", o->channel, "target channel (default: the command channel)");
  s->add_option("--duration", o->duration_s, "s")->check(CLI::PositiveNumber)->capture_default_str();
  s->add_option("--rate", o->rate_hz, "datagrams (fragment pairs) per second")->check(CLI::PositiveNumber)->capture_default_str();
  s->add_option("--to", o->to, "unicast to this IPv4 address on the URL's port instead of the group");
  s->add_option("--names", o->names, "names: distinct channel names")->check(CLI::PositiveNumber)->capture_default_str();
  s->add_option("--claimed-bytes", o->claimed_bytes, "fragments: the claimed message size")->capture_default_str();
  s->add_option("--seed", o->seed, "random seed")->capture_default_str();
  return {s, [&c, o] { return RunWireAttack(*o, c); }};
}

}  // namespace lvi::tools::fault
