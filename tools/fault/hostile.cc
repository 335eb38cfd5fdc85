#include "tools/fault/hostile.h"

#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_check.h"

namespace lvi::tools {
namespace {

using Bytes = std::vector<uint8_t>;

double Now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Genuine traffic seen on one channel: the first few messages (old) and the newest.
struct Captured {
  std::deque<Bytes> old;   // the first kKeep messages
  Bytes newest;
  int64_t count = 0;
  static constexpr size_t kKeep = 64;
  void Add(const void* data, int len) {
    Bytes b(static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + len);
    if (old.size() < kKeep) old.push_back(b);
    newest = std::move(b);
    ++count;
  }
};

struct Listener {
  Captured states, commands, statuses;
  std::string state_ch, command_ch, status_ch;
  bool capturing = true;
  void On(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    if (!capturing) return;
    const int len = static_cast<int>(rbuf->data_size);
    if (channel == state_ch && lvi::JointStateLayoutOk(rbuf->data, len)) states.Add(rbuf->data, len);
    if (channel == command_ch && lvi::JointCommandLayoutOk(rbuf->data, len)) {
      commands.Add(rbuf->data, len);
    }
    if (channel == status_ch && len > 8 + lvi::kMacFieldBytes) statuses.Add(rbuf->data, len);
  }
};

template <class Msg>
bool Decode(const Bytes& b, Msg& m) {
  try {
    return !b.empty() && m.decode(b.data(), 0, static_cast<int>(b.size())) == static_cast<int>(b.size());
  } catch (...) {
    return false;
  }
}

// Re-encodes m and puts back the MAC bytes of `orig` (a forgery: a changed message under a MAC
// that belonged to other bytes), or zeros when zero_mac (a keyless sender).
template <class Msg>
Bytes Forge(const Msg& m, const Bytes& orig, bool zero_mac) {
  Bytes b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  const size_t k = lvi::kMacFieldBytes;
  for (size_t i = 0; i < k && b.size() >= k; ++i) {
    b[b.size() - k + i] = zero_mac || orig.size() < k ? 0 : orig[orig.size() - k + i];
  }
  return b;
}

}  // namespace

int RunHostile(const HostileOptions& o) {
  if (!(o.rate_hz > 0.0 && o.rate_hz <= 100000.0)) {
    throw std::runtime_error("--rate: expected (0, 100000] messages/s");
  }
  if (!(o.duration_s > 0.0) || !(o.capture_s >= 0.0)) {
    throw std::runtime_error("--duration must be > 0 s and --capture >= 0 s");
  }
  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM with URL \"" + o.lcm_url + "\"");
  Listener L;
  L.state_ch = o.state_channel;
  L.command_ch = o.command_channel;
  L.status_ch = o.status_channel;
  for (const std::string* ch : {&o.state_channel, &o.command_channel, &o.status_channel}) {
    lcm.subscribe(*ch, &Listener::On, &L)->setQueueCapacity(100000);
  }
  const double t_capture_end = Now() + o.capture_s;
  while (Now() < t_capture_end) lcm.handleTimeout(10);
  L.capturing = false;

  std::mt19937_64 rng(o.seed);
  auto random_bytes = [&](size_t n) {
    Bytes b(n);
    for (auto& x : b) x = static_cast<uint8_t>(rng());
    return b;
  };
  const size_t cmd_size = L.commands.newest.empty() ? 8 + 6 * 8 + 4 + 6 * 8 + lvi::kMacFieldBytes
                                                    : L.commands.newest.size();

