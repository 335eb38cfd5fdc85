#include "sim/hostile.h"

#include <time.h>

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

#include "common/clock/clock.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_check.h"

namespace lvi::tools {
namespace {

using Bytes = std::vector<uint8_t>;

double Now() { return lvi::clock::MonotonicS(); }

struct Listener {
  HostileGenerator* gen = nullptr;
  std::string state_ch, command_ch, status_ch;
  bool capturing = true;
  void On(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    if (!capturing) return;
    const int len = static_cast<int>(rbuf->data_size);
    if (channel == state_ch) gen->CaptureState(rbuf->data, len);
    if (channel == command_ch) gen->CaptureCommand(rbuf->data, len);
    if (channel == status_ch) gen->CaptureStatus(rbuf->data, len);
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

void HostileGenerator::Captured::Add(const void* data, int len) {
  Bytes b(static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + len);
  if (old.size() < kKeep) old.push_back(b);
  newest = std::move(b);
  ++count;
}

HostileGenerator::HostileGenerator(std::string state_channel, std::string command_channel,
                                   std::string status_channel, uint64_t seed, bool flood_only)
    : state_ch_(std::move(state_channel)), command_ch_(std::move(command_channel)),
      status_ch_(std::move(status_channel)), rng_(seed) {
  kinds_ = flood_only
      ? std::vector<std::string>{"cmd_random"}
      : std::vector<std::string>{
            "cmd_random", "cmd_truncated", "cmd_bitflip", "cmd_seq_jump", "cmd_nan",
            "cmd_joint_count", "cmd_other_session", "cmd_unsigned", "cmd_replay_newest",
            "cmd_replay_old", "state_replay", "state_forged", "state_random", "status_forged",
            "status_replay"};
}

void HostileGenerator::CaptureState(const void* data, int len) {
  if (lvi::JointStateLayoutOk(data, len)) states_.Add(data, len);
}
void HostileGenerator::CaptureCommand(const void* data, int len) {
  if (lvi::JointCommandLayoutOk(data, len)) commands_.Add(data, len);
}
void HostileGenerator::CaptureStatus(const void* data, int len) {
  if (data != nullptr && len > 8 + lvi::kMacFieldBytes) statuses_.Add(data, len);
}

HostileGenerator::Bytes HostileGenerator::RandomBytes(size_t n) {
  Bytes b(n);
  for (auto& x : b) x = static_cast<uint8_t>(rng_());
  return b;
}

bool HostileGenerator::Next(std::string* channel, Bytes* out, std::string* kind_out) {
  const std::string& kind = kinds_[next_++ % kinds_.size()];
  *kind_out = kind;
  out->clear();
  *channel = command_ch_;
  const Bytes& cmd = commands_.newest;
  const size_t cmd_size =
      cmd.empty() ? static_cast<size_t>(lvi::kJointCommandFixedBytes + 6 * 8) : cmd.size();
  if (kind == "cmd_random") {
    *out = RandomBytes(rng_() % 2 ? cmd_size : 1 + rng_() % 400);
  } else if (kind == "cmd_truncated" && cmd.size() > 1) {
    out->assign(cmd.begin(), cmd.begin() + static_cast<long>(1 + rng_() % (cmd.size() - 1)));
  } else if (kind == "cmd_bitflip" && !cmd.empty()) {
    *out = cmd;
    const size_t bit = rng_() % (8 * out->size());
    (*out)[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
  } else if (kind == "cmd_replay_newest" && !cmd.empty()) {
    *out = cmd;
  } else if (kind == "cmd_replay_old" && !commands_.old.empty()) {
    *out = commands_.old[rng_() % commands_.old.size()];
  } else if (kind == "state_replay" && !states_.old.empty()) {
    *channel = state_ch_;
    *out = rng_() % 2 ? states_.newest : states_.old[rng_() % states_.old.size()];
  } else if (kind == "state_random") {
    *channel = state_ch_;
    *out = RandomBytes(states_.newest.empty() ? 260 : states_.newest.size());
  } else if (kind == "status_replay" && !statuses_.old.empty()) {
    *channel = status_ch_;
    *out = statuses_.old[rng_() % statuses_.old.size()];
  } else if (kind == "state_forged") {
    lvi::joint_state_t s{};
    if (Decode(states_.newest, s)) {
      *channel = state_ch_;
      for (double& q : s.q) q += 0.3;
      s.seq += 1000000;
      *out = Forge(s, states_.newest, rng_() % 2 == 0);
    }
  } else if (kind == "status_forged") {
    lvi::control_status_t st{};
    if (Decode(statuses_.newest, st)) {
      *channel = status_ch_;
      st.command_seq = std::numeric_limits<int64_t>::max() - static_cast<int64_t>(rng_() % 4);
      st.ee_error = 10.0;
      *out = Forge(st, statuses_.newest, false);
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
      *out = Forge(c, cmd, kind == "cmd_unsigned");
    }
  }
  return !out->empty();
}

int RunHostile(const HostileOptions& o) {
  if (!(o.rate_hz > 0.0 && o.rate_hz <= 100000.0)) {
    throw std::runtime_error("--rate: expected (0, 100000] messages/s");
  }
  if (!(o.duration_s > 0.0) || !(o.capture_s >= 0.0)) {
    throw std::runtime_error("--duration must be > 0 s and --capture >= 0 s");
  }
  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM with URL \"" + o.lcm_url + "\"");
  HostileGenerator gen(o.state_channel, o.command_channel, o.status_channel, o.seed, o.flood_only);
  Listener L;
  L.gen = &gen;
  L.state_ch = o.state_channel;
  L.command_ch = o.command_channel;
  L.status_ch = o.status_channel;
  for (const std::string* ch : {&o.state_channel, &o.command_channel, &o.status_channel}) {
    lcm.subscribe(*ch, &Listener::On, &L)->setQueueCapacity(100000);
  }
  const double t_capture_end = Now() + o.capture_s;
  while (Now() < t_capture_end) lcm.handleTimeout(10);
  L.capturing = false;

  std::map<std::string, int64_t> sent, skipped;
  const double period = 1.0 / o.rate_hz;
  const double start = Now();
  double next = start;
  std::string channel, kind;
  HostileGenerator::Bytes out;
  while (Now() - start < o.duration_s) {
    if (gen.Next(&channel, &out, &kind)) {
      lcm.publish(channel, out.data(), static_cast<unsigned>(out.size()));
      ++sent[kind];
    } else {
      ++skipped[kind];
    }
    next += period;
    if (next > Now()) lvi::clock::SleepUntilNs(static_cast<int64_t>(next * 1e9));
    while (lcm.handleTimeout(0) > 0) {
    }
  }
  int64_t total = 0;
  for (const auto& [k, n] : sent) total += n;
  nlohmann::json j;
  j["hostile"] = {{"sent", sent},
                  {"skipped", skipped},
                  {"total", total},
                  {"rate_hz", o.rate_hz},
                  {"duration_s", o.duration_s},
                  {"captured", {{"states", gen.captured_states()},
                                {"commands", gen.captured_commands()},
                                {"statuses", gen.captured_statuses()}}}};
  std::cout << j.dump() << std::endl;
  return 0;
}

}  // namespace lvi::tools