  const std::vector<std::string> kinds = o.flood_only
      ? std::vector<std::string>{"cmd_random"}
      : std::vector<std::string>{
            "cmd_random", "cmd_truncated", "cmd_bitflip", "cmd_seq_jump", "cmd_nan",
            "cmd_joint_count", "cmd_other_session", "cmd_unsigned", "cmd_replay_newest",
            "cmd_replay_old", "state_replay", "state_forged", "state_random", "status_forged",
            "status_replay"};
  std::map<std::string, int64_t> sent;
  std::map<std::string, int64_t> skipped;  // kinds with nothing captured to build on
  const double period = 1.0 / o.rate_hz;
  const double start = Now();
  double next = start;
  size_t k = 0;
  while (Now() - start < o.duration_s) {
    const std::string& kind = kinds[k++ % kinds.size()];
    Bytes out;
    std::string channel = o.command_channel;
    const Bytes& cmd = L.commands.newest;
    if (kind == "cmd_random") {
      out = random_bytes(rng() % 2 ? cmd_size : 1 + rng() % 400);
    } else if (kind == "cmd_truncated" && !cmd.empty()) {
      out.assign(cmd.begin(), cmd.begin() + static_cast<long>(1 + rng() % (cmd.size() - 1)));
    } else if (kind == "cmd_bitflip" && !cmd.empty()) {
      out = cmd;
      const size_t bit = rng() % (8 * out.size());
      out[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
    } else if (kind == "cmd_replay_newest" && !cmd.empty()) {
      out = cmd;
    } else if (kind == "cmd_replay_old" && !L.commands.old.empty()) {
      out = L.commands.old[rng() % L.commands.old.size()];
    } else if (kind == "state_replay" && !L.states.old.empty()) {
      channel = o.state_channel;
      out = rng() % 2 ? L.states.newest : L.states.old[rng() % L.states.old.size()];
    } else if (kind == "state_random") {
      channel = o.state_channel;
      out = random_bytes(L.states.newest.empty() ? 260 : L.states.newest.size());
    } else if (kind == "status_replay" && !L.statuses.old.empty()) {
      channel = o.status_channel;
      out = L.statuses.old[rng() % L.statuses.old.size()];
    } else if (kind == "state_forged") {
      lvi::joint_state_t s{};
      if (Decode(L.states.newest, s)) {
        channel = o.state_channel;
        for (double& q : s.q) q += 0.3;
        s.seq += 1000000;
        out = Forge(s, L.states.newest, rng() % 2 == 0);
      }
    } else if (kind == "status_forged") {
      lvi::control_status_t st{};
      if (Decode(L.statuses.newest, st)) {
        channel = o.status_channel;
        st.command_seq = std::numeric_limits<int64_t>::max() - static_cast<int64_t>(rng() % 4);
        st.ee_error = 10.0;
        out = Forge(st, L.statuses.newest, false);
      }
    } else {
      lvi::joint_command_t c{};
      if (Decode(cmd, c)) {
        if (kind == "cmd_seq_jump") {
          c.seq += int64_t{1} << 40;
        } else if (kind == "cmd_nan") {
          c.seq += 1;
          if (!c.tau.empty()) c.tau[0] = std::numeric_limits<double>::quiet_NaN();
        } else if (kind == "cmd_joint_count") {
          c.seq += 1;
          c.num_joints += 1;
          c.tau.push_back(0.0);
        } else if (kind == "cmd_other_session") {
          c.session_id ^= 0x5a5a;
          c.seq += 1;
        } else if (kind == "cmd_unsigned") {
          c.seq += 2;
          for (double& t : c.tau) t = 80.0;
        }
        out = Forge(c, cmd, kind == "cmd_unsigned");
      }
    }
    if (out.empty()) {
      ++skipped[kind];
    } else {
      lcm.publish(channel, out.data(), static_cast<unsigned>(out.size()));
      ++sent[kind];
    }
    next += period;
    const double wait = next - Now();
    if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
    while (lcm.handleTimeout(0) > 0) {
    }
  }
  int64_t total = 0;
  for (const auto& [kind, n] : sent) total += n;
  nlohmann::json j;
  j["hostile"] = {{"sent", sent},
                  {"skipped", skipped},
                  {"total", total},
                  {"rate_hz", o.rate_hz},
                  {"duration_s", o.duration_s},
                  {"captured", {{"states", L.states.count},
                                {"commands", L.commands.count},
                                {"statuses", L.statuses.count}}}};
  std::cout << j.dump() << std::endl;
  return 0;
}

}  // namespace lvi::tools
